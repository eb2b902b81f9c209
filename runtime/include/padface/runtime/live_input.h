#pragma once
// The puppeteer's input: a V4L2 camera (--camera DEV) or a video file played
// as if it were one (--source FILE), plus what a recording of it records
// about it (RecordingSource). The V4L2 camera's options are
// padface::capture::CameraOptions, the avatar camera's padface::synth::CameraOptions.
// THREAD SAFETY: plain functions; the returned source is single-threaded.

#include <memory>
#include <string>

#include "padface/capture/frame_source.h"
#include "padface/capture/recording_writer.h"
#include "padface/capture/v4l2_io.h"

namespace padface::runtime {

struct LiveInput {
  std::string camera;          // device path (/dev/video0, /dev/v4l/by-id/...); or
  std::string file;            // a video file
  std::shared_ptr<capture::V4l2Io> io;  // cameras: null = the kernel (libv4l2); tests: a fake device
  bool is_camera() const { return !camera.empty(); }
  const std::string& path() const { return is_camera() ? camera : file; }
};

struct OpenedInput {
  std::unique_ptr<capture::FrameSource> source;
  capture::RecordingSource recording;  // kind, format, size, rate, camera identity
};

// Opens the camera (640x480 at 30 fps asked; the nearest mode is taken) or
// the file. Fails with the camera's or the file's message (missing, busy,
// not a capture device, no usable format, undecodable).
Expected<OpenedInput> OpenLiveInput(const LiveInput& input);

// A source named by one path, as `padface calibrate --source` takes it: a
// path under /dev/ is a camera (OpenLiveInput, *camera set), anything else
// a video file, an image or a folder of images (capture::OpenFrameSource).
Expected<std::unique_ptr<capture::FrameSource>> OpenCameraOrFile(const std::string& path,
                                                                 bool* camera);

}  // namespace padface::runtime
