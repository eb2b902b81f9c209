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
#include <opencv2/core/utility.hpp>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <sys/syscall.h>
#include <unistd.h>

#include "commands.h"
#include "model_options.h"
#include "padface/runtime/analyze_input.h"
#include "padface/runtime/batch.h"
#include "padface/synth/avatar.h"
#include "padface/synth/forward.h"
#include "pipeline_flags.h"
#include "stop_signal.h"
#include "vmc_flags.h"

namespace padface::app {
using synth::ApplyGain;
using synth::Avatar;
namespace {

// PADFACE_TIMELINE=1: one line on stderr per event of the batch ("timeline
// <CLOCK_MONOTONIC in ms> <thread id> <event> [input]"; the first, "main pid
// N", names the process), the clock and thread ids of `perf record -k mono`
// and Python's time.monotonic, for scripts/timeline-batch.sh: where a -j N
// batch leaves a core idle. Off by default; reads the clock only when on.
class Timeline {
 public:
  Timeline() {
    const char* v = std::getenv("PADFACE_TIMELINE");
    on_ = v != nullptr && *v != '\0' && std::string(v) != "0";
  }
  bool on() const { return on_; }
  void Log(const char* event, const std::string& input = {}) {
    if (!on_) return;
    const double ms = std::chrono::duration<double, std::milli>(
                          std::chrono::steady_clock::now().time_since_epoch())
                          .count();
    const long tid = static_cast<long>(::syscall(SYS_gettid));
    std::lock_guard<std::mutex> lock(mutex_);
    std::cerr << fmt::format("timeline {:.3f} {} {}{}{}\n", ms, tid, event, input.empty() ? "" : " ",
                             input);
  }

