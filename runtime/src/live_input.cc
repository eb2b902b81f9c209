#include "padface/runtime/live_input.h"

#include "padface/capture/camera_source.h"
#include "padface/capture/v4l2_camera.h"
#include "padface/capture/v4l2_io.h"

namespace padface::runtime {

using capture::CameraSource;
using capture::FourccName;
using capture::MakeKernelV4l2Io;
using capture::V4l2Camera;
using capture::OpenFrameSource;
using capture::RecordingCamera;
using capture::SourceInfo;
using capture::SourceOptions;

Expected<OpenedInput> OpenLiveInput(const LiveInput& input) {
  OpenedInput out;
  if (input.is_camera()) {
    auto cam = CameraSource::Open(input.io ? input.io : MakeKernelV4l2Io(), input.camera);
    if (!cam) return cam.error();
    const V4l2Camera& c = (*cam)->camera();
    out.recording.is_camera = true;
    out.recording.path = input.camera;
    out.recording.pixel_format = FourccName(c.mode().fourcc);
    out.recording.width_px = c.mode().width_px;
    out.recording.height_px = c.mode().height_px;
    out.recording.fps = c.mode().fps > 0 ? c.mode().fps : 30.0;
    out.recording.camera =
        RecordingCamera{c.description().driver, c.description().card, c.description().bus_info};
    out.source = std::move(*cam);
    return out;
  }
  auto src = OpenFrameSource(input.file);
  if (!src) return src.error();
  const SourceInfo& info = (*src)->info();
  if (info.is_still)
    return Error{input.file + ": a still image; live and record take a video file or a camera"};
  out.recording.is_camera = false;
  out.recording.path = input.file;
  out.recording.pixel_format = "BGR24";
  out.recording.width_px = info.width_px;
  out.recording.height_px = info.height_px;
  out.recording.fps = info.fps > 0 ? info.fps : SourceOptions().image_sequence_fps;
  out.source = std::move(*src);
  return out;
}

Expected<std::unique_ptr<capture::FrameSource>> OpenCameraOrFile(const std::string& path,
                                                                 bool* camera) {
  *camera = path.rfind("/dev/", 0) == 0;
  if (!*camera) return capture::OpenFrameSource(path);
  LiveInput in;
  in.camera = path;
  auto opened = OpenLiveInput(in);
  if (!opened) return opened.error();
  return std::move(opened->source);
}

}  // namespace padface::runtime
