#pragma once
// Frame sources: where frames come from (video files, images, image folders;
// later a V4L2 camera behind the same interface).
//
// WHAT THIS REPRESENTS: a FrameSource yields frames in order, each with its
// index (0-based, consecutive), a timestamp in seconds from the start of the
// source (video: the container's presentation time where it is known, else
// index / fps; images: index / nominal_fps) and the image as 8-bit BGR.
// Next() returns:
//   - a Frame,
//   - std::nullopt at the normal end of the source,
//   - an Error when decoding failed; the frames yielded before it stay valid,
//     and the message names the file and the index where decoding stopped.
// A source is single-pass; the live camera will differ only in that Next()
// blocks until the next frame.
//
// THREAD SAFETY: one thread per source; sources are move-only.

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "padface/core/status.h"

namespace padface::capture {

struct Frame {
  int index = 0;                // 0-based, consecutive
  double timestamp_s = 0.0;     // seconds since the first frame of the source
  cv::Mat image_bgr;            // 8-bit, 3 channels, owned (not a view)
};

enum class SourceKind { kVideoFile, kImage, kImageSequence, kCamera };

struct SourceInfo {
  SourceKind kind = SourceKind::kVideoFile;
  std::string path;           // what was opened
  int width_px = 0;           // of the first frame
  int height_px = 0;
  double fps = 0.0;           // nominal frames per second (0: unknown)
  int frame_count = -1;       // container's count, an estimate; -1 unknown
  bool is_still = false;      // single image(s): temporal filtering off
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame, nullopt at the end, or an error naming the file.
  virtual Expected<std::optional<Frame>> Next() = 0;
  virtual const SourceInfo& info() const = 0;
};

struct SourceOptions {
  // Timestamp step of image sequences and the fallback for videos without a
  // usable frame rate, frames per second.
  double image_sequence_fps = 25.0;
};

// Opens a video file, a single image or a folder of images (sorted by file
// name; files OpenCV cannot read as images are skipped). Fails with a message
// naming the path when it does not exist, is not readable, holds no decodable
// frame, or is an empty folder.
Expected<std::unique_ptr<FrameSource>> OpenFrameSource(const std::string& path,
                                                       const SourceOptions& options = {});

// The same, for an explicit list of image files (e.g. a glob the shell
// expanded), in the given order.
Expected<std::unique_ptr<FrameSource>> OpenImageList(const std::vector<std::string>& paths,
                                                     const SourceOptions& options = {});

// Decoding ahead: wraps `source` so that a background thread decodes up to
// `frames` frames ahead of the caller (frames >= 1), overlapping the decode
// of frame i+1 with the caller's work on frame i. The frames, their indices,
// timestamps, the end and any error come out exactly as from `source`, in
// the same order; after the end or an error, every later Next() returns the
// end, as the file sources do. Memory: at most `frames` decoded images besides the caller's.
// THREAD SAFETY: as any source, one caller thread; `source` is used only by
// the decode thread from here on, and `info()` is a copy taken before it
// started. Destroying the wrapper stops the thread after the frame it is
// decoding (it never blocks on a full queue then).
std::unique_ptr<FrameSource> DecodeAhead(std::unique_ptr<FrameSource> source, int frames = 4);

// The decoded-size limit: an image or video frame is refused before it is
// decoded (allocated) when its header claims more pixels or a longer side.
inline constexpr long kMaxImagePixels = 40L * 1000 * 1000;  // 40 megapixels
inline constexpr int kMaxImageSide = 16384;

// The width and height an image file's header claims (PNG, JPEG, BMP, PNM),
// from its first bytes (4 KB suffice for PNG, BMP and PNM; JPEG may need
// more); nullopt for other formats or a header that cannot be read.
struct ImageSize {
  long width = 0, height = 0;
};
std::optional<ImageSize> PeekImageSize(std::string_view bytes);

// Reads one image as 8-bit BGR (grey and 16-bit images are converted).
// Refuses an image whose header claims more than kMaxImagePixels (or a side
// longer than kMaxImageSide) before decoding it.
Expected<cv::Mat> ReadImageBgr(const std::string& path);

}  // namespace padface::capture
