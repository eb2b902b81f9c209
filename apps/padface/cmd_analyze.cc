// padface analyze INPUT... [-o DIR]: video files or images -> tracking ->
// PEPs -> PAD (the Ceres inverse with its temporal prior), one CSV per input
// (and JSON Lines with --jsonl). Several inputs run in parallel.
//
// Outputs per input, named by the input's stem, in DIR:
//   <stem>.pad.csv     one row per frame (flushed as it goes)
//   <stem>.pad.jsonl   --jsonl
//   <stem>.fap         --fap: the re-synthesised animation (estimated PAD ->
//                      PEPs -> FAPs per frame, at the input's frame rate)
//   <stem>.html        --report: plots, summary, keyframes
//   <stem>.kf<N>.face.jpg / .avatar.jpg   the report's keyframe images
//   --resynth FILE     (one input) a video: the input | the input with its
//                      landmarks | the avatar at the estimated PAD
//   <stem>.done        written last, when the input finished without error;
//                      a re-run skips such inputs unless --force
// A folder input expands to the video files in it (sorted); a folder without
// video files is read as an image sequence. With --report and several
// inputs, DIR/index.html links the pages.
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "padface/runtime/analysis_outputs.h"
#include "padface/runtime/batch.h"
#include "padface/runtime/frame_sink.h"
#include "pipeline_flags.h"
#include "vmc_flags.h"
#include "model_options.h"
#include "padface/capture/frame_source.h"
#include "padface/core/fap_file.h"
#include "padface/core/io.h"
#include "padface/inverse/estimator.h"
#include "padface/report/analysis_page.h"
#include "padface/synth/avatar.h"
#include "padface/synth/forward.h"
#include "padface/tracking/face_analyzer.h"

