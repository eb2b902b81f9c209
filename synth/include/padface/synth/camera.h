#pragma once
// The virtual camera that views the avatar, and the projection of the
// avatar's 68 landmarks to image pixels. Pure maths: the matrices are built
// with GLM (the GL side's maths: glm::rotate / lookAt / perspective) and the
// renderer uploads these same matrices, so projected points land on the
// rendered pixels; Eigen copies are offered for the CPU side.
//
// Frames: the head frame (see avatar.h, mm) is posed by a rigid rotation
// about the pivot (the base of the neck, so the whole bust turns), then
// viewed by a pinhole camera on the +z axis looking toward -z, image x right
// and image y down (pixel centres at integer + 0.5).
// THREAD SAFETY: plain value types and pure functions.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "padface/core/landmarks.h"
#include "padface/synth/avatar.h"

namespace padface::synth {

struct CameraOptions {
  int width = 640;             // image width, pixels
  int height = 480;            // image height, pixels
  double fov_y_deg = 16.0;     // vertical field of view
  double view_height_mm = 285; // height of the head-frame region filling the image height
  Eigen::Vector3d look_at_mm{0.0, -8.0, 40.0};  // head-frame point at the image centre
  // Pose of the avatar (degrees), with MPEG-4 signs: yaw > 0 turns toward the
  // avatar's own left, pitch > 0 looks down, roll > 0 tilts toward its right.
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
};

class Camera {
 public:
  explicit Camera(const CameraOptions& options);
  const CameraOptions& options() const { return options_; }

  // 4x4 column-major matrices (OpenGL conventions, clip z in [-1, 1]), as
  // uploaded to GL.
  const glm::mat4& gl_model() const { return model_; }       // head frame -> world (pose)
  const glm::mat4& gl_view() const { return view_; }         // world -> eye
  const glm::mat4& gl_projection() const { return proj_; }   // eye -> clip
  const glm::vec3& gl_eye_position_world() const { return eye_world_; }
  // The same, as Eigen (the CPU side).
  Eigen::Matrix4f model() const { return ToEigen(model_); }
  Eigen::Matrix4f view() const { return ToEigen(view_); }
  Eigen::Matrix4f projection() const { return ToEigen(proj_); }
  Eigen::Vector3f eye_position_world() const {
    return Eigen::Vector3f(eye_world_.x, eye_world_.y, eye_world_.z);
  }

  // Head-frame point -> image pixels (x right, y down).
  Point2 Project(const Eigen::Vector3f& head_point) const;

 private:
  static Eigen::Matrix4f ToEigen(const glm::mat4& m) {
    return Eigen::Map<const Eigen::Matrix4f>(&m[0][0]);  // both column-major
  }
  CameraOptions options_;
  glm::mat4 model_, view_, proj_;
  glm::vec3 eye_world_;
};

// The 68 landmarks of the deformed avatar in `frame`, projected to image
// pixels of `camera`: the points a landmark tracker should find.
Landmarks68 ProjectLandmarks(const Avatar& avatar, const AvatarFrame& frame,
                             const Camera& camera);

// Convenience: deform with `faps`, then project.
Landmarks68 ProjectLandmarks(const Avatar& avatar, const Faps& faps, const Camera& camera);

}  // namespace padface::synth
