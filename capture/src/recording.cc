// Recording reader: a video plus its sidecar JSON's recorded timestamps.
#include "padface/capture/recording.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <system_error>

#include "padface/core/io.h"

namespace padface {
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
  try {
    j = json::parse(json_text);
  } catch (const json::parse_error& e) {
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
  if ((*version)->get<int>() != kVersion)
    return Error{origin + ": field 'version' is " + std::to_string((*version)->get<int>()) +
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
      auto f = Field(src, name, "source.", origin, &json::is_number_integer, "an integer");
      if (!f) return f.error();
      *out = (*f)->get<int>();
      if (*out <= 0) return Error{origin + ": field 'source." + name + "' must be positive"};
    }
    auto fps = Field(src, "fps", "source.", origin, &json::is_number, "a number");
    if (!fps) return fps.error();
    s.fps = (*fps)->get<double>();
    if (!(s.fps >= 0 && std::isfinite(s.fps)))
      return Error{origin + ": field 'source.fps' must be a non-negative number"};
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
  auto count = Field(j, "frame_count", "", origin, &json::is_number_integer, "an integer");
  if (!count) return count.error();
  s.frame_count = (*count)->get<int>();
  if (s.frame_count <= 0)
    return Error{origin + ": field 'frame_count' must be positive (got " +
                 std::to_string(s.frame_count) + ")"};
  auto ts = Field(j, "timestamps_s", "", origin, &json::is_array, "an array");
  if (!ts) return ts.error();
  for (size_t i = 0; i < (*ts)->size(); ++i) {
    const json& t = (**ts)[i];
    if (!t.is_number() || !std::isfinite(t.get<double>()))
      return Error{origin + ": field 'timestamps_s[" + std::to_string(i) +
                   "]' must be a finite number"};
    const double v = t.get<double>();
    if (i > 0 && !(v > s.timestamps_s.back()))
      return Error{origin + ": field 'timestamps_s' must increase: [" + std::to_string(i) + "] = " +
                   std::to_string(v) + " follows " + std::to_string(s.timestamps_s.back())};
    s.timestamps_s.push_back(v);
  }
  if (static_cast<int>(s.timestamps_s.size()) != s.frame_count)
    return Error{origin + ": field 'timestamps_s' has " + std::to_string(s.timestamps_s.size()) +
                 " entries but 'frame_count' is " + std::to_string(s.frame_count)};
  if (auto it = j.find("source_frame_index"); it != j.end()) {
    if (!it->is_array()) return Error{origin + ": field 'source_frame_index' must be an array"};
    for (size_t i = 0; i < it->size(); ++i) {
      if (!(*it)[i].is_number_integer())
        return Error{origin + ": field 'source_frame_index[" + std::to_string(i) +
                     "]' must be an integer"};
      s.source_frame_index.push_back((*it)[i].get<int64_t>());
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
  return std::unique_ptr<FrameSource>(
      std::make_unique<RecordingSource>(std::move(*video), std::move(*sidecar), sidecar_path));
}

}  // namespace padface
