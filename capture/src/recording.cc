// Recording reader: a video plus its sidecar JSON's recorded timestamps.
#include "padface/capture/recording.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <system_error>

#include "padface/core/io.h"
#include "padface/core/text.h"

namespace padface::capture {
namespace {

using nlohmann::json;

constexpr const char* kSchema = "padface.recording";
constexpr int kVersion = 1;

// The field `name` of `obj` (path `where` for messages), which must exist and
// pass `check`.
Expected<const json*> Field(const json& obj, const std::string& name, const std::string& where,
                            const std::string& origin, bool (json::*check)() const,
                            const char* expected) {
  auto it = obj.find(name);
  if (it == obj.end()) return Error{origin + ": field '" + where + name + "' is missing"};
  if (!((*it).*check)())
    return Error{origin + ": field '" + where + name + "' must be " + expected + " (got " +
                 it->type_name() + ")"};
  return &*it;
}

// Limits of the sidecar's numbers (documented in recording.h).
constexpr int64_t kMaxSidePx = 16384;
constexpr int64_t kMaxFrames = 100000000;
constexpr double kMaxTimestampS = 1e7;  // about 116 days
constexpr double kMaxFps = 1000;

// An integer field within [lo, hi] (JSON integers past 64 bits and numbers
// written with a fraction or exponent are refused, not truncated).
Expected<int64_t> IntField(const json& obj, const std::string& name, const std::string& where,
                           const std::string& origin, int64_t lo, int64_t hi) {
  auto f = Field(obj, name, where, origin, &json::is_number_integer, "an integer");
  if (!f) return f.error();
  const json& v = **f;
  const bool fits = v.is_number_unsigned() ? v.get<uint64_t>() <= static_cast<uint64_t>(hi)
                                           : v.get<int64_t>() >= lo && v.get<int64_t>() <= hi;
  if (!fits || v.get<int64_t>() < lo)
    return Error{origin + ": field '" + where + name + "' must be in [" + std::to_string(lo) +
                 ", " + std::to_string(hi) + "] (got " + v.dump() + ")"};
  return v.get<int64_t>();
}

class RecordingSource final : public FrameSource {
 public:
  RecordingSource(std::unique_ptr<FrameSource> video, RecordingSidecar sidecar,
                  std::string sidecar_path)
      : video_(std::move(video)),
        sidecar_(std::move(sidecar)),
        sidecar_path_(std::move(sidecar_path)),
        info_(video_->info()) {
    info_.frame_count = sidecar_.frame_count;
    if (sidecar_.fps > 0) info_.fps = sidecar_.fps;
  }

  Expected<std::optional<Frame>> Next() override {
    auto next = video_->Next();
    if (!next) return next.error();
    const int n = sidecar_.frame_count;
    if (!next->has_value()) {
      if (decoded_ != n) {
        return Error{info_.path + ": decoded " + std::to_string(decoded_) + " frames but " +
                     sidecar_path_ + " field 'frame_count' says " + std::to_string(n)};
      }
      return std::optional<Frame>();
    }
    if (decoded_ >= n) {
      return Error{info_.path + ": holds more frames than the " + std::to_string(n) + " of " +
                   sidecar_path_ + " field 'frame_count' (frame " + std::to_string(decoded_) +
                   " has no recorded timestamp)"};
    }
    Frame f = std::move(**next);
    f.timestamp_s = sidecar_.timestamps_s[decoded_] - sidecar_.timestamps_s[0];
    ++decoded_;
    return std::optional<Frame>(std::move(f));
  }

  const SourceInfo& info() const override { return info_; }