 private:
  bool on_ = false;
  std::mutex mutex_;
};

struct AnalyzeOptions {
  std::vector<std::string> inputs;
  runtime::AnalyzeOutputs out;  // -o, --jsonl, --fap, --report, --keyframes, --resynth
  bool force = false;
  std::string gain;          // --gain for the avatar of --resynth / --report
  PipelineOptions pipeline;  // --neutral, --no-temporal, --drift, --sequence
  // Video files: the two-pass read (default), --one-pass, --clip-posterior.
  runtime::TwoPass two_pass = runtime::TwoPass::kClipState;
  bool one_pass = false, clip_posterior = false;
  int jobs = 0;
  std::string shard;         // --shard K/N: the K-th of N shares of the inputs
  VmcFlags vmc;              // --vmc: each frame to a VTuber app, at the clip's pace
  ModelPaths models;
};

int RunAnalyze(const AnalyzeOptions& options) {
  Timeline timeline;
  if (timeline.on()) timeline.Log("main", "pid " + std::to_string(getpid()));
  AnalyzeOptions o = options;
  if (const std::string conflict = PipelineFlagsConflict(o.pipeline); !conflict.empty()) {
    std::cerr << "padface analyze: " << conflict << "\n";
    return kExitUsage;
  }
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
  if (Status st = runtime::CheckAnalyzeInputs(o.inputs, o.out); !st) {
    std::cerr << "padface analyze: " << st.error().message << "\n";
    return kExitUsage;
  }
  std::unique_ptr<runtime::AvatarRendering> rendering;
  if (o.out.report || !o.out.resynth.empty()) {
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
  timeline.Log("models-loaded");
  InstallStopSignals();
  std::mutex log;
  if (o.one_pass) o.two_pass = runtime::TwoPass::kOff;
  if (o.clip_posterior) o.two_pass = runtime::TwoPass::kClipPosterior;
  runtime::BatchOptions bo;
  bo.output_dir = o.out.output_dir;
  bo.force = o.force || !o.vmc.target.empty();  // --vmc: send it even if the files are done
  bo.jobs = o.jobs;
  bo.stop = &StopFlag();
  bo.settings = runtime::AnalyzeSettings(o.pipeline, o.two_pass, o.models.pad_pep,
                                         o.models.pep_fap, o.gain);
  bo.outputs = [&o](const std::string& input) { return runtime::AnalyzeOutputFiles(o.out, input); };
  bo.on_done = [&log](const runtime::BatchResult& r, size_t finished, size_t total) {
    const std::string line =
        "padface analyze: " + runtime::BatchProgressLine(r, finished, total) + "\n";
    std::lock_guard<std::mutex> lock(log);
    std::cerr << line;  // one write: the timeline's lines never land inside it
  };
  runtime::AnalyzeInputOptions ai;
  ai.outputs = o.out;
  ai.pipeline = o.pipeline;
  ai.two_pass = o.two_pass;
  // Decoding ahead pays only with a core to spare (see OpenAnalysisInput).
  ai.decode_ahead = runtime::BatchJobs(o.jobs, o.inputs.size()) <
                    static_cast<int>(std::thread::hardware_concurrency());
  // OpenCV's own thread pool (TBB) off (issue 18, session 18): in a profile
  // of six clips at -j 1 its worker took ~5% of the CPU samples, 3 of its
  // 121 in OpenCV's code and the rest waiting in TBB and sched_yield, beside
  // jobs that keep the cores busy. The same pixels either way (every OpenCV
  // call here computes each output pixel alone, whatever the stripes).
  // FFmpeg's decoder threads stay one per core whatever the jobs: an H.264
  // decoder with one thread gives the frames drained at the end of a file
  // their own time stamps where the threaded one (and OpenCV) gives none, so
  // capping them per job would make the rows depend on -j.
  cv::setNumThreads(1);
  ai.staged_when_spare = true;  // one clip with -j 2, a batch's last input
  ai.inputs = o.inputs;
  if (!o.vmc.target.empty()) {  // only then: an extra sink makes the two passes read ahead
    ai.extra_sink = [&]() -> Expected<std::unique_ptr<runtime::FrameSink>> {
      auto vmc = MakeVmcSink(o.vmc, /*paced=*/true, *model);
      if (!vmc) return vmc.error();
      return std::unique_ptr<runtime::FrameSink>(std::move(*vmc));
    };
  }
  ai.stop = &StopFlag();
  ai.on_frame = [&log, &timeline](const std::string& input, int frames, int64_t total) {
    if (frames == 1) timeline.Log("first-frame", input);
    if (const int percent = runtime::TenthPassed(frames, total)) {
      std::lock_guard<std::mutex> lock(log);
      std::cerr << fmt::format("padface analyze: {}: {}%\n", input, percent);
    }
  };
  ai.on_second_read = [&log](const std::string& input) {
    std::lock_guard<std::mutex> lock(log);
    std::cerr << fmt::format(
        "padface analyze: {}: the clip shows calm face and expression: read again against its "
        "calm frames' neutral (--one-pass: once)\n", input);
  };
  timeline.Log("batch-start");
  auto results = runtime::RunBatch(o.inputs, bo, [&](const std::string& input) {
    timeline.Log(runtime::BatchSpareJobs() > 0 ? "take-staged" : "take", input);
    runtime::BatchResult r = runtime::AnalyzeInput(input, ai, *templates, *model, rendering.get());
    timeline.Log(r.second_read ? "end-second-read-owed" : "end", input);
    r.error = WithFlagNames(r.error);
    return r;
  });
  timeline.Log("batch-end");
  if (!results) {
    std::cerr << "padface analyze: " << results.error().message << "\n";
    return kExitFailure;
  }
  fmt::print("{}", runtime::BatchSummaryTable(*results, o.out));
  int failed = 0;
  for (const runtime::BatchResult& r : *results) failed += r.error.empty() ? 0 : 1;
  if (o.out.report && o.inputs.size() > 1 && !StopRequested()) {
    if (Status st = runtime::WriteBatchIndex(*results, o.out); !st) {
      std::cerr << "padface analyze: " << st.error().message << "\n";
      ++failed;
    }
  }
  if (StopRequested()) {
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
  sub->add_option("-o,--output-dir", o->out.output_dir, "folder for the outputs (<input>.pad.csv, ...)")
      ->capture_default_str();
  AddPipelineFlags(sub, &o->pipeline);
  sub->add_flag("--jsonl", o->out.jsonl, "also write <input>.pad.jsonl (JSON Lines)");
  sub->add_flag("--fap", o->out.fap,
                "also write <input>.fap: the re-synthesised animation (MPEG-4 FAP text file)");
  sub->add_flag("--report", o->out.report,
                "also write <input>.html (plots, summary, keyframes with the avatar; index.html "
                "for several inputs)");
  sub->add_option("--keyframes", o->out.keyframes, "keyframes per report")
      ->capture_default_str()
      ->check(CLI::Range(1, 12));
  sub->add_option(
      "--resynth", o->out.resynth,
      "video (.mp4/.avi) of the input | its landmarks | the avatar at the estimated PAD "
      "(one input)");
  sub->add_option("--gain", o->gain,
                  "avatar expressiveness gain for --resynth / --report (as padface render --gain)");
  auto* one = sub->add_flag(
      "--one-pass,--no-two-pass", o->one_pass,
      "video without --neutral: the causal read, the neutral adapting as the clip plays (as live "
      "and replay read); default: two passes, the causal neutral run over the whole clip first "
      "and, where the clip shows both calm face and expression, every frame (those before the "
      "calm too) measured against its calm frames' neutral; any other clip reads as with "
      "--one-pass, row for row");
  auto* post = sub->add_flag(
      "--clip-posterior", o->clip_posterior,
      "video without --neutral: two passes, the neutral the learned model's posterior given "
      "every frame of the clip (issue 13's thirteenth round; loses on CREMA-D)");
  one->excludes(post);
  sub->add_flag_callback("--two-pass", [] {},
                         "the default two-pass read of video files, said explicitly (since "
                         "session 15; the earlier --two-pass is --clip-posterior)")
      ->excludes(one)
      ->excludes(post);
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
