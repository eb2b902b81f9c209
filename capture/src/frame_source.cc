// Frame sources over OpenCV: video files through the FFmpeg backend, still
// images and folders of images through imgcodecs.
#include "padface/capture/frame_source.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace padface {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool HasImageExtension(const fs::path& p) {
  static const char* kExt[] = {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff",
                               ".ppm", ".pgm", ".pbm", ".webp", ".jp2"};
  const std::string e = Lower(p.extension().string());
  for (const char* k : kExt) {
    if (e == k) return true;
  }
  return false;
}

cv::Mat ToBgr8(const cv::Mat& in) {
  cv::Mat m = in;
  if (m.depth() != CV_8U) {
    double max_val = m.depth() == CV_16U ? 65535.0 : 1.0;
    if (m.depth() == CV_16U || m.depth() == CV_32F || m.depth() == CV_64F) {
      m.convertTo(m, CV_8U, 255.0 / max_val);
    } else {
      m.convertTo(m, CV_8U);
    }
  }
  if (m.channels() == 1) {
    cv::cvtColor(m, m, cv::COLOR_GRAY2BGR);
  } else if (m.channels() == 4) {
    cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  }
  return m;
}

// ---------------------------------------------------------------------------
class VideoFileSource final : public FrameSource {
 public:
  VideoFileSource(cv::VideoCapture cap, SourceInfo info, cv::Mat first, double first_ms,
                  double fallback_fps)
      : cap_(std::move(cap)), info_(std::move(info)), pending_(std::move(first)),
        first_ms_(first_ms), fps_(info_.fps > 0 ? info_.fps : fallback_fps) {}

  Expected<std::optional<Frame>> Next() override {
    if (done_) return std::optional<Frame>();
    cv::Mat image;
    double ms = -1.0;
    if (!pending_.empty()) {
      image = std::move(pending_);
      pending_ = cv::Mat();
      ms = first_ms_;
    } else {
      if (!cap_.read(image) || image.empty()) {
        done_ = true;
        cap_.release();
        // A container that announced clearly more frames than it gave is
        // truncated or corrupt: report where decoding stopped.
        const int expected = info_.frame_count;
        if (expected > 0 && next_index_ < expected - std::max(3, expected / 50)) {
          return Error{info_.path + ": decoding stopped at frame " + std::to_string(next_index_) +
                       " of about " + std::to_string(expected) +
                       " (truncated or corrupt file); the frames before it are valid"};
        }
        return std::optional<Frame>();
      }
      ms = cap_.get(cv::CAP_PROP_POS_MSEC);
    }
    Frame f;
    f.index = next_index_++;
    // Container time where it is usable (finite and increasing), else the
    // nominal frame rate.
    double t = std::isfinite(ms) && ms >= 0 ? (ms - first_ms_) / 1000.0 : -1.0;
    if (f.index == 0) {
      t = 0.0;
    } else if (!(t > last_t_)) {
      t = last_t_ + 1.0 / fps_;
    }
    last_t_ = t;
    f.timestamp_s = t;
    f.image_bgr = ToBgr8(image);
    return std::optional<Frame>(std::move(f));
  }

  const SourceInfo& info() const override { return info_; }

 private:
  cv::VideoCapture cap_;
  SourceInfo info_;
  cv::Mat pending_;
  double first_ms_ = 0.0;
  double fps_;
  int next_index_ = 0;
  double last_t_ = 0.0;
  bool done_ = false;
};

// ---------------------------------------------------------------------------
class ImageListSource final : public FrameSource {
 public:
  ImageListSource(std::vector<std::string> paths, SourceInfo info, cv::Mat first, double fps)
      : paths_(std::move(paths)), info_(std::move(info)), first_(std::move(first)), fps_(fps) {}

  Expected<std::optional<Frame>> Next() override {
    if (next_ >= paths_.size()) return std::optional<Frame>();
    cv::Mat image;
    if (next_ == 0 && !first_.empty()) {
      image = std::move(first_);
      first_ = cv::Mat();
    } else {
      auto read = ReadImageBgr(paths_[next_]);
      if (!read) {
        const size_t at = next_;
        next_ = paths_.size();
        return Error{read.error().message + " (image " + std::to_string(at) + " of " +
                     std::to_string(paths_.size()) + " in " + info_.path + ")"};
      }
      image = std::move(*read);
    }
    Frame f;
    f.index = static_cast<int>(next_);
    f.timestamp_s = static_cast<double>(next_) / fps_;
    f.image_bgr = std::move(image);
    ++next_;
    return std::optional<Frame>(std::move(f));
  }

