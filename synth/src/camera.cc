// Camera: pose, view and projection matrices, and landmark projection.
#include "padface/synth/camera.h"

#include <cmath>

namespace padface {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}  // namespace

Camera::Camera(const CameraOptions& o) : options_(o) {
  using Eigen::AngleAxisf;
  using Eigen::Vector3f;
  // Pose: rotate the whole avatar about the base of the neck (MPEG-4 signs:
  // yaw about +y, pitch about +x, roll about +z).
  const Vector3f pivot(0.f, -120.f, -20.f);
  const Eigen::Matrix3f rot =
      (AngleAxisf(static_cast<float>(o.yaw_deg * kDeg), Vector3f::UnitY()) *
       AngleAxisf(static_cast<float>(o.pitch_deg * kDeg), Vector3f::UnitX()) *
       AngleAxisf(static_cast<float>(o.roll_deg * kDeg), Vector3f::UnitZ()))
          .toRotationMatrix();
  const Eigen::Affine3f m = Eigen::Translation3f(pivot) * rot * Eigen::Translation3f(-pivot);
  model_ = m.matrix();

  // View: camera on +z, looking toward -z at look_at.
  const double half = o.fov_y_deg * kDeg / 2;
  const double dist = (o.view_height_mm / 2) / std::tan(half);
  const Vector3f target = o.look_at_mm.cast<float>();
  eye_world_ = target + Vector3f(0, 0, static_cast<float>(dist));
  Eigen::Matrix4f v = Eigen::Matrix4f::Identity();
  v(0, 3) = -eye_world_.x();
  v(1, 3) = -eye_world_.y();
  v(2, 3) = -eye_world_.z();
  view_ = v;

  const float aspect = static_cast<float>(o.width) / static_cast<float>(o.height);
  const float n = static_cast<float>(dist * 0.5), f = static_cast<float>(dist * 2.0);
  const float t = static_cast<float>(1.0 / std::tan(half));
  Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
  p(0, 0) = t / aspect;
  p(1, 1) = t;
  p(2, 2) = (f + n) / (n - f);
  p(2, 3) = 2 * f * n / (n - f);
  p(3, 2) = -1;
  proj_ = p;
}

Point2 Camera::Project(const Eigen::Vector3f& head_point) const {
  const Eigen::Vector4f clip = proj_ * view_ * model_ * head_point.homogeneous();
  const double x = clip.x() / clip.w(), y = clip.y() / clip.w();
  return Point2{(x + 1.0) * 0.5 * options_.width, (1.0 - y) * 0.5 * options_.height};
}

Landmarks68 ProjectLandmarks(const Avatar& avatar, const AvatarFrame& frame,
                             const Camera& camera) {
  const auto pts = avatar.Landmarks3d(frame);
  Landmarks68 out;
  for (int k = 0; k < kLandmarkCount; ++k) out[k] = camera.Project(pts[k]);
  return out;
}

Landmarks68 ProjectLandmarks(const Avatar& avatar, const Faps& faps, const Camera& camera) {
  AvatarFrame frame = avatar.NeutralFrame();
  avatar.Deform(faps, &frame);
  return ProjectLandmarks(avatar, frame, camera);
}

}  // namespace padface
