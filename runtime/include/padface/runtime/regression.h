#pragma once
// The regression comparator: a replay's per-frame CSV against a golden (a
// compact per-frame CSV: tracking state, timestamp, confidence, pose, PEPs,
// PAD, sigmas), quantity by quantity with named tolerances, and the manifest
// of recorded clips (recordings/regression.json). Used by `padface replay
// --compare / --manifest` and by the gtest front end (tests/regression_gtest.cc).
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
// A NaN or infinite cell never compares as within tolerance.
// THREAD SAFETY: pure functions.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "padface/core/csv.h"
#include "padface/core/model_files.h"
#include "padface/core/status.h"
#include "padface/runtime/frame_pipeline.h"
#include "padface/runtime/frame_sink.h"

namespace padface::runtime {

struct Quantity {
  const char* name;
  const char* unit;
  double default_tolerance;
};
const std::vector<Quantity>& Quantities();
// The per-frame columns of a quantity ("pose": yaw_deg, pitch_deg, roll_deg).
std::vector<std::string> ColumnsOf(const std::string& quantity);
// The golden's columns: the frame number, then every quantity's.
std::vector<std::string> GoldenColumns();

using Tolerances = std::map<std::string, double>;
Tolerances DefaultTolerances();
std::string KnownQuantities();  // "state, timestamp, ..."
bool IsQuantity(const std::string& name);
// "pep=0.02,pad=0.05" over *t. Fails naming the bad item.
Status ParseTolerances(const std::string& text, Tolerances* t);

// The golden text of a replay: GoldenColumns() of its per-frame CSV.
Expected<std::string> GoldenText(const std::string& replay_csv, const std::string& origin);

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

// Fails when a golden column is missing from either table.
Expected<Comparison> Compare(const CsvTable& golden, const CsvTable& actual);

// The quantities past tolerance, one sentence each (empty: within), and a
// frame-count mismatch.
std::vector<std::string> Failures(const Comparison& c, const Tolerances& tol);

// The drift table of `padface replay`: a header and a row per quantity
// (max drift, frame, column; with `check`, the tolerance and ok / FAIL with
// the frames differing, else the frames differing), each line indented by
// two spaces and ending with a newline.
std::string DriftTable(const Comparison& c, const Tolerances& tol, bool check);

// The golden at `path` against a replay's golden table. Fails naming
// `path` when there is none ("... (write it with --update-golden)") or it
// cannot be read or compared.
Expected<Comparison> CompareWithGolden(const std::string& path, const CsvTable& actual);

// `golden_text` written atomically over the golden at `path` (its folder
// made); `before`: the old golden against the new one, when there was one
// that could be read and compared.
struct GoldenRewrite {
  bool existed = false;
  std::optional<Comparison> before;
};
Expected<GoldenRewrite> RewriteGolden(const std::string& path, const std::string& golden_text,
                                      const CsvTable& actual);

// One clip of the manifest.
struct RegressionClip {
  std::string name;    // for messages
  std::string clip;    // resolved path
  std::string golden;  // resolved path
  Tolerances tol;
};

// A replay (its per-frame CSV) against the clip's golden with the clip's
// tolerances, or with `update` the golden rewritten from it. `report` is
// what `padface replay` prints under the clip's line: the drift table, then
// PASS or a FAIL line per quantity past tolerance (or what the rewrite
// changed), each line indented by two spaces and ending with a newline.
// Fails when the golden is missing or unreadable (without `update`), or the
// replay's CSV lacks a golden column.
struct GoldenCheck {
  bool pass = false;  // within tolerance; true once rewritten
  std::string report;
};
Expected<GoldenCheck> CheckGolden(const RegressionClip& clip, const std::string& replay_csv,
                                  bool update);

// {"clips": [{"name", "clip", "golden", "tolerances": {quantity: value}}]}.
// Paths are relative to the manifest's folder; "data:REL" is REL in the data
// root (real clips that stay outside the repository; their names go to
// *missing_data when absent).
Expected<std::vector<RegressionClip>> LoadManifest(const std::string& path,
                                                   const std::string& data_root,
                                                   std::vector<std::string>* missing_data);
// The same from the manifest's text; `path` names it in errors and anchors
// its relative paths.
Expected<std::vector<RegressionClip>> ParseManifest(const std::string& text,
                                                    const std::string& path,
                                                    const std::string& data_root,
                                                    std::vector<std::string>* missing_data);
// $PADFACE_DATA, else ../shared/data beside the checkout holding the manifest.
std::string DefaultDataRoot(const std::string& manifest);
// The clips to run, in the manifest's order: those named in `names` (every
// clip when it is empty; a name the manifest lacks is an error naming it and
// `manifest`), each with the tolerances of `overrides` put over its own.
Expected<std::vector<RegressionClip>> SelectClips(std::vector<RegressionClip> clips,
                                                  const std::vector<std::string>& names,
                                                  const Tolerances& overrides,
                                                  const std::string& manifest);

// A recording (clip + sidecar, or any video) through the pipeline on its
// recorded timestamps, every frame: the per-frame CSV.
struct ReplayResult {
  std::string csv;
  int frames = 0;
  int with_face = 0;
  double seconds = 0;  // wall time
  bool sidecar = false;
};
// `extra_sinks` (not owned) get every frame too (e.g. a VMC sender).
Expected<ReplayResult> ReplayClip(const std::string& clip, const PipelineOptions& options,
                                  const PepFapTemplates& templates, const PadPepModel& model,
                                  const std::vector<FrameSink*>& extra_sinks = {});

// What `padface replay` runs: one clip, or the clips of a manifest.
struct ReplayPlanRequest {
  std::string clip;                  // one clip (with `compare`, `csv`), or
  std::string manifest;              // every clip of a manifest (`entries`: only these)
  std::vector<std::string> entries;
  std::string data_root;             // the manifest's "data:" root; empty: DefaultDataRoot
  std::string output_dir;            // <name>.pad.csv here (one clip: "." unless comparing)
  std::string csv;                   // one clip: its CSV file
  std::string compare;               // one clip: its golden
  Tolerances overrides;              // over the manifest's or the default tolerances
};
struct ReplayJob : RegressionClip {
  std::string csv_out;       // empty: no CSV
  bool data_missing = false;  // a "data:" clip not in the data root: skipped
};
// The jobs in order; fails naming the manifest when it cannot be read, or an
// entry it lacks (then *unknown_entry is set: a usage error).
Expected<std::vector<ReplayJob>> PlanReplay(const ReplayPlanRequest& request, bool* unknown_entry);

// A job's CSV or golden path naming the clip or its sidecar: refused,
// naming the job and the option (--csv, --compare).
Status CheckReplayJobOutputs(const ReplayJob& job);

// One job: CheckReplayJobOutputs, the replay (these two fail the call),
// then its CSV written, then (when it has a golden and the CSV was written)
// the comparison with, or with `update` the rewrite of, its golden; the
// last two report their own errors so that the caller can print the replay
// first.
struct ReplayJobResult {
  ReplayResult replay;
  Status csv_written;                           // ok when there is no CSV
  std::optional<Expected<GoldenCheck>> check;   // when compared (or rewritten)
};
Expected<ReplayJobResult> RunReplayJob(const ReplayJob& job, const PipelineOptions& options,
                                       bool update, const PepFapTemplates& templates,
                                       const PadPepModel& model,
                                       const std::vector<FrameSink*>& extra_sinks = {});

}  // namespace padface::runtime
