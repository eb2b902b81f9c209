#include "padface/runtime/regression.h"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "padface/capture/recording.h"
#include "padface/core/io.h"
#include "padface/core/text.h"
#include "padface/runtime/frame_sink.h"

namespace padface::runtime {
namespace {

using capture::HasRecordingSidecar;
using capture::OpenRecording;

namespace fs = std::filesystem;

// A finite number, else nullopt (empty, text, NaN or infinite: a NaN must
// never compare as "within tolerance").
std::optional<double> Number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

// A cell that claims a value it does not hold: NaN, infinite or not a number.
bool NotFinite(const std::string& s) { return !s.empty() && !Number(s); }

}  // namespace
// ---------------------------------------------------------------------------
// Quantities, their golden columns and tolerances.


const std::vector<Quantity>& Quantities() {
  static const std::vector<Quantity> q = {{"state", "fraction of frames", 0.0},
                                          {"timestamp", "s", 2e-6},
                                          {"confidence", "", 0.02},
                                          {"pose", "deg", 1.0},
                                          {"pep", "", 0.02},
                                          {"pad", "", 0.05},
                                          {"sigma", "", 0.02}};
  return q;
}

std::vector<std::string> ColumnsOf(const std::string& quantity) {
  if (quantity == "pose") return {"yaw_deg", "pitch_deg", "roll_deg"};
  if (quantity == "pep") {
    std::vector<std::string> c;
    for (const PepInfo& p : PepTable()) c.emplace_back(p.code);
    return c;
  }
  if (quantity == "pad") return {"P", "A", "D"};
  if (quantity == "sigma") return {"sigma_P", "sigma_A", "sigma_D"};
  return {quantity};
}

std::vector<std::string> GoldenColumns() {
  std::vector<std::string> c = {"frame"};
  for (const Quantity& q : Quantities())
    for (const std::string& col : ColumnsOf(q.name)) c.push_back(col);
  return c;
}


Tolerances DefaultTolerances() {
  Tolerances t;
  for (const Quantity& q : Quantities()) t[q.name] = q.default_tolerance;
  return t;
}

std::string KnownQuantities() {
  std::string s;
  for (const Quantity& q : Quantities()) s += (s.empty() ? "" : ", ") + std::string(q.name);
  return s;
}

bool IsQuantity(const std::string& name) {
  for (const Quantity& q : Quantities())
    if (name == q.name) return true;
  return false;
}

// "pep=0.02,pad=0.05" over *t. Fails naming the bad item.
Status ParseTolerances(const std::string& text, Tolerances* t) {
  if (text.empty()) return {};
  for (const std::string& item : SplitTrim(text, ',')) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos)
      return Error{"'" + item + "' is not QUANTITY=VALUE (quantities: " + KnownQuantities() +
                   ")"};
    const std::string key = Trim(item.substr(0, eq)), value = Trim(item.substr(eq + 1));
    if (!IsQuantity(key))
      return Error{"unknown quantity '" + key + "' (quantities: " + KnownQuantities() + ")"};
    auto v = ParseDouble(value);
    if (!v || !(*v >= 0 && *v <= 1e6))
      return Error{"'" + key + "=" + value + "': the tolerance must be a number in [0, 1e6]" +
                   (v ? "" : " (" + v.error().message + ")")};
    (*t)[key] = *v;
  }
  return {};
}

// The golden text of a replay: GoldenColumns() of its CSV.
Expected<std::string> GoldenText(const std::string& replay_csv, const std::string& origin) {
  auto table = CsvTable::Parse(replay_csv, origin);
  if (!table) return table.error();
  std::vector<size_t> cols;
  std::string out;
  for (const std::string& c : GoldenColumns()) {
    auto i = table->Column(c);
    if (!i) return Error{origin + ": no column " + c};
    cols.push_back(*i);
    out += (out.empty() ? "" : ",") + c;
  }
  out += "\n";
  for (size_t r = 0; r < table->rows(); ++r) {
    for (size_t k = 0; k < cols.size(); ++k)
      out += (k ? "," : "") + CsvField(table->At(r, cols[k]));
    out += "\n";
  }
  return out;
}