 private:
  std::unique_ptr<FrameSource> video_;
  RecordingSidecar sidecar_;
  std::string sidecar_path_;
  SourceInfo info_;
  int decoded_ = 0;
};

}  // namespace

std::string RecordingSidecarPath(const std::string& video_path) { return video_path + ".json"; }

bool HasRecordingSidecar(const std::string& video_path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(RecordingSidecarPath(video_path), ec);
}

Expected<RecordingSidecar> ParseRecordingSidecar(const std::string& json_text,
                                                 const std::string& origin) {
  json j;
  if (Status st = CheckJsonNesting(json_text, kMaxJsonNesting, origin); !st) return st.error();
  try {
    j = json::parse(json_text);
  } catch (const json::exception& e) {  // syntax, and numbers beyond a double (1e400)
    return Error{origin + ": not valid JSON: " + e.what()};
  }
  if (!j.is_object()) return Error{origin + ": must hold a JSON object"};
  RecordingSidecar s;
  auto schema = Field(j, "schema", "", origin, &json::is_string, "a string");
  if (!schema) return schema.error();
  if ((*schema)->get<std::string>() != kSchema)
    return Error{origin + ": field 'schema' is '" + (*schema)->get<std::string>() +
                 "', expected '" + kSchema + "' (not a padface recording sidecar)"};
  auto version = Field(j, "version", "", origin, &json::is_number_integer, "an integer");
  if (!version) return version.error();
  if (**version != kVersion)
    return Error{origin + ": field 'version' is " + (*version)->dump() +
                 "; this padface reads version " + std::to_string(kVersion)};
  if (auto v = Field(j, "padface_version", "", origin, &json::is_string, "a string"); v) {
    s.padface_version = (*v)->get<std::string>();
  } else {
    return v.error();
  }
  auto source = Field(j, "source", "", origin, &json::is_object, "an object");
  if (!source) return source.error();
  {
    const json& src = **source;
    auto kind = Field(src, "kind", "source.", origin, &json::is_string, "a string");
    if (!kind) return kind.error();
    s.source_kind = (*kind)->get<std::string>();
    if (s.source_kind != "camera" && s.source_kind != "file")
      return Error{origin + ": field 'source.kind' is '" + s.source_kind +
                   "', expected 'camera' or 'file'"};
    if (auto it = src.find("path"); it != src.end() && it->is_string())
      s.source_path = it->get<std::string>();
    if (auto it = src.find("pixel_format"); it != src.end() && it->is_string())
      s.pixel_format = it->get<std::string>();
    for (const auto& [name, out] :
         {std::pair<const char*, int*>{"width", &s.width_px}, {"height", &s.height_px}}) {
      auto f = IntField(src, name, "source.", origin, 1, kMaxSidePx);
      if (!f) return f.error();
      *out = static_cast<int>(*f);
    }
    auto fps = Field(src, "fps", "source.", origin, &json::is_number, "a number");
    if (!fps) return fps.error();
    s.fps = (*fps)->get<double>();
    if (!(s.fps >= 0 && s.fps <= kMaxFps))
      return Error{origin + ": field 'source.fps' must be in [0, " + FormatNumber(kMaxFps) +
                   "] (0: unknown), got " + FormatNumber(s.fps)};
    if (auto it = src.find("camera"); it != src.end()) s.camera_json = it->dump();
  }
  if (auto f = Field(j, "codec", "", origin, &json::is_string, "a string"); f) {
    s.codec = (*f)->get<std::string>();
  } else {
    return f.error();
  }
  if (auto f = Field(j, "container", "", origin, &json::is_string, "a string"); f) {
    s.container = (*f)->get<std::string>();
  } else {
    return f.error();
  }
  auto count = IntField(j, "frame_count", "", origin, 1, kMaxFrames);
  if (!count) return count.error();
  s.frame_count = static_cast<int>(*count);
  auto ts = Field(j, "timestamps_s", "", origin, &json::is_array, "an array");
  if (!ts) return ts.error();
  for (size_t i = 0; i < (*ts)->size(); ++i) {
    const json& t = (**ts)[i];
    if (!t.is_number() || !std::isfinite(t.get<double>()))
      return Error{origin + ": field 'timestamps_s[" + std::to_string(i) +
                   "]' must be a finite number"};
    const double v = t.get<double>();
    if (!(std::abs(v) <= kMaxTimestampS))
      return Error{origin + ": field 'timestamps_s[" + std::to_string(i) + "]' must be in [-" +
                   FormatNumber(kMaxTimestampS) + ", " + FormatNumber(kMaxTimestampS) +
                   "] seconds, got " + FormatNumber(v)};
    if (i > 0 && !(v > s.timestamps_s.back()))
      return Error{origin + ": field 'timestamps_s' must increase: [" + std::to_string(i) + "] = " +
                   FormatNumber(v) + " follows " + FormatNumber(s.timestamps_s.back())};
    s.timestamps_s.push_back(v);
  }
  if (static_cast<int>(s.timestamps_s.size()) != s.frame_count)
    return Error{origin + ": field 'timestamps_s' has " + std::to_string(s.timestamps_s.size()) +
                 " entries but 'frame_count' is " + std::to_string(s.frame_count)};
  if (auto it = j.find("source_frame_index"); it != j.end()) {
    if (!it->is_array()) return Error{origin + ": field 'source_frame_index' must be an array"};
    for (size_t i = 0; i < it->size(); ++i) {
      const json& v = (*it)[i];
      if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<uint64_t>() > INT64_MAX) ||
          v.get<int64_t>() < 0)
        return Error{origin + ": field 'source_frame_index[" + std::to_string(i) +
                     "]' must be an integer >= 0 (got " + v.dump() + ")"};
      s.source_frame_index.push_back(v.get<int64_t>());
    }
    if (static_cast<int>(s.source_frame_index.size()) != s.frame_count)
      return Error{origin + ": field 'source_frame_index' has " +
                   std::to_string(s.source_frame_index.size()) + " entries but 'frame_count' is " +
                   std::to_string(s.frame_count)};
  }
  return s;
}

Expected<std::unique_ptr<FrameSource>> OpenRecording(const std::string& video_path,
                                                     const SourceOptions& options) {
  const std::string sidecar_path = RecordingSidecarPath(video_path);
  if (!HasRecordingSidecar(video_path)) return OpenFrameSource(video_path, options);
  auto text = ReadFile(sidecar_path);
  if (!text) return text.error();
  auto sidecar = ParseRecordingSidecar(*text, sidecar_path);
  if (!sidecar) return sidecar.error();
  auto video = OpenFrameSource(video_path, options);
  if (!video) return video.error();
  if ((*video)->info().kind != SourceKind::kVideoFile)
    return Error{video_path + ": a recording must be a video file"};
  const SourceInfo& vi = (*video)->info();
  if (vi.width_px != sidecar->width_px || vi.height_px != sidecar->height_px)
    return Error{sidecar_path + ": fields 'source.width' x 'source.height' are " +
                 std::to_string(sidecar->width_px) + "x" + std::to_string(sidecar->height_px) +
                 " but the clip " + video_path + " is " + std::to_string(vi.width_px) + "x" +
                 std::to_string(vi.height_px) + " (a sidecar of another clip?)"};
  return std::unique_ptr<FrameSource>(
      std::make_unique<RecordingSource>(std::move(*video), std::move(*sidecar), sidecar_path));
}

}  // namespace padface::capture
