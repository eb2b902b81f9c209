#pragma once
// HeadPose: the rigid pose of the head relative to the camera, and its
// estimation from 2D landmarks with solvePnP on the project's 3D landmark
// template (kHeadTemplate in head_pose.cc).
//
// Angles use the MPEG-4 head-FAP signs (reference 1.2, FAPs 48-50):
//   yaw   > 0: the head turns toward the subject's left,
//   pitch > 0: the head bows down,
//   roll  > 0: the head tilts toward the subject's right shoulder,
// all zero for a frontal face looking at the camera, composed as
// R = Ry(yaw) * Rx(pitch) * Rz(roll) in the head frame (x to the subject's
// left, y up, z out of the face toward the viewer).
// translation_mm is the template origin (the midpoint between the inner eye
// corners) in the camera frame (x right, y down, z forward), millimetres
// under the template's average head size.
// THREAD SAFETY: plain value types and pure functions.

#include <array>
#include <optional>

#include "padface/core/landmarks.h"
#include "padface/core/status.h"

namespace padface::tracking {

struct HeadPose {
  double yaw_rad = 0.0;
  double pitch_rad = 0.0;
  double roll_rad = 0.0;
  std::array<double, 3> translation_mm{};  // camera frame
  double reprojection_rms_px = 0.0;        // of the template's rigid points
};

struct PinholeCamera {
  double focal_px = 0.0;  // <= 0: the image width (a ~53 degree field of view)
  double cx_px = -1.0;    // < 0: image centre
  double cy_px = -1.0;
};

struct HeadPoseOptions {
  PinholeCamera camera;  // default: focal = image width, centre principal point
};

// Pose from the rigid landmarks (eye corners, nose, upper jaw) of
// `landmarks_px` (image pixels, x right, y down) in an image of the given
// size. `previous` seeds the iterative solver (tracking); without it the
// solver starts from a frontal pose at a distance fitted to the eye spacing.
// Fails when the landmarks are degenerate or the solver does not converge.
Expected<HeadPose> EstimateHeadPose(const Landmarks68& landmarks_px, int image_width_px,
                                    int image_height_px, const std::optional<HeadPose>& previous,
                                    const HeadPoseOptions& options = {});

// The project's 3D landmark template (an average adult head, millimetres,
// head frame: x to the subject's left, y up, z toward the viewer; origin
// midway between the inner eye corners; eye centres 60 mm apart). iBUG order.
const std::array<std::array<double, 3>, kLandmarkCount>& HeadTemplateMm();

// The head's yaw and pitch relative to the line of sight from the camera to
// the head (what shapes its 2D image), rather than to the optical axis: a
// frontal face off the image centre is seen slightly from the side.
//   view_yaw = yaw + atan(tx / tz),  view_pitch = pitch + atan(ty / tz).
double ViewYaw(const HeadPose& pose);
double ViewPitch(const HeadPose& pose);

// Projects the 3D template under `pose` (for tests and the overlay axes):
// the 68 template points where the template defines them (non-rigid points
// are placed by the template's average face), image pixels.
Landmarks68 ProjectHeadTemplate(const HeadPose& pose, int image_width_px, int image_height_px,
                                const HeadPoseOptions& options = {});

// Projects a point given in head-frame millimetres (x left, y up, z toward
// the viewer, origin as translation_mm) to image pixels.
Point2 ProjectHeadPoint(const HeadPose& pose, const std::array<double, 3>& head_mm,
                        int image_width_px, int image_height_px,
                        const HeadPoseOptions& options = {});

}  // namespace padface::tracking
