#include "padface/capture/camera_source.h"

namespace padface::capture {

Expected<std::unique_ptr<CameraSource>> CameraSource::Open(std::shared_ptr<V4l2Io> io,
                                                           const std::string& path,
                                                           const CameraSourceOptions& options) {
  auto cam = V4l2Camera::Open(std::move(io), path, options.camera);
  if (!cam) return cam.error();
  if (Status s = (*cam)->Start(); !s) return s.error();
  SourceInfo info;
  info.kind = SourceKind::kCamera;
  info.path = path;
  info.width_px = (*cam)->mode().width_px;
  info.height_px = (*cam)->mode().height_px;
  info.fps = (*cam)->mode().fps;
  info.frame_count = -1;
  info.is_still = false;
  return std::unique_ptr<CameraSource>(new CameraSource(std::move(*cam), info, options));
}

Expected<std::optional<Frame>> CameraSource::Next() {
  for (int attempt = 0; attempt < std::max(1, options_.max_timeouts); ++attempt) {
    auto grab = camera_->Grab();
    if (!grab) return grab.error();
    switch (grab->state) {
      case GrabState::kTimeout:
        continue;
      case GrabState::kUnplugged:
        return Error{info_.path + ": the camera was unplugged after " + std::to_string(index_) +
                     " frames; reconnect it (the stream can be reopened on the same path)"};
      case GrabState::kFrame: {
        if (index_ == 0) first_timestamp_s_ = grab->timestamp_s;
        dropped_ += grab->dropped_before;
        Frame f;
        f.index = index_++;
        f.timestamp_s = grab->timestamp_s - first_timestamp_s_;
        f.image_bgr = std::move(grab->image_bgr);
        return std::optional<Frame>(std::move(f));
      }
    }
  }
  return Error{info_.path + ": no frame from the camera for " +
               std::to_string(options_.max_timeouts * options_.camera.timeout_ms) + " ms"};
}

}  // namespace padface::capture