// ---------------------------------------------------------------------------
// Comparison.




Expected<Comparison> Compare(const CsvTable& golden, const CsvTable& actual) {
  Comparison c;
  c.golden_frames = static_cast<int>(golden.rows());
  c.actual_frames = static_cast<int>(actual.rows());
  std::map<std::string, std::pair<size_t, size_t>> col;  // name -> (golden, actual)
  for (const std::string& name : GoldenColumns()) {
    auto g = golden.Column(name);
    auto a = actual.Column(name);
    if (!g)
      return Error{golden.origin() + ": no column '" + name +
                   "' (an older golden? rewrite it with --update-golden)"};
    if (!a) return Error{actual.origin() + ": no column '" + name + "'"};
    col[name] = {*g, *a};
  }
  const size_t n = std::min(golden.rows(), actual.rows());
  const auto [gs, as] = col["state"];
  for (const Quantity& q : Quantities()) c.drift[q.name] = Drift{};
  for (size_t r = 0; r < n; ++r) {
    bool changed = false;
    for (const std::string& name : GoldenColumns())
      if (golden.At(r, col[name].first) != actual.At(r, col[name].second)) changed = true;
    if (changed) ++c.frames_changed;
    // The frame number as written, when it is a whole number an int holds
    // (a corrupt cell, e.g. 5e236, must not overflow the conversion); else
    // the row.
    const auto frame = Number(actual.At(r, col["frame"].second));
    const bool whole = frame && std::isfinite(*frame) && *frame >= 0 && *frame <= 1e9 &&
                       *frame == std::floor(*frame);
    const int f = whole ? static_cast<int>(*frame) : static_cast<int>(r);
    if (golden.At(r, gs) != actual.At(r, as)) {
      Drift& d = c.drift["state"];
      if (d.frames_differing++ == 0) d.frame = f;
      d.column = "state";
      continue;
    }
    for (const Quantity& q : Quantities()) {
      if (std::string(q.name) == "state") continue;
      Drift& d = c.drift[q.name];
      bool differs = false;
      for (const std::string& name : ColumnsOf(q.name)) {
        const std::string& gt = golden.At(r, col[name].first);
        const std::string& at = actual.At(r, col[name].second);
        // Equal text passes only for finite numbers or two empty cells: a NaN
        // in the golden or the replay is a failure, never a pass.
        if (gt == at && !NotFinite(gt)) continue;
        const auto gv = Number(gt), av = Number(at);
        const double diff = gv && av ? std::abs(*gv - *av) : INFINITY;  // missing or not finite
        if (!differs) ++d.frames_differing;
        differs = true;
        if (diff > d.max || d.frame < 0) {
          d.max = diff;
          d.frame = f;
          d.column = name;
        }
      }
    }
  }
  if (n > 0) c.drift["state"].max = static_cast<double>(c.drift["state"].frames_differing) / n;
  c.frames_changed += static_cast<int>(std::max(golden.rows(), actual.rows()) - n);
  return c;
}

std::vector<std::string> Failures(const Comparison& c, const Tolerances& tol) {
  std::vector<std::string> failures;
  if (c.golden_frames != c.actual_frames) {
    failures.push_back(fmt::format("frame count mismatch: the golden has {} frames, the replay {}",
                                   c.golden_frames, c.actual_frames));
  }
  for (const Quantity& q : Quantities()) {
    const Drift& d = c.drift.at(q.name);
    const double t = tol.at(q.name);
    if (!(d.max > t)) continue;
    failures.push_back(
        std::string(q.name) == "state"
            ? fmt::format("state: {} of {} frames ({:.4g}) differ, first at frame {}; "
                          "tolerance {:g}",
                          d.frames_differing, std::min(c.golden_frames, c.actual_frames), d.max,
                          d.frame, t)
            : fmt::format("{}: drift {:.6g} at frame {} ({}) exceeds tolerance {:g}", q.name,
                          d.max, d.frame, d.column, t));
  }
  return failures;
}

// ---------------------------------------------------------------------------
// The manifest.