  const SourceInfo& info() const override { return info_; }

 private:
  std::vector<std::string> paths_;
  SourceInfo info_;
  cv::Mat first_;
  double fps_;
  size_t next_ = 0;
};

Expected<std::unique_ptr<FrameSource>> OpenVideo(const std::string& path,
                                                 const SourceOptions& options) {
  cv::VideoCapture cap;
  try {
    cap.open(path, cv::CAP_FFMPEG);
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot open as a video: " + e.what()};
  }
  if (!cap.isOpened()) {
    return Error{path + ": not a video or image that OpenCV's FFmpeg backend can decode"};
  }
  cv::Mat first;
  if (!cap.read(first) || first.empty()) {
    return Error{path + ": the video holds no decodable frame (corrupt or truncated file?)"};
  }
  SourceInfo info;
  info.kind = SourceKind::kVideoFile;
  info.path = path;
  info.width_px = first.cols;
  info.height_px = first.rows;
  const double fps = cap.get(cv::CAP_PROP_FPS);
  info.fps = std::isfinite(fps) && fps > 0 && fps < 1000 ? fps : 0.0;
  const double count = cap.get(cv::CAP_PROP_FRAME_COUNT);
  info.frame_count = std::isfinite(count) && count > 0 ? static_cast<int>(count) : -1;
  const double ms = cap.get(cv::CAP_PROP_POS_MSEC);
  return std::unique_ptr<FrameSource>(std::make_unique<VideoFileSource>(
      std::move(cap), info, ToBgr8(first), std::isfinite(ms) ? ms : 0.0,
      options.image_sequence_fps));
}

}  // namespace

Expected<cv::Mat> ReadImageBgr(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return Error{path + ": no such image file"};
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot decode image: " + e.what()};
  }
  if (m.empty()) return Error{path + ": not an image OpenCV can decode (corrupt or unsupported)"};
  return ToBgr8(m);
}

namespace {
Expected<std::unique_ptr<FrameSource>> MakeImageList(const std::vector<std::string>& paths,
                                                     const SourceOptions& options,
                                                     const std::string& name, bool folder) {
  if (paths.empty()) return Error{"no image files given"};
  auto first = ReadImageBgr(paths.front());
  if (!first) return first.error();
  SourceInfo info;
  info.kind = paths.size() == 1 && !folder ? SourceKind::kImage : SourceKind::kImageSequence;
  info.path = name;
  info.width_px = first->cols;
  info.height_px = first->rows;
  info.fps = options.image_sequence_fps;
  info.frame_count = static_cast<int>(paths.size());
  info.is_still = paths.size() == 1 && !folder;
  return std::unique_ptr<FrameSource>(std::make_unique<ImageListSource>(
      paths, info, std::move(*first), options.image_sequence_fps));
}
}  // namespace

Expected<std::unique_ptr<FrameSource>> OpenImageList(const std::vector<std::string>& paths,
                                                     const SourceOptions& options) {
  PADFACE_CHECK(options.image_sequence_fps > 0, "image_sequence_fps must be positive");
  const std::string name =
      paths.size() == 1 ? paths.front()
                        : (paths.empty() ? "" : fs::path(paths.front()).parent_path().string());
  return MakeImageList(paths, options, name, false);
}

Expected<std::unique_ptr<FrameSource>> OpenFrameSource(const std::string& path,
                                                       const SourceOptions& options) {
  PADFACE_CHECK(options.image_sequence_fps > 0, "image_sequence_fps must be positive");
  std::error_code ec;
  if (!fs::exists(path, ec)) return Error{path + ": no such file or folder"};
  if (fs::is_directory(path, ec)) {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(path, ec)) {
      if (e.is_regular_file() && HasImageExtension(e.path())) files.push_back(e.path().string());
    }
    if (ec) return Error{path + ": cannot list folder: " + ec.message()};
    if (files.empty()) return Error{path + ": the folder holds no image files"};
    std::sort(files.begin(), files.end());
    return MakeImageList(files, options, path, true);
  }
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) return Error{path + ": cannot read the file (permissions?)"};
    if (probe.peek() == std::ifstream::traits_type::eof()) return Error{path + ": the file is empty"};
  }
  if (HasImageExtension(path)) return OpenImageList({path}, options);
  return OpenVideo(path, options);
}

}  // namespace padface
