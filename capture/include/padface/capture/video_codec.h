#pragma once
// Video files read and written with FFmpeg (libavformat, libavcodec,
// libswscale) directly, without OpenCV's videoio: linking videoio loads about
// 200 shared libraries (GStreamer, GDAL, ...) at every start of a process.
//
// WHAT THIS REPRESENTS: VideoReader decodes the first video stream of a file
// to 8-bit BGR frames, frame by frame, the way OpenCV 4.6's FFmpeg backend
// (cv::VideoCapture with CAP_FFMPEG) does, so that both give the same pixels,
// frame count, frame rate and timestamps: the same packet/decode loop
// (decoder frames drained at the end of the file), the conversion of the
// decoder's coded size to BGR24 with one swscale context (SWS_BICUBIC), the
// display rotation of the stream applied in multiples of 90 degrees, the
// same frame-rate and frame-count rules. tests/codec_test.cc checks it
// against OpenCV on every clip of the shared data.
// VideoWriter encodes BGR frames to FFV1 (.mkv), MPEG-4 part 2 ("mp4v") or
// Motion JPEG, and checks every write: a failed write (a full disk) is an
// error, never a silently short file.
//
// THREAD SAFETY: one thread per object; objects are move-only (owned through
// std::unique_ptr). Different objects may be used on different threads.

#include <memory>
#include <string>

#include <opencv2/core/mat.hpp>

#include "padface/core/status.h"

namespace padface::capture {

class VideoReader {
 public:
  // Opens `path` and its first video stream's decoder. Errors name the path:
  // not a media file, no video stream, no decoder for its codec.
  static Expected<std::unique_ptr<VideoReader>> Open(const std::string& path);
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  // The next frame as 8-bit BGR (a new buffer each call: the caller owns it);
  // false at the end of the stream or where decoding stopped (as OpenCV, a
  // decode error ends the stream).
  bool Read(cv::Mat* bgr);

  // Presentation time of the frame last read, milliseconds from the
  // stream's start time (OpenCV's CAP_PROP_POS_MSEC); 0 when it has none.
  double PositionMs() const;
  // OpenCV's CAP_PROP_FPS: the stream's average frame rate, else the
  // guessed rate, else 1 / time base.
  double Fps() const;
  // OpenCV's CAP_PROP_FRAME_COUNT: the container's count, else duration x
  // fps rounded; an estimate.
  double FrameCount() const;
  // Frame size after rotation (CAP_PROP_FRAME_WIDTH / HEIGHT), from the
  // decoder before the first frame.
  int Width() const;
  int Height() const;

 private:
  struct Impl;
  explicit VideoReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

enum class VideoCodec {
  kFfv1,   // lossless, BGR0 planes as OpenCV writes FFV1 (.mkv, .avi)
  kMpeg4,  // MPEG-4 part 2, "mp4v" (.mp4, .mov, .m4v), yuv420p
  kMjpeg,  // Motion JPEG (.avi), yuvj420p
};

class VideoWriter {
 public:
  // Creates `path` (the container from its extension) for frames of
  // `width` x `height` at `fps`. Errors name the path.
  static Expected<std::unique_ptr<VideoWriter>> Open(const std::string& path, VideoCodec codec,
                                                     double fps, int width, int height);
  ~VideoWriter();  // closes (errors then are lost: call Close() to see them)
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Requires: `bgr` is 8-bit BGR of the writer's size.
  Status Write(const cv::Mat& bgr);
  // Flushes the encoder, writes the trailer (the index) and closes the file;
  // every write is checked. Idempotent: the second call returns the first's result.
  Status Close();

 private:
  struct Impl;
  explicit VideoWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace padface::capture
