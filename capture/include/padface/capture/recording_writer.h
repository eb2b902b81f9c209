#pragma once
// RecordingWriter: frames to a lossless video plus the sidecar JSON that
// `padface replay` reads (the recording's timestamps, source and format).
//
// WHAT THIS REPRESENTS: one recording being written. The video is FFV1 in
// Matroska (lossless: a decoded frame is bit-exact to the BGR frame given
// to Add()); the sidecar is the video path + ".json":
//   {"schema":"padface.recording","version":1,"padface_version":"...",
//    "source":{"kind":"camera"|"file","path":"...","pixel_format":"MJPG|YUYV|BGR24|...",
//              "width":W,"height":H,"fps":F,
//              "camera":{"driver":"...","card":"...","bus_info":"..."}},  (camera only)
//    "codec":"FFV1","container":"matroska","frame_count":N,
//    "timestamps_s":[...],"source_frame_index":[...]}
// timestamps_s[i]: the capture timestamp of the i-th video frame, seconds
// from the first recorded frame; source_frame_index[i]: its index in the
// source (gaps are frames that were not recorded). The sidecar is written
// atomically every `flush_every_frames` frames and by Close(), so an
// interrupted recording keeps a sidecar for the frames written before it.
// THREAD SAFETY: one thread per writer; move-only.

#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "padface/capture/recording.h"  // RecordingSidecarPath: clip.mkv -> clip.mkv.json
#include "padface/core/status.h"

namespace padface::capture {

struct RecordingCamera {
  std::string driver;    // e.g. "uvcvideo"
  std::string card;      // e.g. "HD Pro Webcam C920"
  std::string bus_info;  // e.g. "usb-0000:00:14.0-1"
};

struct RecordingSource {
  bool is_camera = false;              // "camera" or "file"
  std::string path;                    // the device or file recorded from
  std::string pixel_format = "BGR24";  // the source's format: MJPG, YUYV, ...; files: BGR24
  int width_px = 0;                    // frame size (every frame must have it)
  int height_px = 0;
  double fps = 0.0;                       // nominal rate (the video's rate; > 0)
  std::optional<RecordingCamera> camera;  // cameras only
};

struct RecordingWriterOptions {
  int flush_every_frames = 30;  // sidecar rewritten this often (>= 1)
};

class RecordingWriter {
 public:
  // Opens the video (FFV1/Matroska via OpenCV's FFmpeg backend). Fails when
  // the size or rate is unusable, the file cannot be created or the codec is
  // missing.
  static Expected<RecordingWriter> Open(const std::string& video_path,
                                        const RecordingSource& source,
                                        const RecordingWriterOptions& options = {});
  RecordingWriter(RecordingWriter&&) noexcept;
  RecordingWriter& operator=(RecordingWriter&&) noexcept;
  ~RecordingWriter();  // closes (errors are lost: call Close() to see them)

  // Appends a BGR8 frame of the source's size. `timestamp_s` is the capture
  // time (any origin, increasing); `source_frame_index` its index in the
  // source (increasing).
  Status Add(const cv::Mat& image_bgr, double timestamp_s, int source_frame_index);
  // Finishes the video and writes the final sidecar. Idempotent.
  Status Close();

  int frame_count() const;
  const std::string& video_path() const;
  std::string sidecar_path() const { return RecordingSidecarPath(video_path()); }

 private:
  struct Impl;
  explicit RecordingWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace padface::capture
