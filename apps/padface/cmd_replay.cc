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
// The comparator, the manifest and the replay itself are the runtime's
// (padface/runtime/regression.h); this file parses flags and prints.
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

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "vmc_flags.h"
#include "pipeline_flags.h"
#include "model_options.h"
#include "padface/runtime/regression.h"

namespace padface::app {
namespace {

namespace fs = std::filesystem;
using namespace runtime;  // the comparator's types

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
  VmcFlags vmc;  // --vmc: each frame to a VTuber app at the recording's pace
  ModelPaths models;
};

// 0 pass, 1 fail.
int RunClip(const ReplayOptions& o, const ReplayJob& job, const PepFapTemplates& templates,
            const PadPepModel& model) {
  const auto fail = [](const std::string& message) {
    std::cerr << "padface replay: " << message << "\n";
    return kExitFailure;
  };
  if (Status st = CheckReplayJobOutputs(job); !st) return fail(st.error().message);
  auto vmc = MakeVmcSink(o.vmc, /*paced=*/true, model);
  if (!vmc) return fail(vmc.error().message);
  std::vector<runtime::FrameSink*> extra;
  if (*vmc) extra.push_back(vmc->get());
  auto r = RunReplayJob(job, o.pipeline, o.update_golden, templates, model, extra);
  if (!r) return fail(WithFlagNames(r.error().message));
  const ReplayResult& replay = r->replay;
  fmt::print("{}: {} frames ({} with a face) in {:.2f} s ({:.1f} frames/s), {} timestamps\n",
             job.name, replay.frames, replay.with_face, replay.seconds,
             replay.frames / replay.seconds, replay.sidecar ? "recorded (sidecar)" : "container");
  if (!r->csv_written) return fail(r->csv_written.error().message);
  if (!job.csv_out.empty()) fmt::print("  per-frame CSV: {}\n", job.csv_out);
  if (!r->check) return kExitOk;
  if (!*r->check) return fail(r->check->error().message);
  fmt::print("{}", (*r->check)->report);
  return (*r->check)->pass ? kExitOk : kExitFailure;
}

int RunReplay(const ReplayOptions& o) {
  if (o.manifest.empty() == o.clip.empty()) {
    std::cerr << "padface replay: give a CLIP or --manifest FILE (one of them)\n";
    return kExitUsage;
  }
  if (const std::string conflict = PipelineFlagsConflict(o.pipeline); !conflict.empty()) {
    std::cerr << "padface replay: " << conflict << "\n";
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
  ReplayPlanRequest plan{o.clip, o.manifest, o.entries, o.data_root, o.output_dir, o.csv, o.compare, {}};
  if (Status st = ParseTolerances(o.tol, &plan.overrides); !st) {
    std::cerr << "padface replay: --tol: " << st.error().message << "\n";
    return kExitUsage;
  }
  auto templates = LoadPepFap(o.models);
  auto model = LoadPadPep(o.models);
  if (!templates || !model) {
    std::cerr << "padface replay: " << (templates ? model.error() : templates.error()).message
              << "\n";
    return kExitFailure;
  }
  bool unknown_entry = false;
  auto jobs = PlanReplay(plan, &unknown_entry);
  if (!jobs) {
    std::cerr << "padface replay: " << jobs.error().message << "\n";
    return unknown_entry ? kExitUsage : kExitFailure;
  }
  if (!o.output_dir.empty()) {
    std::error_code ec;
    fs::create_directories(o.output_dir, ec);
  }
  int passed = 0, failed = 0, skipped = 0;
  for (const ReplayJob& j : *jobs) {
    if (j.data_missing) {
      fmt::print("{}: SKIP: {} not found (the data root; set PADFACE_DATA or --data-root)\n",
                 j.name, j.clip);
      ++skipped;
    } else if (RunClip(o, j, *templates, *model) == kExitOk) {
      ++passed;
    } else {
      ++failed;
    }
  }
  if (jobs->size() > 1 || !o.manifest.empty()) {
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
  AddVmcFlags(sub, &o->vmc);
  sub->add_flag_callback(
      "--no-pep-filter", [o] { o->pipeline.analyzer.filter = false; },
      "tracking: no One Euro filter on the measured PEPs");
  AddModelOptions(sub, &o->models);
  sub->callback([o, rc] { *rc = RunReplay(*o); });
}

}  // namespace padface::app
