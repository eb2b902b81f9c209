// padface replay: a recording (or any video) through the full per-frame
// pipeline with its recorded timestamps, every frame, nothing dropped; and
// the regression suite on recorded clips.
//
//   padface replay CLIP [-o DIR | --csv FILE]
//       the per-frame CSV of `padface analyze` (<stem>.pad.csv in DIR, "."
//       by default). Deterministic: two replays write identical files.
//   padface replay CLIP --compare GOLDEN [--tol pep=0.02,pad=0.05] [--update-golden]
//       compares the replay with a golden (a compact per-frame CSV: tracking
//       state, confidence, pose, PEPs, PAD, sigmas), prints the largest drift
//       per quantity and the frame where it happens, exits 1 past tolerance;
//       --update-golden rewrites GOLDEN (atomically) and prints what changed.
//   padface replay --manifest recordings/regression.json [--entry NAME] [--update-golden]
//       the same for every clip of the manifest (tolerances from it).
//
// Quantities and their drift:
//   state       fraction of frames whose tracking state differs
//   timestamp   max |dt| (s)
//   confidence  max |d tracking confidence|
//   pose        max |d yaw/pitch/roll| (degrees)
//   pep         max |d PEP| over the 18 PEPs
//   pad         max |d P/A/D|
//   sigma       max |d sigma_P/A/D|
// The numeric quantities are compared on the frames whose state agrees (a
// frame that lost the face in one run and not in the other counts in state).
#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "frame_pipeline.h"
#include "model_options.h"
#include "padface/capture/recording.h"
#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "padface/core/text.h"

namespace padface::app {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Quantities, their golden columns and tolerances.

struct Quantity {
  const char* name;
  const char* unit;
  double default_tolerance;
};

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

// The golden's columns: the frame number, then every quantity's.
std::vector<std::string> GoldenColumns() {
  std::vector<std::string> c = {"frame"};
  for (const Quantity& q : Quantities())
    for (const std::string& col : ColumnsOf(q.name)) c.push_back(col);
  return c;
}

using Tolerances = std::map<std::string, double>;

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
      return Error{"--tol: '" + item + "' is not QUANTITY=VALUE (quantities: " + KnownQuantities() +
                   ")"};
    const std::string key = Trim(item.substr(0, eq)), value = Trim(item.substr(eq + 1));
    if (!IsQuantity(key))
      return Error{"--tol: unknown quantity '" + key + "' (quantities: " + KnownQuantities() + ")"};
    auto v = ParseDouble(value);
    if (!v || !(*v >= 0 && *v <= 1e6))
      return Error{"--tol: '" + key + "=" + value + "': the tolerance must be a number in [0, 1e6]" +
                   (v ? "" : " (" + v.error().message + ")")};
    (*t)[key] = *v;
  }
  return {};
}

// ---------------------------------------------------------------------------
// Replay.

struct ReplayResult {
  std::string csv;  // the per-frame CSV (analyze's format)
  int frames = 0;
  int with_face = 0;
  double seconds = 0;  // wall time
  bool sidecar = false;
};

struct ReplayOptions {
  std::string clip;
  std::string output_dir;
  std::string csv;
  std::string compare;
  std::string tol;
  bool update_golden = false;
  std::string manifest;
  std::vector<std::string> entries;
  std::string data_root;
  // --neutral, --no-temporal, --drift, and --no-pep-filter (analyzer.filter).
  PipelineOptions pipeline;
  ModelPaths models;
};