// {"clips": [{"name", "clip", "golden", "tolerances": {quantity: value}}]}.
// Paths are relative to the manifest's folder; "data:REL" is REL in the data
// root (real clips that stay outside the repository).
Expected<std::vector<RegressionClip>> LoadManifest(const std::string& path,
                                                   const std::string& data_root,
                                                   std::vector<std::string>* missing_data) {
  auto text = ReadFile(path);
  if (!text) return text.error();
  return ParseManifest(*text, path, data_root, missing_data);
}

Expected<std::vector<RegressionClip>> ParseManifest(const std::string& text,
                                                    const std::string& path,
                                                    const std::string& data_root,
                                                    std::vector<std::string>* missing_data) {
  nlohmann::json j;
  if (Status st = CheckJsonNesting(text, kMaxJsonNesting, path); !st) return st.error();
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // syntax, and numbers beyond a double
    return Error{path + ": not valid JSON: " + e.what()};
  }
  if (!j.is_object() || !j.contains("clips") || !j["clips"].is_array())
    return Error{path + ": expected an object with a 'clips' array"};
  const fs::path base = fs::path(path).parent_path();
  std::vector<RegressionClip> jobs;
  for (size_t i = 0; i < j["clips"].size(); ++i) {
    const auto& e = j["clips"][i];
    const std::string where = fmt::format("{}: clips[{}]", path, i);
    for (const char* f : {"name", "clip", "golden"})
      if (!e.contains(f) || !e[f].is_string())
        return Error{where + ": field '" + f + "' must be a string"};
    RegressionClip job;
    job.name = e["name"].get<std::string>();
    const std::string clip = e["clip"].get<std::string>();
    if (clip.rfind("data:", 0) == 0) {
      job.clip = (fs::path(data_root) / clip.substr(5)).string();
      std::error_code ec;
      if (!fs::exists(job.clip, ec)) missing_data->push_back(job.name);
    } else {
      job.clip = (base / clip).string();
    }
    job.golden = (base / e["golden"].get<std::string>()).string();
    job.tol = DefaultTolerances();
    if (e.contains("tolerances")) {
      if (!e["tolerances"].is_object())
        return Error{where + ": field 'tolerances' must be an object"};
      for (const auto& [k, v] : e["tolerances"].items()) {
        if (!IsQuantity(k))
          return Error{where + ": tolerances: unknown quantity '" + k +
                       "' (quantities: " + KnownQuantities() + ")"};
        if (!v.is_number() || !(v.get<double>() >= 0 && v.get<double>() <= 1e6))
          return Error{where + ": tolerances." + k + " must be a number in [0, 1e6]"};
        job.tol[k] = v.get<double>();
      }
    }
    jobs.push_back(std::move(job));
  }
  return jobs;
}

Expected<std::vector<RegressionClip>> SelectClips(std::vector<RegressionClip> clips,
                                                  const std::vector<std::string>& names,
                                                  const Tolerances& overrides,
                                                  const std::string& manifest) {
  for (const std::string& want : names) {
    if (std::none_of(clips.begin(), clips.end(),
                     [&](const RegressionClip& c) { return c.name == want; }))
      return Error{manifest + " has no clip named '" + want + "'"};
  }
  std::vector<RegressionClip> out;
  for (RegressionClip& c : clips) {
    if (!names.empty() && std::find(names.begin(), names.end(), c.name) == names.end()) continue;
    for (const auto& [quantity, value] : overrides) c.tol[quantity] = value;
    out.push_back(std::move(c));
  }
  return out;
}

std::string DefaultDataRoot(const std::string& manifest) {
  if (const char* env = std::getenv("PADFACE_DATA"); env && *env) return env;
  // The convention: ../shared/data beside the checkout (manifest in recordings/).
  return (fs::absolute(manifest).parent_path().parent_path().parent_path() / "shared" / "data")
      .string();
}

