// Frame sources: video files through FFmpeg (video_codec.h), still images and
// folders of images through libpng/libjpeg/libtiff (image_codec.h), both
// decoding as OpenCV's videoio and imgcodecs do.
#include "padface/capture/frame_source.h"

#include "pnm_header.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "padface/capture/image_codec.h"
#include "padface/capture/video_codec.h"
#include "padface/core/bounded_queue.h"

namespace padface::capture {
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
  VideoFileSource(std::unique_ptr<VideoReader> cap, SourceInfo info, cv::Mat first, double first_ms,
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
      if (!cap_->Read(&image) || image.empty()) {
        done_ = true;
        cap_.reset();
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
      ms = cap_->PositionMs();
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
  std::unique_ptr<VideoReader> cap_;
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
  auto opened = VideoReader::Open(path);
  if (!opened) return opened.error();
  std::unique_ptr<VideoReader> cap = std::move(*opened);
  if (Status st = CheckImagePixels(cap->Width(), cap->Height(), path + ": the video"); !st)
    return st.error();
  cv::Mat first;
  if (!cap->Read(&first) || first.empty()) {
    return Error{path + ": the video holds no decodable frame (corrupt or truncated file?)"};
  }
  SourceInfo info;
  info.kind = SourceKind::kVideoFile;
  info.path = path;
  info.width_px = first.cols;
  info.height_px = first.rows;
  const double fps = cap->Fps();
  info.fps = std::isfinite(fps) && fps > 0 && fps < 1000 ? fps : 0.0;
  const double count = cap->FrameCount();
  info.frame_count = std::isfinite(count) && count > 0 ? static_cast<int>(count) : -1;
  const double ms = cap->PositionMs();
  return std::unique_ptr<FrameSource>(std::make_unique<VideoFileSource>(
      std::move(cap), info, ToBgr8(first), std::isfinite(ms) ? ms : 0.0,
      options.image_sequence_fps));
}

}  // namespace

namespace {

uint32_t Be32(std::string_view b, size_t i) {
  return (uint32_t(uint8_t(b[i])) << 24) | (uint32_t(uint8_t(b[i + 1])) << 16) |
         (uint32_t(uint8_t(b[i + 2])) << 8) | uint32_t(uint8_t(b[i + 3]));
}
uint32_t Be16(std::string_view b, size_t i) {
  return (uint32_t(uint8_t(b[i])) << 8) | uint32_t(uint8_t(b[i + 1]));
}
int64_t Le32(std::string_view b, size_t i) {
  return static_cast<int32_t>(uint32_t(uint8_t(b[i])) | (uint32_t(uint8_t(b[i + 1])) << 8) |
                              (uint32_t(uint8_t(b[i + 2])) << 16) |
                              (uint32_t(uint8_t(b[i + 3])) << 24));
}

// Netpbm: "P1".."P7"-style magic, then width and height as decimal numbers
// (comments after '#').
std::optional<ImageSize> PnmSize(std::string_view b) {
  size_t i = 2;
  long v[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    internal::SkipPnmSpaceAndComments(b, &i);
    if (i >= b.size() || !std::isdigit(static_cast<unsigned char>(b[i]))) return std::nullopt;
    while (i < b.size() && std::isdigit(static_cast<unsigned char>(b[i]))) {
      if (v[k] > 1000000000L) return ImageSize{1L << 40, 1L << 40};  // absurd: over any limit
      v[k] = v[k] * 10 + (b[i++] - '0');
    }
  }
  return ImageSize{v[0], v[1]};
}

}  // namespace

std::optional<ImageSize> PeekImageSize(std::string_view b) {
  if (b.size() >= 24 && b.substr(0, 8) == "\x89PNG\r\n\x1a\n" && b.substr(12, 4) == "IHDR")
    return ImageSize{Be32(b, 16), Be32(b, 20)};
  if (b.size() >= 26 && b.substr(0, 2) == "BM") {
    const int64_t w = Le32(b, 18), h = Le32(b, 22);
    return ImageSize{std::abs(w), std::abs(h)};  // negative height: top-down rows
  }
  if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') return PnmSize(b);
  if (b.size() >= 4 && uint8_t(b[0]) == 0xFF && uint8_t(b[1]) == 0xD8) {
    // JPEG: walk the marker segments to the first start-of-frame.
    size_t i = 2;
    while (i + 4 <= b.size()) {
      if (uint8_t(b[i]) != 0xFF) return std::nullopt;
      const uint8_t m = uint8_t(b[i + 1]);
      if (m == 0xFF) {
        ++i;
        continue;
      }
      if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {
        i += 2;
        continue;
      }
      const uint32_t len = Be16(b, i + 2);
      const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
      if (sof) {
        if (i + 9 > b.size()) return std::nullopt;
        return ImageSize{Be16(b, i + 7), Be16(b, i + 5)};
      }
      if (len < 2) return std::nullopt;
      i += 2 + len;
    }
  }
  return std::nullopt;
}

Expected<cv::Mat> ReadImageBgr(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return Error{path + ": no such image file"};
  {
    // The header's claimed size, before OpenCV allocates for it.
    std::ifstream in(path, std::ios::binary);
    std::string head(1 << 16, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<size_t>(in.gcount()));
    if (auto size = PeekImageSize(head)) {
      if (Status st = CheckImagePixels(size->width, size->height, path + ": the image"); !st)
        return st.error();
    }
  }
  auto m = DecodeImageFile(path);
  if (!m) return m.error();
  if (m->empty()) return Error{path + ": the image holds no pixels"};
  return ToBgr8(*m);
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

namespace {

class DecodeAheadSource final : public FrameSource {
 public:
  DecodeAheadSource(std::unique_ptr<FrameSource> inner, int frames)
      : inner_(std::move(inner)), info_(inner_->info()), queue_(static_cast<size_t>(frames)) {
    thread_ = std::thread([this] { Run(); });
  }
  ~DecodeAheadSource() override {
    queue_.Close();
    thread_.join();
  }

  Expected<std::optional<Frame>> Next() override {
    if (last_) return *last_;  // the end, again (also after an error, as the file sources)
    Item item = queue_.Pop();
    if (!item.ok() || !item->has_value()) last_ = Item(std::optional<Frame>());
    return item;
  }
  const SourceInfo& info() const override { return info_; }

 private:
  using Item = Expected<std::optional<Frame>>;

  void Run() {
    for (;;) {
      Item item = inner_->Next();
      const bool last = !item.ok() || !item->has_value();
      if (!queue_.Push(std::move(item)) || last) return;
    }
  }

  std::unique_ptr<FrameSource> inner_;  // the decode thread's alone
  const SourceInfo info_;
  BoundedQueue<Item> queue_;
  std::optional<Item> last_;  // the consumer's: set once the end or an error was returned
  std::thread thread_;
};

}  // namespace

std::unique_ptr<FrameSource> DecodeAhead(std::unique_ptr<FrameSource> source, int frames) {
  PADFACE_CHECK(source != nullptr, "DecodeAhead: no source");
  PADFACE_CHECK(frames >= 1, "DecodeAhead: frames must be at least 1");
  return std::make_unique<DecodeAheadSource>(std::move(source), frames);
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

}  // namespace padface::capture