Expected<ReplayResult> Replay(const ReplayOptions& o, const std::string& clip,
                              const PepFapTemplates& templates, const PadPepModel& model) {
  const auto start = std::chrono::steady_clock::now();
  auto source = OpenRecording(clip);
  if (!source) return source.error();
  auto pipeline = FramePipeline::Create(o.pipeline, templates, model, (*source)->info().is_still);
  if (!pipeline) return pipeline.error();
  ReplayResult r;
  r.sidecar = HasRecordingSidecar(clip);
  r.csv = PadCsvHeader();
  for (;;) {
    auto next = (*source)->Next();
    if (!next) return next.error();
    if (!next->has_value()) break;
    auto p = pipeline->Process(**next);
    if (!p)
      return Error{clip + ": frame " + std::to_string((*next)->index) + ": " + p.error().message};
    r.csv += PadCsvRow(**next, *p);
    ++r.frames;
    if (p->ok) ++r.with_face;
  }
  if (r.frames == 0) return Error{clip + ": no frames"};
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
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

struct Drift {
  double max = 0;      // state: fraction of frames that differ
  int frame = -1;      // where the max is (state: the first differing frame)
  std::string column;  // which column
  int frames_differing = 0;
};

struct Comparison {
  int golden_frames = 0, actual_frames = 0;
  int frames_changed = 0;  // frames with any golden field different
  std::map<std::string, Drift> drift;
};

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
    const auto frame = Number(actual.At(r, col["frame"].second));
    const int f = frame ? static_cast<int>(*frame) : static_cast<int>(r);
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

// Prints the table; returns the failures (empty: within tolerance).
std::vector<std::string> Report(const Comparison& c, const Tolerances& tol, bool check) {
  std::vector<std::string> failures;
  if (c.golden_frames != c.actual_frames) {
    failures.push_back(fmt::format("frame count mismatch: the golden has {} frames, the replay {}",
                                   c.golden_frames, c.actual_frames));
  }
  fmt::print("  {:<11} {:>10} {:>6}  {:<9} {:>10}  {}\n", "quantity", "max drift", "frame",
             "column", check ? "tolerance" : "", check ? "result" : "frames differing");
  for (const Quantity& q : Quantities()) {
    const Drift& d = c.drift.at(q.name);
    const double t = tol.at(q.name);
    const bool ok = !(d.max > t);
    std::string extra =
        fmt::format("{} frame{} differ{}", d.frames_differing, d.frames_differing == 1 ? "" : "s",
                    d.frames_differing == 1 ? "s" : "");
    fmt::print("  {:<11} {:>10.6g} {:>6}  {:<9} {:>10}  {}\n", q.name, d.max,
               d.frame < 0 ? "-" : std::to_string(d.frame), d.column.empty() ? "-" : d.column,
               check ? fmt::format("{:g}", t) : "",
               check ? std::string(ok ? "ok" : "FAIL") + " (" + extra + ")" : extra);
    if (check && !ok) {
      failures.push_back(
          std::string(q.name) == "state"
              ? fmt::format("state: {} of {} frames ({:.4g}) differ, first at frame {}; "
                            "tolerance {:g}",
                            d.frames_differing, std::min(c.golden_frames, c.actual_frames), d.max,
                            d.frame, t)
              : fmt::format("{}: drift {:.6g} at frame {} ({}) exceeds tolerance {:g}", q.name,
                            d.max, d.frame, d.column, t));
    }
  }
  return failures;
}

// ---------------------------------------------------------------------------
// One clip: replay, write the CSV, compare / update the golden.

struct ClipJob {
  std::string name;    // for messages
  std::string clip;    // resolved path
  std::string golden;  // empty: no comparison
  Tolerances tol;
  std::string csv_out;  // empty: none
};

// 0 pass, 1 fail.
int RunClip(const ReplayOptions& o, const ClipJob& job, const PepFapTemplates& templates,
            const PadPepModel& model) {
  const std::vector<std::string> inputs = {job.clip, RecordingSidecarPath(job.clip)};
  for (const auto& [path, option] : {std::pair{job.csv_out, "--csv"}, {job.golden, "--compare"}}) {
    if (Status st = CheckOutputNotInput(path, option, inputs); !st) {
      std::cerr << "padface replay: " << job.name << ": " << st.error().message << "\n";
      return kExitFailure;
    }
  }
  auto r = Replay(o, job.clip, templates, model);
  if (!r) {
    std::cerr << "padface replay: " << r.error().message << "\n";
    return kExitFailure;
  }
  fmt::print("{}: {} frames ({} with a face) in {:.2f} s ({:.1f} frames/s), {} timestamps\n",
             job.name, r->frames, r->with_face, r->seconds, r->frames / r->seconds,
             r->sidecar ? "recorded (sidecar)" : "container");
  if (!job.csv_out.empty()) {
    if (Status st = WriteFileAtomic(job.csv_out, r->csv); !st) {
      std::cerr << "padface replay: " << st.error().message << "\n";
      return kExitFailure;
    }
    fmt::print("  per-frame CSV: {}\n", job.csv_out);
  }
  if (job.golden.empty()) return kExitOk;
  auto golden_text = GoldenText(r->csv, job.clip);
  if (!golden_text) {
    std::cerr << "padface replay: " << golden_text.error().message << "\n";
    return kExitFailure;
  }
  auto actual = CsvTable::Parse(*golden_text, "replay of " + job.clip);
  if (!actual) {
    std::cerr << "padface replay: " << actual.error().message << "\n";
    return kExitFailure;
  }
  std::error_code ec;
  const bool golden_exists = fs::is_regular_file(job.golden, ec);
  if (o.update_golden) {
    std::optional<Comparison> before;
    if (golden_exists) {
      auto old = CsvTable::Load(job.golden);
      if (old) {
        auto c = Compare(*old, *actual);
        if (c) before = *c;
      }
    }
    if (!job.golden.empty() && fs::path(job.golden).has_parent_path())
      fs::create_directories(fs::path(job.golden).parent_path(), ec);
    if (Status st = WriteFileAtomic(job.golden, *golden_text); !st) {
      std::cerr << "padface replay: " << st.error().message << "\n";
      return kExitFailure;
    }
    if (!before) {
      fmt::print("  golden {} written: {} frames{}\n", job.golden, r->frames,
                 golden_exists ? " (the old one was unreadable or of another format)" : " (new)");
    } else if (before->frames_changed == 0 && before->golden_frames == before->actual_frames) {
      fmt::print("  golden {} rewritten: unchanged ({} frames)\n", job.golden, r->frames);
    } else {
      fmt::print(
          "  golden {} rewritten: {} of {} frames changed{}; drift from the old golden:\n",
          job.golden, before->frames_changed, r->frames,
          before->golden_frames != before->actual_frames
              ? fmt::format(" (frame count {} -> {})", before->golden_frames, before->actual_frames)
              : "");
      Report(*before, job.tol, false);
    }
    return kExitOk;
  }
  if (!golden_exists) {
    std::cerr << "padface replay: " << job.golden
              << ": no such golden (write it with --update-golden)\n";
    return kExitFailure;
  }
  auto golden = CsvTable::Load(job.golden);
  if (!golden) {
    std::cerr << "padface replay: " << golden.error().message << "\n";
    return kExitFailure;
  }
  auto c = Compare(*golden, *actual);
  if (!c) {
    std::cerr << "padface replay: " << c.error().message << "\n";
    return kExitFailure;
  }
  fmt::print("  compared with {} ({} frames):\n", job.golden, c->golden_frames);
  const std::vector<std::string> failures = Report(*c, job.tol, true);
  if (failures.empty()) {
    fmt::print("  PASS: every quantity within tolerance\n");
    return kExitOk;
  }
  for (const std::string& f : failures) fmt::print("  FAIL: {}\n", f);
  return kExitFailure;
}

// ---------------------------------------------------------------------------
// The manifest.

// {"clips": [{"name", "clip", "golden", "tolerances": {quantity: value}}]}.
// Paths are relative to the manifest's folder; "data:REL" is REL in the data
// root (real clips that stay outside the repository).
Expected<std::vector<ClipJob>> LoadManifest(const std::string& path, const std::string& data_root,
                                            std::vector<std::string>* missing_data) {
  auto text = ReadFile(path);
  if (!text) return text.error();
  nlohmann::json j;
  if (Status st = CheckJsonNesting(*text, kMaxJsonNesting, path); !st) return st.error();
  try {
    j = nlohmann::json::parse(*text);
  } catch (const nlohmann::json::exception& e) {  // syntax, and numbers beyond a double
    return Error{path + ": not valid JSON: " + e.what()};
  }
  if (!j.is_object() || !j.contains("clips") || !j["clips"].is_array())
    return Error{path + ": expected an object with a 'clips' array"};
  const fs::path base = fs::path(path).parent_path();
  std::vector<ClipJob> jobs;
  for (size_t i = 0; i < j["clips"].size(); ++i) {
    const auto& e = j["clips"][i];
    const std::string where = fmt::format("{}: clips[{}]", path, i);
    for (const char* f : {"name", "clip", "golden"})
      if (!e.contains(f) || !e[f].is_string())
        return Error{where + ": field '" + f + "' must be a string"};
    ClipJob job;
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

std::string DefaultDataRoot(const std::string& manifest) {
  if (const char* env = std::getenv("PADFACE_DATA"); env && *env) return env;
  // The convention: ../shared/data beside the checkout (manifest in recordings/).
  return (fs::absolute(manifest).parent_path().parent_path().parent_path() / "shared" / "data")
      .string();
}

int RunReplay(const ReplayOptions& o) {
  if (o.manifest.empty() == o.clip.empty()) {
    std::cerr << "padface replay: give a CLIP or --manifest FILE (one of them)\n";
    return kExitUsage;
  }
  if (!o.output_dir.empty() && !o.csv.empty()) {
    std::cerr << "padface replay: -o and --csv both name the output; give one\n";
    return kExitUsage;
  }
  if (o.update_golden && o.manifest.empty() && o.compare.empty()) {
    std::cerr << "padface replay: --update-golden rewrites the file of --compare GOLDEN\n";
    return kExitUsage;
  }
  if (!o.manifest.empty() && (!o.compare.empty() || !o.csv.empty())) {
    std::cerr << "padface replay: with --manifest the goldens come from the manifest; "
                 "--compare and --csv name one clip's\n";
    return kExitUsage;
  }
  Tolerances overrides;
  if (Status st = ParseTolerances(o.tol, &overrides); !st) {
    std::cerr << "padface replay: " << st.error().message << "\n";
    return kExitUsage;
  }
  auto templates = LoadPepFap(o.models);
  auto model = LoadPadPep(o.models);
  if (!templates || !model) {
    std::cerr << "padface replay: " << (templates ? model.error() : templates.error()).message
              << "\n";
    return kExitFailure;
  }
  std::vector<ClipJob> jobs;
  std::vector<std::string> missing;
  if (!o.manifest.empty()) {
    const std::string data_root = o.data_root.empty() ? DefaultDataRoot(o.manifest) : o.data_root;
    auto m = LoadManifest(o.manifest, data_root, &missing);
    if (!m) {
      std::cerr << "padface replay: " << m.error().message << "\n";
      return kExitFailure;
    }
    for (const std::string& want : o.entries) {
      bool found = false;
      for (const ClipJob& j : *m) found = found || j.name == want;
      if (!found) {
        std::cerr << "padface replay: " << o.manifest << " has no clip named '" << want << "'\n";
        return kExitUsage;
      }
    }
    for (ClipJob& j : *m) {
      if (!o.entries.empty() &&
          std::find(o.entries.begin(), o.entries.end(), j.name) == o.entries.end())
        continue;
      for (const auto& [k, v] : overrides) j.tol[k] = v;
      if (!o.output_dir.empty())
        j.csv_out = (fs::path(o.output_dir) / (j.name + ".pad.csv")).string();
      jobs.push_back(std::move(j));
    }
  } else {
    ClipJob j;
    j.name = o.clip;
    j.clip = o.clip;
    j.golden = o.compare;
    j.tol = DefaultTolerances();
    for (const auto& [k, v] : overrides) j.tol[k] = v;
    if (!o.csv.empty()) {
      j.csv_out = o.csv;
    } else if (!o.output_dir.empty() || o.compare.empty()) {
      j.csv_out = (fs::path(o.output_dir.empty() ? "." : o.output_dir) /
                   (fs::path(o.clip).stem().string() + ".pad.csv"))
                      .string();
    }
    jobs.push_back(std::move(j));
  }
  if (!o.output_dir.empty()) {
    std::error_code ec;
    fs::create_directories(o.output_dir, ec);
  }
  int passed = 0, failed = 0, skipped = 0;
  for (const ClipJob& j : jobs) {
    if (std::find(missing.begin(), missing.end(), j.name) != missing.end()) {
      fmt::print("{}: SKIP: {} not found (the data root; set PADFACE_DATA or --data-root)\n",
                 j.name, j.clip);
      ++skipped;
      continue;
    }
    if (RunClip(o, j, *templates, *model) == kExitOk) {
      ++passed;
    } else {
      ++failed;
    }
  }
  if (jobs.size() > 1 || !o.manifest.empty()) {
    fmt::print("replay: {} {}, {} failed, {} skipped (data not found)\n", passed,
               o.update_golden ? "updated" : "passed", failed, skipped);
  }
  return failed ? kExitFailure : kExitOk;
}

}  // namespace

void AddReplayCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* sub = app.add_subcommand(
      "replay",
      "a recording (or video) through the pipeline with its recorded timestamps; compare "
      "with a golden (the regression suite)");
  sub->add_option("clip", o->clip, "recording (clip.mkv with clip.mkv.json) or any video file");
  sub->add_option("-o,--output-dir", o->output_dir,
                  "folder for <clip>.pad.csv (default: '.', none with --compare)");
  sub->add_option("--csv", o->csv, "the per-frame CSV file to write");
  sub->add_option("--compare", o->compare,
                  "golden per-frame CSV: print the largest drift per quantity, exit 1 past "
                  "tolerance");
  sub->add_option("--tol", o->tol,
                  "tolerances, e.g. pep=0.02,pad=0.05 (quantities: " + KnownQuantities() + ")");
  sub->add_flag("--update-golden", o->update_golden,
                "rewrite the golden(s) from this replay and print what changed");
  sub->add_option("--manifest", o->manifest,
                  "regression manifest (recordings/regression.json): every clip in it");
  sub->add_option("--entry", o->entries, "with --manifest: only these clips (by name)");
  sub->add_option("--data-root", o->data_root,
                  "where 'data:' clips of the manifest are (default: $PADFACE_DATA, else "
                  "../shared/data beside the checkout)");
  AddPipelineFlags(sub, &o->pipeline);
  sub->add_flag_callback(
      "--no-pep-filter", [o] { o->pipeline.analyzer.filter = false; },
      "tracking: no One Euro filter on the measured PEPs");
  AddModelOptions(sub, &o->models);
  sub->callback([o, rc] { *rc = RunReplay(*o); });
}

}  // namespace padface::app
