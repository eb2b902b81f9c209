#include "padface/capture/recording_writer.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <sys/stat.h>

#include "padface/capture/video_check.h"
#include "padface/capture/video_codec.h"
#include "padface/core/io.h"

namespace padface::capture {

struct RecordingWriter::Impl {
  std::string path;
  RecordingSource source;
  RecordingWriterOptions options;
  std::unique_ptr<VideoWriter> video;
  std::vector<double> timestamps_s;
  std::vector<int> source_index;
  double first_timestamp_s = 0.0;
  bool closed = false;
  // Set when `path` already held a file: the new recording (and its sidecar)
  // is written beside it and renamed over it only once complete.
  std::optional<AtomicOutput> replace;

  std::string WritePath() const { return replace ? replace->write_path() : path; }

  std::string Sidecar() const {
    nlohmann::ordered_json src;
    src["kind"] = source.is_camera ? "camera" : "file";
    src["path"] = source.path;
    src["pixel_format"] = source.pixel_format;
    src["width"] = source.width_px;
    src["height"] = source.height_px;
    src["fps"] = source.fps;
    if (source.camera) {
      src["camera"] = {{"driver", source.camera->driver},
                       {"card", source.camera->card},
                       {"bus_info", source.camera->bus_info}};
    }
    nlohmann::ordered_json j;
    j["schema"] = "padface.recording";
    j["version"] = 1;
    j["padface_version"] = PADFACE_VERSION;
    j["source"] = src;
    j["codec"] = "FFV1";
    j["container"] = "matroska";
    j["frame_count"] = timestamps_s.size();
    j["timestamps_s"] = timestamps_s;
    j["source_frame_index"] = source_index;
    return j.dump() + "\n";
  }
  // The sidecar beside the file being written (the final one once renamed).
  Status WriteSidecar() const {
    return WriteFileAtomic(RecordingSidecarPath(WritePath()), Sidecar());
  }
};

RecordingWriter::RecordingWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RecordingWriter::RecordingWriter(RecordingWriter&&) noexcept = default;
RecordingWriter& RecordingWriter::operator=(RecordingWriter&&) noexcept = default;
RecordingWriter::~RecordingWriter() {
  if (impl_) (void)Close();
}

Expected<RecordingWriter> RecordingWriter::Open(const std::string& video_path,
                                                const RecordingSource& source,
                                                const RecordingWriterOptions& options) {
  if (source.width_px <= 0 || source.height_px <= 0 || !(source.fps > 0) ||
      !std::isfinite(source.fps))
    return Error{video_path + ": recording needs a frame size and a frame rate (got " +
                 std::to_string(source.width_px) + "x" + std::to_string(source.height_px) + " at " +
                 std::to_string(source.fps) + " fps)"};
  if (options.flush_every_frames < 1) return Error{"flush_every_frames must be >= 1"};
  std::string ext = std::filesystem::path(video_path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".mkv")
    return Error{video_path + ": a recording is FFV1 in Matroska: name it .mkv (got '" + ext +
                 "')"};
  auto impl = std::make_unique<Impl>();
  impl->path = video_path;
  impl->source = source;
  impl->options = options;
  struct stat st;
  if (::stat(video_path.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) return Error{video_path + ": not a regular file"};
    auto out = AtomicOutput::Begin(video_path);
    if (!out) return out.error();
    impl->replace.emplace(std::move(*out));
  } else if (std::filesystem::path(video_path).filename().string().size() > 250) {
    return Error{video_path + ": cannot write: file name too long (the sidecar adds .json)"};
  }
  auto video = VideoWriter::Open(impl->WritePath(), VideoCodec::kFfv1, source.fps,
                                 source.width_px, source.height_px);
  if (!video)
    return Error{video_path + ": cannot write FFV1/Matroska here (is the folder writable?): " +
                 video.error().message};
  impl->video = std::move(*video);
  return RecordingWriter(std::move(impl));
}

Status RecordingWriter::Add(const cv::Mat& image_bgr, double timestamp_s, int source_frame_index) {
  Impl& m = *impl_;
  if (m.closed) return Error{m.path + ": recording already closed"};
  if (image_bgr.type() != CV_8UC3 || image_bgr.cols != m.source.width_px ||
      image_bgr.rows != m.source.height_px)
    return Error{m.path + ": frame " + std::to_string(source_frame_index) + " is " +
                 std::to_string(image_bgr.cols) + "x" + std::to_string(image_bgr.rows) +
                 ", the recording " + std::to_string(m.source.width_px) + "x" +
                 std::to_string(m.source.height_px) + " BGR8"};
  if (m.timestamps_s.empty()) m.first_timestamp_s = timestamp_s;
  if (Status st = m.video->Write(image_bgr); !st) return st;
  m.timestamps_s.push_back(timestamp_s - m.first_timestamp_s);
  m.source_index.push_back(source_frame_index);
  if (m.timestamps_s.size() % static_cast<size_t>(m.options.flush_every_frames) == 0)
    return m.WriteSidecar();
  return Status::Ok();
}

Status RecordingWriter::Close() {
  Impl& m = *impl_;
  if (m.closed) return Status::Ok();
  m.closed = true;
  const Status closed = m.video->Close();
  if (m.timestamps_s.empty()) {
    if (m.replace) {
      (void)std::remove(RecordingSidecarPath(m.WritePath()).c_str());
      m.replace->Abort();
    }
    return Status::Ok();
  }
  if (!closed) return closed;
  // The file is read back too: its first frame decodes and it holds every frame.
  if (Status st = VerifyVideoFile(m.WritePath(), m.path, static_cast<int>(m.timestamps_s.size()));
      !st)
    return st;
  if (!m.replace) return m.WriteSidecar();
  const std::string tmp_sidecar = RecordingSidecarPath(m.WritePath());
  if (Status st = m.replace->Commit(); !st) return st;
  (void)std::remove(tmp_sidecar.c_str());
  return WriteFileAtomic(RecordingSidecarPath(m.path), m.Sidecar());
}

int RecordingWriter::frame_count() const { return static_cast<int>(impl_->timestamps_s.size()); }
const std::string& RecordingWriter::video_path() const { return impl_->path; }

}  // namespace padface::capture
