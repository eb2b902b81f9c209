// Head pose by solvePnP on a 3D landmark template.
#include "padface/tracking/head_pose.h"

#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace padface::tracking {
namespace {

// The project's 3D face template: an average adult head in millimetres, head
// frame (x toward the subject's left, y up, z out of the face toward the
// viewer), origin midway between the inner eye corners. Hand-built from
// standard anthropometric proportions (inter-canthal width 30 mm, eye width
// 30 mm, eye line to nose base 40 mm, nose base to chin 56 mm, nose tip 30 mm
// in front of the canthi), symmetric. iBUG 0-based order.
constexpr double kHeadTemplate[kLandmarkCount][3] = {
    // jaw 0-16 (subject's right to left)
    {-72, -8, -80}, {-71, -24, -78}, {-68, -40, -72}, {-63, -55, -62}, {-55, -69, -50},
    {-44, -80, -35}, {-31, -88, -20}, {-16, -94, -8}, {0, -96, -4}, {16, -94, -8},
    {31, -88, -20}, {44, -80, -35}, {55, -69, -50}, {63, -55, -62}, {68, -40, -72},
    {71, -24, -78}, {72, -8, -80},
    // right brow 17-21 (outer to inner), left brow 22-26 (inner to outer)
    {-58, 18, -20}, {-47, 26, -8}, {-34, 29, -1}, {-21, 27, 4}, {-9, 22, 7},
    {9, 22, 7}, {21, 27, 4}, {34, 29, -1}, {47, 26, -8}, {58, 18, -20},
    // nose bridge 27-30, lower nose 31-35
    {0, 10, 10}, {0, -3, 16}, {0, -15, 22}, {0, -28, 30},
    {-13, -36, 12}, {-7, -38, 16}, {0, -40, 18}, {7, -38, 16}, {13, -36, 12},
    // right eye 36-41, left eye 42-47
    {-45, 0, -8}, {-37, 5, -2}, {-24, 5, -1}, {-15, 0, 0}, {-24, -3, -1}, {-37, -3, -2},
    {15, 0, 0}, {24, 5, -1}, {37, 5, -2}, {45, 0, -8}, {37, -3, -2}, {24, -3, -1},
    // outer lip 48-59
    {-25, -58, 5}, {-16, -53, 13}, {-6, -51, 17}, {0, -52, 18}, {6, -51, 17}, {16, -53, 13},
    {25, -58, 5}, {16, -65, 11}, {7, -68, 14}, {0, -69, 15}, {-7, -68, 14}, {-16, -65, 11},
    // inner lip 60-67
    {-21, -58, 6}, {-8, -57, 13}, {0, -57, 14}, {8, -57, 13}, {21, -58, 6}, {8, -59, 13},
    {0, -59, 14}, {-8, -59, 13},
};

// Points that do not move with expression: upper jaw contour, nose, eye
// corners.
constexpr int kRigid[] = {0, 1, 15, 16, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45};

cv::Matx33d CameraMatrix(const PinholeCamera& cam, int w, int h) {
  const double f = cam.focal_px > 0 ? cam.focal_px : static_cast<double>(w);
  const double cx = cam.cx_px >= 0 ? cam.cx_px : 0.5 * w;
  const double cy = cam.cy_px >= 0 ? cam.cy_px : 0.5 * h;
  return {f, 0, cx, 0, f, cy, 0, 0, 1};
}

// Head frame -> camera frame: a frontal head has x along the camera's x, its
// y (up) along the camera's -y and its z (toward the viewer) along -z.
const cv::Matx33d kFlip(1, 0, 0, 0, -1, 0, 0, 0, -1);

cv::Matx33d Rx(double a) { return {1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a)}; }
cv::Matx33d Ry(double a) { return {std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)}; }
cv::Matx33d Rz(double a) { return {std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1}; }

cv::Matx33d HeadRotation(const HeadPose& p) {
  return Ry(p.yaw_rad) * Rx(p.pitch_rad) * Rz(p.roll_rad);
}

void ToVectors(const HeadPose& p, cv::Vec3d* rvec, cv::Vec3d* tvec) {
  const cv::Matx33d r = kFlip * HeadRotation(p);
  cv::Rodrigues(r, *rvec);
  *tvec = cv::Vec3d(p.translation_mm[0], p.translation_mm[1], p.translation_mm[2]);
}

}  // namespace

const std::array<std::array<double, 3>, kLandmarkCount>& HeadTemplateMm() {
  static const std::array<std::array<double, 3>, kLandmarkCount> kT = [] {
    std::array<std::array<double, 3>, kLandmarkCount> t{};
    for (int i = 0; i < kLandmarkCount; ++i) {
      t[i] = {kHeadTemplate[i][0], kHeadTemplate[i][1], kHeadTemplate[i][2]};
    }
    return t;
  }();
  return kT;
}

