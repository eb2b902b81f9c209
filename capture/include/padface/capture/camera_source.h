#pragma once
// CameraSource: a V4L2 camera as a FrameSource, so live capture and video
// files share one code path above this line.
//
// WHAT THIS REPRESENTS: an open, streaming V4l2Camera. Next() blocks until
// the next frame (up to the camera's timeout, repeated `max_timeouts` times),
// and yields it with its index and the driver's timestamp relative to the
// first frame. An unplugged camera ends the stream with an error that says
// so (unplugged() is then true); a caller that wants to wait for the device
// to come back opens a new CameraSource on the same path.
// THREAD SAFETY: one thread per source.

#include <memory>
#include <string>

#include "padface/capture/frame_source.h"
#include "padface/capture/v4l2_camera.h"

namespace padface::capture {

struct CameraSourceOptions {
  CameraOptions camera;   // size, rate, buffers, per-grab timeout
  int max_timeouts = 3;   // consecutive grab timeouts before Next() fails
};

class CameraSource final : public FrameSource {
 public:
  // Opens and starts the camera; fails with the camera's message.
  static Expected<std::unique_ptr<CameraSource>> Open(std::shared_ptr<V4l2Io> io,
                                                      const std::string& path,
                                                      const CameraSourceOptions& options = {});
  Expected<std::optional<Frame>> Next() override;
  const SourceInfo& info() const override { return info_; }
  bool unplugged() const { return camera_->unplugged(); }
  // Frames the driver dropped so far (sequence gaps).
  uint64_t dropped_frames() const { return dropped_; }
  const V4l2Camera& camera() const { return *camera_; }

 private:
  CameraSource(std::unique_ptr<V4l2Camera> camera, SourceInfo info, CameraSourceOptions o)
      : camera_(std::move(camera)), info_(std::move(info)), options_(o) {}
  std::unique_ptr<V4l2Camera> camera_;
  SourceInfo info_;
  CameraSourceOptions options_;
  int index_ = 0;
  double first_timestamp_s_ = 0;
  uint64_t dropped_ = 0;
};

}  // namespace padface::capture
