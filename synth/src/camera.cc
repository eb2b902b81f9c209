// Camera: pose, view and projection matrices, and landmark projection.
#include "padface/synth/camera.h"

#include <cmath>
#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/vec4.hpp>

namespace padface::synth {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}  // namespace

Camera::Camera(const CameraOptions& o) : options_(o) {
  // Pose: rotate the whole avatar about the base of the neck (MPEG-4 signs:
  // yaw about +y, pitch about +x, roll about +z).
  const glm::vec3 pivot(0.f, -120.f, -20.f);
  glm::mat4 m = glm::translate(glm::mat4(1.f), pivot);
  m = glm::rotate(m, static_cast<float>(o.yaw_deg * kDeg), glm::vec3(0.f, 1.f, 0.f));
  m = glm::rotate(m, static_cast<float>(o.pitch_deg * kDeg), glm::vec3(1.f, 0.f, 0.f));
  m = glm::rotate(m, static_cast<float>(o.roll_deg * kDeg), glm::vec3(0.f, 0.f, 1.f));
  model_ = glm::translate(m, -pivot);

  // View: camera on +z, looking toward -z at look_at, +y up.
  const double half = o.fov_y_deg * kDeg / 2;
  const double dist = (o.view_height_mm / 2) / std::tan(half);
  const glm::vec3 target(static_cast<float>(o.look_at_mm.x()), static_cast<float>(o.look_at_mm.y()),
                         static_cast<float>(o.look_at_mm.z()));
  eye_world_ = target + glm::vec3(0.f, 0.f, static_cast<float>(dist));
  view_ = glm::lookAt(eye_world_, target, glm::vec3(0.f, 1.f, 0.f));

  // Projection: near and far at half and twice the viewing distance.
  const float aspect = static_cast<float>(o.width) / static_cast<float>(o.height);
  proj_ = glm::perspective(static_cast<float>(2 * half), aspect, static_cast<float>(dist * 0.5),
                           static_cast<float>(dist * 2.0));
}

Point2 Camera::Project(const Eigen::Vector3f& head_point) const {
  const glm::vec4 clip =
      proj_ * view_ * model_ * glm::vec4(head_point.x(), head_point.y(), head_point.z(), 1.f);
  const double x = clip.x / clip.w, y = clip.y / clip.w;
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

}  // namespace padface::synth