Expected<ReplayResult> ReplayClip(const std::string& clip, const PipelineOptions& options,
                                  const PepFapTemplates& templates, const PadPepModel& model,
                                  const std::vector<FrameSink*>& extra_sinks) {
  const auto start = std::chrono::steady_clock::now();
  auto source = OpenRecording(clip);
  if (!source) return source.error();
  auto pipeline = FramePipeline::Create(options, templates, model, (*source)->info().is_still);
  if (!pipeline) return pipeline.error();
  ReplayResult r;
  r.sidecar = HasRecordingSidecar(clip);
  std::ostringstream csv;
  CsvSink sink(&csv);
  std::vector<FrameSink*> sinks = {&sink};
  sinks.insert(sinks.end(), extra_sinks.begin(), extra_sinks.end());
  const RunStats s = RunPipeline(**source, *pipeline, sinks);
  if (s.error) {
    // The source names the clip; the pipeline's errors get the clip and frame.
    if (s.error->message.find(clip) == std::string::npos)
      return Error{clip + ": frame " + std::to_string(s.frames) + ": " + s.error->message};
    return *s.error;
  }
  if (s.frames == 0) return Error{clip + ": no frames"};
  r.csv = csv.str();
  r.frames = s.frames;
  r.with_face = s.tracked;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}


std::string DriftTable(const Comparison& c, const Tolerances& tol, bool check) {
  std::string out = fmt::format("  {:<11} {:>10} {:>6}  {:<9} {:>10}  {}\n", "quantity",
                                "max drift", "frame", "column", check ? "tolerance" : "",
                                check ? "result" : "frames differing");
  for (const Quantity& q : Quantities()) {
    const Drift& d = c.drift.at(q.name);
    const double t = tol.at(q.name);
    const bool ok = !(d.max > t);
    std::string extra =
        fmt::format("{} frame{} differ{}", d.frames_differing, d.frames_differing == 1 ? "" : "s",
                    d.frames_differing == 1 ? "s" : "");
    out += fmt::format("  {:<11} {:>10.6g} {:>6}  {:<9} {:>10}  {}\n", q.name, d.max,
                       d.frame < 0 ? "-" : std::to_string(d.frame),
                       d.column.empty() ? "-" : d.column, check ? fmt::format("{:g}", t) : "",
                       check ? std::string(ok ? "ok" : "FAIL") + " (" + extra + ")" : extra);
  }
  return out;
}

Expected<Comparison> CompareWithGolden(const std::string& path, const CsvTable& actual) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    return Error{path + ": no such golden (write it with --update-golden)"};
  auto golden = CsvTable::Load(path);
  if (!golden) return golden.error();
  return Compare(*golden, actual);
}

Expected<GoldenRewrite> RewriteGolden(const std::string& path, const std::string& golden_text,
                                      const CsvTable& actual) {
  GoldenRewrite r;
  std::error_code ec;
  r.existed = fs::is_regular_file(path, ec);
  if (r.existed) {
    auto old = CsvTable::Load(path);
    if (old) {
      auto c = Compare(*old, actual);
      if (c) r.before = *c;
    }
  }
  if (!path.empty() && fs::path(path).has_parent_path())
    fs::create_directories(fs::path(path).parent_path(), ec);
  if (Status st = WriteFileAtomic(path, golden_text); !st) return st.error();
  return r;
}

