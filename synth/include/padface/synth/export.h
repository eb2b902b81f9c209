#pragma once
// Image and video export of rendered avatar frames (libpng and FFmpeg through
// padface_capture's codecs).
// THREAD SAFETY: VideoExporter is a single-owner object; functions reentrant.

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "padface/capture/video_codec.h"

#include "padface/core/io.h"
#include "padface/core/status.h"

namespace padface::synth {

// Writes a BGR8 image as PNG (atomically: temp file + rename).
Status WritePng(const std::string& path, const cv::Mat& bgr);

// A labelled contact sheet: images (all the same size) in a grid of
// `columns`, each with up to two lines of text under it.
struct SheetCell {
  cv::Mat image;            // BGR8
  std::string title;        // e.g. "Happy"
  std::string subtitle;     // e.g. "P 0.55  A 0.24  D 0.28"
};
Expected<cv::Mat> ComposeSheet(const std::vector<SheetCell>& cells, int columns,
                               const std::string& heading);

// Writes BGR8 frames of one size to a video file (codec from the extension:
// .mp4 -> mp4v, .avi -> MJPG). The frames go to a temporary file beside the
// path; Close() finishes the container, checks the file decodes and holds
// every frame (a full disk is an error, not a broken file) and renames it
// over the path, so an existing file is only replaced by a complete one.
// Destroyed without Close() (an error) the partial file is removed.
class VideoExporter {
 public:
  static Expected<VideoExporter> Open(const std::string& path, int width, int height, double fps);
  Status Add(const cv::Mat& bgr);
  // Finishes, checks and renames the file (above). Requires frames() > 0.
  Status Close();
  int frames() const { return frames_; }

 private:
  VideoExporter() = default;
  std::unique_ptr<capture::VideoWriter> writer_;
  std::unique_ptr<AtomicOutput> output_;
  std::string path_;
  int width_ = 0, height_ = 0, frames_ = 0;
};

}  // namespace padface::synth