namespace padface::app {
namespace {

using capture::Frame;
using capture::SourceInfo;
using capture::SourceOptions;

std::atomic<bool> g_interrupted{false};
void OnSignal(int) { g_interrupted = true; }

struct AnalyzeOptions {
  std::vector<std::string> inputs;
  std::string output_dir = ".";
  bool jsonl = false;
  bool fap = false;
  bool report = false;
  bool force = false;
  int keyframes = 5;
  std::string resynth;       // output video; empty: none
  std::string gain;          // --gain for the avatar of --resynth / --report
  PipelineOptions pipeline;  // --neutral, --no-temporal, --drift, --sequence
  bool two_pass = false;     // --two-pass: the clip's neutral first, then measure
  int jobs = 0;
  std::string shard;         // --shard K/N: the K-th of N shares of the inputs
  VmcFlags vmc;              // --vmc: each frame to a VTuber app, at the clip's pace
  ModelPaths models;
};

std::filesystem::path OutPath(const AnalyzeOptions& o, const std::string& input,
                              const std::string& suffix) {
  return runtime::BatchOutputPath(o.output_dir, input, suffix);
}

// What the results depend on besides the input, as written in <stem>.done:
// a re-run with other settings redoes the input.
std::string Settings(const AnalyzeOptions& o) {
  std::string neutral;
  for (const std::string& n : o.pipeline.neutral_images) neutral += " " + n;
  return fmt::format("neutral{}\ntemporal {}\ndrift {}\npad_pep {}\npep_fap {}\n", neutral,
                     o.pipeline.temporal ? 1 : 0, o.pipeline.drift_sd_per_sqrt_s, o.models.pad_pep,
                     o.models.pep_fap) +
         fmt::format("prior {}\ncategory_hold {}\ncategory_tau {}\n",
                     o.pipeline.prior == PriorKind::kCategories ? "categories" : "neutral",
                     o.pipeline.categories.category_hold_s,
                     o.pipeline.categories.pad_time_constant_s) +
         fmt::format("sequence {}\npasses {}\nstranger_model {}\ngain {}\n",
                     o.pipeline.sequence ? 1 : 0, o.two_pass ? 2 : 1, o.pipeline.stranger_model,
                     o.gain) +
         fmt::format("neutral_noise_sd {}\n", o.pipeline.analyzer.measure.neutral_noise_reference_sd);
}

// The outputs of `input` that <stem>.done vouches for.
std::vector<std::string> DoneOutputs(const AnalyzeOptions& o, const std::string& input) {
  std::vector<std::string> out = {OutPath(o, input, ".pad.csv").string()};
  if (o.jsonl) out.push_back(OutPath(o, input, ".pad.jsonl").string());
  if (o.fap) out.push_back(OutPath(o, input, ".fap").string());
  if (o.report) out.push_back(OutPath(o, input, ".html").string());
  if (!o.resynth.empty()) out.push_back(o.resynth);
  return out;
}

runtime::BatchResult AnalyzeOne(const AnalyzeOptions& o, const std::string& input,
                                const PepFapTemplates& templates, const PadPepModel& model,
                                runtime::AvatarRendering* rendering, std::mutex* log) {
  runtime::BatchResult s;
  const std::string stem = std::filesystem::path(input).stem().string();
  for (const std::string& out : DoneOutputs(o, input)) {
    if (Status st = CheckOutputNotInput(out, "-o", o.inputs); !st) {
      s.error = st.error().message;
      return s;
    }
  }
  // Decoding ahead pays only with a core to spare (see OpenAnalysisInput).
  const bool spare_core = runtime::BatchJobs(o.jobs, o.inputs.size()) <
                          static_cast<int>(std::thread::hardware_concurrency());
  auto opened =
      runtime::OpenAnalysisInput(input, o.pipeline, o.two_pass, templates, model, spare_core);
  if (!opened) {
    s.error = WithFlagNames(opened.error().message);
    return s;
  }
  const SourceInfo& info = opened->info;
  // The outputs, one sink each; rows are flushed as they go, so an
  // interruption keeps what was computed.
  auto csv = runtime::CsvSink::Open(OutPath(o, input, ".pad.csv").string());
  if (!csv) {
    s.error = csv.error().message;
    return s;
  }
  std::vector<runtime::FrameSink*> sinks = {csv->get()};
  std::unique_ptr<runtime::TextRowSink> jsonl;
  if (o.jsonl) {
    auto j = runtime::JsonlSink::Open(
        (std::filesystem::path(o.output_dir) / (stem + ".pad.jsonl")).string());
    if (!j) {
      s.error = j.error().message;
      return s;
    }
    jsonl = std::move(*j);
    sinks.push_back(jsonl.get());
  }
  const double fps = info.fps > 0 ? info.fps : SourceOptions().image_sequence_fps;
  std::optional<runtime::FapSink> fap;
  if (o.fap) {
    fap.emplace(OutPath(o, input, ".fap").string(), stem, fps, templates, model);
    sinks.push_back(&*fap);
  }
  std::optional<runtime::ResynthSink> resynth;
  if (!o.resynth.empty()) {
    auto r = runtime::ResynthSink::Create(o.resynth, fps, templates, model, rendering->avatar);
    if (!r) {
      s.error = r.error().message;
      return s;
    }
    resynth.emplace(std::move(*r));
    sinks.push_back(&*resynth);
  }
  std::optional<runtime::ReportSink> report;
  if (o.report) {
    runtime::ReportOptions rep;
    rep.output_dir = o.output_dir;
    rep.keyframes = o.keyframes;
    rep.link_fap = o.fap;
    report.emplace(rep, input, info, templates, model, rendering);
    sinks.push_back(&*report);
  }
  auto vmc = MakeVmcSink(o.vmc, /*paced=*/true, model);
  if (!vmc) {
    s.error = vmc.error().message;
    return s;
  }
  if (*vmc) sinks.push_back(vmc->get());
  int next_report = 10;
  runtime::RunOptions ro;
  ro.stop = &g_interrupted;
  ro.on_frame = [&](const Frame&, const PipelineFrame&) {
    const int frames = ++s.frames;
    if (info.frame_count > 0 && frames * 100 >= next_report * info.frame_count) {
      std::lock_guard<std::mutex> lock(*log);
      std::cerr << fmt::format("padface analyze: {}: {}%\n", input, next_report);
      next_report += 10 * ((frames * 100 / info.frame_count - next_report) / 10 + 1);
    }
  };
  const runtime::RunStats run = runtime::RunPipeline(*opened->source, opened->pipeline, sinks, ro);
  s.frames = run.frames;
  s.tracked = run.tracked;
  s.mean = run.mean_pad;
  s.interrupted = run.stopped;
  if (run.error) s.error = run.error->message;
  return s;
}

int RunAnalyze(const AnalyzeOptions& options) {
  AnalyzeOptions o = options;
  o.inputs = runtime::ExpandInputs(options.inputs);
  if (!o.shard.empty()) {
    auto shard = runtime::ParseShard(o.shard);
    if (!shard) {
      std::cerr << "padface analyze: --shard: " << shard.error().message << "\n";
      return kExitUsage;
    }
    o.inputs = runtime::ShardOf(o.inputs, *shard);
    if (o.inputs.empty()) {
      fmt::print("padface analyze: shard {}: no inputs (fewer inputs than shards)\n", o.shard);
      return kExitOk;
    }
  }
  if (auto vmc = MakeVmcSink(o.vmc, true, DefaultPadPepModel()); !vmc) {  // the flags, once
    std::cerr << "padface analyze: " << vmc.error().message << "\n";
    return kExitUsage;
  }
  if (!o.vmc.target.empty() && o.inputs.size() > 1 && o.jobs != 1) {
    std::cerr << "padface analyze: --vmc sends one input at a time to one receiver: give -j 1\n";
    return kExitUsage;
  }
  if (Status st = runtime::CheckDistinctStems(o.inputs); !st) {
    std::cerr << "padface analyze: " << st.error().message << "\n";
    return kExitUsage;
  }
  if (Status st = CheckOutputNotInput(o.resynth, "--resynth", o.inputs); !st) {
    std::cerr << "padface analyze: " << st.error().message << "\n";
    return kExitUsage;
  }
  if (!o.resynth.empty() && o.inputs.size() != 1) {
    std::cerr << "padface analyze: --resynth writes one video: give exactly one input (got "
              << o.inputs.size() << ")\n";
    return kExitUsage;
  }
  std::unique_ptr<runtime::AvatarRendering> rendering;
  if (o.report || !o.resynth.empty()) {
    auto avatar = Avatar::Build();
    if (!avatar) {
      std::cerr << "padface analyze: " << avatar.error().message << "\n";
      return kExitFailure;
    }
    rendering.reset(new runtime::AvatarRendering{std::move(*avatar), {}});
  }
  auto templates = LoadPepFap(o.models);
  auto model = LoadPadPep(o.models);
  if (!templates || !model) {
    std::cerr << "padface analyze: " << (templates ? model.error() : templates.error()).message
              << "\n";
    return kExitFailure;
  }
  if (Status g = ApplyGain(o.gain, &*templates); !g) {
    std::cerr << "padface analyze: " << g.error().message << "\n";
    return kExitUsage;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::mutex log;
  runtime::BatchOptions bo;
  bo.output_dir = o.output_dir;
  bo.force = o.force || !o.vmc.target.empty();  // --vmc: send it even if the files are done
  bo.jobs = o.jobs;
  bo.stop = &g_interrupted;
  bo.settings = Settings(o);
  bo.outputs = [&o](const std::string& input) { return DoneOutputs(o, input); };
  bo.on_done = [&log](const runtime::BatchResult& r, size_t finished, size_t total) {
    std::lock_guard<std::mutex> lock(log);
    const std::string count = fmt::format("[{}/{}]", finished, total);
    if (r.interrupted && r.error.empty()) {
      std::cerr << fmt::format(
          "padface analyze: {} {}: interrupted after {} frames (rows kept; not marked done)\n",
          count, r.input, r.frames);
    } else if (r.skipped) {
      std::cerr << fmt::format(
          "padface analyze: {} {}: already done, skipped (--force redoes it)\n", count, r.input);
    } else if (!r.error.empty()) {
      std::cerr << "padface analyze: " << count << " " << r.input << ": " << r.error << "\n";
    } else {
      std::cerr << fmt::format("padface analyze: {} {}: done, {} frames, face in {}\n", count,
                               r.input, r.frames, r.tracked);
    }
  };
  auto results = runtime::RunBatch(o.inputs, bo, [&](const std::string& input) {
    return AnalyzeOne(o, input, *templates, *model, rendering.get(), &log);
  });
  if (!results) {
    std::cerr << "padface analyze: " << results.error().message << "\n";
    return kExitFailure;
  }
  int failed = 0;
  fmt::print("{:<40} {:>7} {:>7} {:>7} {:>7} {:>7}  {}\n", "input", "frames", "tracked", "P", "A",
             "D", "csv");
  std::vector<report::IndexEntry> index;
  for (const runtime::BatchResult& r : *results) {
    if (!r.error.empty()) ++failed;
    const std::string name = std::filesystem::path(r.input).filename().string();
    const std::string csv = OutPath(o, r.input, ".pad.csv").string();
    if (r.skipped) {
      fmt::print("{:<40} {:>7} {:>7} {:>7} {:>7} {:>7}  {}  (already done)\n", name, "-", "-", "-",
                 "-", "-", csv);
    } else {
      fmt::print("{:<40} {:>7} {:>7} {:7.3f} {:7.3f} {:7.3f}  {}{}\n", name, r.frames, r.tracked,
                 r.mean.p, r.mean.a, r.mean.d, r.frames > 0 ? csv : "-",
                 r.error.empty() ? "" : "  (error: " + r.error + ")");
    }
    report::IndexEntry e;
    e.input = name;
    const std::string html = OutPath(o, r.input, ".html").string();
    if (o.report && std::filesystem::exists(html))
      e.html = std::filesystem::path(html).filename().string();
    e.status = r.skipped         ? "skipped (already done)"
               : r.error.empty() ? "done"
                                 : "error: " + r.error;
    e.has_summary = !r.skipped && r.error.empty();
    e.frames = r.frames;
    e.with_face = r.tracked;
    e.mean_p = r.mean.p;
    e.mean_a = r.mean.a;
    e.mean_d = r.mean.d;
    index.push_back(e);
  }
  if (o.report && o.inputs.size() > 1 && !g_interrupted) {
    const std::string path = (std::filesystem::path(o.output_dir) / "index.html").string();
    if (Status st = WriteFileAtomic(path, report::BatchIndexHtml(index)); !st) {
      std::cerr << "padface analyze: " << st.error().message << "\n";
      ++failed;
    }
  }
  if (g_interrupted) {
    std::cerr << "padface analyze: interrupted; the rows computed so far are in the CSVs\n";
    return kExitFailure;
  }
  return failed ? kExitFailure : kExitOk;
}

}  // namespace

void AddAnalyzeCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<AnalyzeOptions>();
  CLI::App* sub = app.add_subcommand(
      "analyze", "PAD with sigmas per frame from video files or images: one CSV per input");
  sub->add_option("inputs", o->inputs, "video files, images or image folders")->required();
  sub->add_option("-o,--output-dir", o->output_dir, "folder for the outputs (<input>.pad.csv, ...)")
      ->capture_default_str();
  AddPipelineFlags(sub, &o->pipeline);
  sub->add_flag("--jsonl", o->jsonl, "also write <input>.pad.jsonl (JSON Lines)");
  sub->add_flag("--fap", o->fap,
                "also write <input>.fap: the re-synthesised animation (MPEG-4 FAP text file)");
  sub->add_flag("--report", o->report,
                "also write <input>.html (plots, summary, keyframes with the avatar; index.html "
                "for several inputs)");
  sub->add_option("--keyframes", o->keyframes, "keyframes per report")
      ->capture_default_str()
      ->check(CLI::Range(1, 12));
  sub->add_option(
      "--resynth", o->resynth,
      "video (.mp4/.avi) of the input | its landmarks | the avatar at the estimated PAD "
      "(one input)");
  sub->add_option("--gain", o->gain,
                  "avatar expressiveness gain for --resynth / --report (as padface render --gain)");
  sub->add_flag("--two-pass", o->two_pass,
                "video without --neutral: first the person's neutral from the whole clip (its "
                "calm frames and the learned stranger model), then every frame measured against "
                "it; default: the neutral adapts causally as the clip plays (as in live, replay)");
  sub->add_flag("--force", o->force, "redo inputs an earlier run finished (<input>.done)");
  sub->add_option("--shard", o->shard,
                  "K/N: only the K-th of N shares of the inputs (after folders expand, in sorted "
                  "order: input i goes to share ((i - 1) mod N) + 1), e.g. one Slurm array task "
                  "each (docs/slurm-array.sh)");
  AddVmcFlags(sub, &o->vmc);
  sub->add_option("-j,--jobs", o->jobs, "inputs analysed in parallel (default: cores)")
      ->check(CLI::Range(0, 256));
  AddModelOptions(sub, &o->models);
  sub->callback([o, rc] { *rc = RunAnalyze(*o); });
}

}  // namespace padface::app