Expected<GoldenCheck> CheckGolden(const RegressionClip& clip, const std::string& replay_csv,
                                  bool update) {
  auto golden_text = GoldenText(replay_csv, clip.clip);
  if (!golden_text) return golden_text.error();
  auto actual = CsvTable::Parse(*golden_text, "replay of " + clip.clip);
  if (!actual) return actual.error();
  GoldenCheck out;
  if (update) {
    auto rewrite = RewriteGolden(clip.golden, *golden_text, *actual);
    if (!rewrite) return rewrite.error();
    out.pass = true;
    const std::optional<Comparison>& before = rewrite->before;
    if (!before) {
      out.report = fmt::format("  golden {} written: {} frames{}\n", clip.golden, actual->rows(),
                               rewrite->existed
                                   ? " (the old one was unreadable or of another format)"
                                   : " (new)");
    } else if (before->frames_changed == 0 && before->golden_frames == before->actual_frames) {
      out.report = fmt::format("  golden {} rewritten: unchanged ({} frames)\n", clip.golden,
                               actual->rows());
    } else {
      out.report = fmt::format(
          "  golden {} rewritten: {} of {} frames changed{}; drift from the old golden:\n",
          clip.golden, before->frames_changed, actual->rows(),
          before->golden_frames != before->actual_frames
              ? fmt::format(" (frame count {} -> {})", before->golden_frames, before->actual_frames)
              : "");
      out.report += DriftTable(*before, clip.tol, false);
    }
    return out;
  }
  auto c = CompareWithGolden(clip.golden, *actual);
  if (!c) return c.error();
  out.report = fmt::format("  compared with {} ({} frames):\n", clip.golden, c->golden_frames);
  out.report += DriftTable(*c, clip.tol, true);
  const std::vector<std::string> failures = Failures(*c, clip.tol);
  out.pass = failures.empty();
  if (out.pass) out.report += "  PASS: every quantity within tolerance\n";
  for (const std::string& f : failures) out.report += "  FAIL: " + f + "\n";
  return out;
}

Expected<std::vector<ReplayJob>> PlanReplay(const ReplayPlanRequest& request, bool* unknown_entry) {
  *unknown_entry = false;
  std::vector<ReplayJob> jobs;
  if (request.manifest.empty()) {
    ReplayJob j;
    j.name = request.clip;
    j.clip = request.clip;
    j.golden = request.compare;
    j.tol = DefaultTolerances();
    for (const auto& [k, v] : request.overrides) j.tol[k] = v;
    if (!request.csv.empty()) {
      j.csv_out = request.csv;
    } else if (!request.output_dir.empty() || request.compare.empty()) {
      j.csv_out = (fs::path(request.output_dir.empty() ? "." : request.output_dir) /
                   (fs::path(request.clip).stem().string() + ".pad.csv"))
                      .string();
    }
    jobs.push_back(std::move(j));
    return jobs;
  }
  const std::string data_root =
      request.data_root.empty() ? DefaultDataRoot(request.manifest) : request.data_root;
  std::vector<std::string> missing;
  auto m = LoadManifest(request.manifest, data_root, &missing);
  if (!m) return m.error();
  auto selected = SelectClips(std::move(*m), request.entries, request.overrides, request.manifest);
  if (!selected) {
    *unknown_entry = true;
    return selected.error();
  }
  for (RegressionClip& c : *selected) {
    ReplayJob j;
    static_cast<RegressionClip&>(j) = std::move(c);
    if (!request.output_dir.empty())
      j.csv_out = (fs::path(request.output_dir) / (j.name + ".pad.csv")).string();
    j.data_missing = std::find(missing.begin(), missing.end(), j.name) != missing.end();
    jobs.push_back(std::move(j));
  }
  return jobs;
}

Status CheckReplayJobOutputs(const ReplayJob& job) {
  const std::vector<std::string> inputs = {job.clip, capture::RecordingSidecarPath(job.clip)};
  for (const auto& [path, option] : {std::pair{job.csv_out, "--csv"}, {job.golden, "--compare"}}) {
    if (Status st = CheckOutputNotInput(path, option, inputs); !st)
      return Error{job.name + ": " + st.error().message};
  }
  return Status::Ok();
}

Expected<ReplayJobResult> RunReplayJob(const ReplayJob& job, const PipelineOptions& options,
                                       bool update, const PepFapTemplates& templates,
                                       const PadPepModel& model,
                                       const std::vector<FrameSink*>& extra_sinks) {
  if (Status st = CheckReplayJobOutputs(job); !st) return st.error();
  ReplayJobResult out;
  auto r = ReplayClip(job.clip, options, templates, model, extra_sinks);
  if (!r) return r.error();
  out.replay = std::move(*r);
  if (!job.csv_out.empty()) out.csv_written = WriteFileAtomic(job.csv_out, out.replay.csv);
  if (job.golden.empty() || !out.csv_written) return out;
  out.check = CheckGolden(job, out.replay.csv, update);
  return out;
}

}  // namespace padface::runtime