double ViewYaw(const HeadPose& p) {
  return p.translation_mm[2] > 0 ? p.yaw_rad + std::atan2(p.translation_mm[0], p.translation_mm[2])
                                 : p.yaw_rad;
}
double ViewPitch(const HeadPose& p) {
  return p.translation_mm[2] > 0 ? p.pitch_rad + std::atan2(p.translation_mm[1], p.translation_mm[2])
                                 : p.pitch_rad;
}

Expected<HeadPose> EstimateHeadPose(const Landmarks68& l, int w, int h,
                                    const std::optional<HeadPose>& previous,
                                    const HeadPoseOptions& options) {
  if (w <= 0 || h <= 0) return Error{"head pose: image size must be positive"};
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (int i : kRigid) {
    if (!std::isfinite(l[i].x) || !std::isfinite(l[i].y)) {
      return Error{"head pose: landmark " + std::to_string(i) + " is not finite"};
    }
    object.emplace_back(kHeadTemplate[i][0], kHeadTemplate[i][1], kHeadTemplate[i][2]);
    image.emplace_back(l[i].x, l[i].y);
  }
  const cv::Matx33d k = CameraMatrix(options.camera, w, h);
  cv::Vec3d rvec, tvec;
  if (previous) {
    ToVectors(*previous, &rvec, &tvec);
  } else {
    // Frontal start at the distance that gives the observed eye spacing.
    const double d_px = std::hypot(l[42].x - l[39].x, l[42].y - l[39].y);
    if (d_px < 1e-6) return Error{"head pose: degenerate landmarks (eye corners coincide)"};
    const double z = k(0, 0) * 30.0 / d_px;
    const double ox = 0.5 * (l[39].x + l[42].x), oy = 0.5 * (l[39].y + l[42].y);
    HeadPose start;
    start.translation_mm = {(ox - k(0, 2)) * z / k(0, 0), (oy - k(1, 2)) * z / k(1, 1), z};
    ToVectors(start, &rvec, &tvec);
  }
  bool ok = false;
  try {
    ok = cv::solvePnP(object, image, k, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  } catch (const cv::Exception& e) {
    return Error{std::string("head pose: solvePnP failed: ") + e.what()};
  }
  if (!ok || tvec[2] <= 0) return Error{"head pose: solvePnP did not converge"};
  cv::Matx33d r_cam;
  cv::Rodrigues(rvec, r_cam);
  const cv::Matx33d r = kFlip.t() * r_cam;  // head rotation
  HeadPose pose;
  pose.yaw_rad = std::atan2(r(0, 2), r(2, 2));
  pose.pitch_rad = std::asin(std::max(-1.0, std::min(1.0, -r(1, 2))));
  pose.roll_rad = std::atan2(r(1, 0), r(1, 1));
  pose.translation_mm = {tvec[0], tvec[1], tvec[2]};
  std::vector<cv::Point2d> proj;
  cv::projectPoints(object, rvec, tvec, k, cv::noArray(), proj);
  double ss = 0;
  for (size_t i = 0; i < proj.size(); ++i) {
    const double dx = proj[i].x - image[i].x, dy = proj[i].y - image[i].y;
    ss += dx * dx + dy * dy;
  }
  pose.reprojection_rms_px = std::sqrt(ss / proj.size());
  if (!std::isfinite(pose.yaw_rad) || !std::isfinite(pose.reprojection_rms_px)) {
    return Error{"head pose: solver returned a non-finite pose"};
  }
  return pose;
}

Point2 ProjectHeadPoint(const HeadPose& pose, const std::array<double, 3>& p, int w, int h,
                        const HeadPoseOptions& options) {
  cv::Vec3d rvec, tvec;
  ToVectors(pose, &rvec, &tvec);
  std::vector<cv::Point3d> obj{{p[0], p[1], p[2]}};
  std::vector<cv::Point2d> out;
  cv::projectPoints(obj, rvec, tvec, CameraMatrix(options.camera, w, h), cv::noArray(), out);
  return {out[0].x, out[0].y};
}

Landmarks68 ProjectHeadTemplate(const HeadPose& pose, int w, int h,
                                const HeadPoseOptions& options) {
  cv::Vec3d rvec, tvec;
  ToVectors(pose, &rvec, &tvec);
  std::vector<cv::Point3d> obj;
  for (const auto& q : kHeadTemplate) obj.emplace_back(q[0], q[1], q[2]);
  std::vector<cv::Point2d> out;
  cv::projectPoints(obj, rvec, tvec, CameraMatrix(options.camera, w, h), cv::noArray(), out);
  Landmarks68 l;
  for (int i = 0; i < kLandmarkCount; ++i) l[i] = {out[i].x, out[i].y};
  return l;
}

}  // namespace padface::tracking
