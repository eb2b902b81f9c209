#include "padface/runtime/analyze_input.h"

#include <fmt/core.h>

#include <filesystem>
#include <optional>
#include <utility>

#include "padface/capture/frame_source.h"
#include "padface/core/io.h"
#include "padface/runtime/batch.h"
#include "padface/runtime/staged_run.h"

namespace padface::runtime {
namespace {

std::string OutPath(const AnalyzeOutputs& o, const std::string& input, const std::string& suffix) {
  return BatchOutputPath(o.output_dir, input, suffix);
}

std::optional<RunStats> RunAnalysis(const std::string& input, AnalysisInput& opened,
                                    const AnalyzeInputOptions& options,
                                    const PepFapTemplates& templates, const PadPepModel& model,
                                    AvatarRendering* rendering, BatchResult* result,
                                    const std::string& staging = "");

// The second read of the default two passes writes beside the causal read's
// files (each name + this), which it replaces only once it has finished.
constexpr const char* kSecondReadStaging = ".second-read";

void DropSecondRead(const AnalyzeOutputs& o, const std::string& input) {
  for (const std::string& out : AnalyzeOutputFiles(o, input)) {
    std::error_code ec;
    std::filesystem::remove(out + kSecondReadStaging, ec);
  }
}

// Replaces each output of `input` by its staged second read (rename, in the
// same folder). A rename that fails (a share that refuses rename-over) stops
// there: the staged files left are removed, and the error names the file and
// which outputs now hold which read (the input is not marked done).
Status CommitSecondRead(const AnalyzeOutputs& o, const std::string& input) {
  std::string replaced;
  for (const std::string& out : AnalyzeOutputFiles(o, input)) {
    std::error_code ec;
    std::filesystem::rename(out + kSecondReadStaging, out, ec);
    if (ec) {
      DropSecondRead(o, input);
      return Error{"cannot replace " + out + " by the second read: " + ec.message() + "; " +
                   (replaced.empty() ? std::string("every output holds the causal read")
                                     : "the second read is in " + replaced +
                                           ", the causal read in the others")};
    }
    replaced += (replaced.empty() ? "" : ", ") + out;
  }
  return Status::Ok();
}

}  // namespace

std::vector<std::string> AnalyzeOutputFiles(const AnalyzeOutputs& o, const std::string& input) {
  std::vector<std::string> out = {OutPath(o, input, ".pad.csv")};
  if (o.jsonl) out.push_back(OutPath(o, input, ".pad.jsonl"));
  if (o.fap) out.push_back(OutPath(o, input, ".fap"));
  if (o.report) out.push_back(OutPath(o, input, ".html"));
  if (!o.resynth.empty()) out.push_back(o.resynth);
  return out;
}

BatchResult AnalyzeInput(const std::string& input, const AnalyzeInputOptions& options,
                         const PepFapTemplates& templates, const PadPepModel& model,
                         AvatarRendering* rendering) {
  const AnalyzeOutputs& o = options.outputs;
  BatchResult s;
  s.input = input;
  for (const std::string& out : AnalyzeOutputFiles(o, input)) {
    if (Status st = CheckOutputNotInput(out, "-o", options.inputs); !st) {
      s.error = st.error().message;
      return s;
    }
  }
  if ((o.report || !o.resynth.empty()) && rendering == nullptr) {
    s.error = "the report and the re-synthesised video need the avatar (internal: no rendering)";
    return s;
  }
  // The default two passes (TwoPass::kClipState) run as the causal read
  // first, which is what the second pass gives for every clip that does not
  // show both calm face and expression, so those are read once; a clip that
  // does is read again against its calm frames' neutral (ClipStateOf the
  // finished read: its analyzer's neutral estimator has seen the same frames
  // as ClipCausalState's first pass), every output rewritten.
  // Outputs that cost more than the read itself or go out as the clip plays
  // (the report's and the re-synthesised video's renders, a VMC receiver)
  // would be made twice, or sent twice: with them the first pass is
  // OpenAnalysisInput's own, which writes nothing.
  const bool deferred = options.two_pass == TwoPass::kClipState && !options.outputs.report &&
                        options.outputs.resynth.empty() && !options.extra_sink;
  if (deferred) DropSecondRead(o, input);  // a stale one (a run killed in its second read)
  auto opened = OpenAnalysisInput(input, options.pipeline, deferred ? TwoPass::kOff : options.two_pass,
                                  templates, model, options.decode_ahead, options.stop);
  if (!opened) {
    s.error = opened.error().message;
    return s;
  }
  std::optional<RunStats> run = RunAnalysis(input, *opened, options, templates, model, rendering, &s);
  bool stopped_in_second = false;
  if (run && deferred && !run->stopped && !run->error &&
      TwoPassApplies(options.pipeline, opened->info)) {
    ClipFirstPass pass = ClipStateOf(opened->pipeline.analyzer());
    // Stopped between the reads, or during the second: the causal read's
    // outputs stay whole (the second read is staged beside them and replaces
    // them only once finished), not marked done (the clip was owed a second
    // read); the message says so.
    if (ClipShowsCalmAndExpressiveFace(pass)) {
      s.second_read = true;
      if (options.stop && options.stop->load()) {
        stopped_in_second = true;
      } else {
        PipelineOptions po = options.pipeline;
        po.neutral_face = std::move(pass.calm_neutral);
        po.neutral_face_estimated = true;
        auto again = OpenAnalysisInput(input, po, TwoPass::kOff, templates, model, options.decode_ahead);
        std::optional<RunStats> second;
        if (again) {
          opened->source.reset();  // the first read's decoder, no longer needed
          if (options.on_second_read) options.on_second_read(input);
          second = RunAnalysis(input, *again, options, templates, model, rendering, &s,
                               kSecondReadStaging);
        } else {
          s.error = again.error().message;
        }
        if (second && !second->stopped && !second->error) {
          if (Status st = CommitSecondRead(o, input); !st) s.error = st.error().message;
          run = second;
        } else {
          DropSecondRead(o, input);
          if (second && second->error) s.error = second->error->message;
          if (second) stopped_in_second = second->stopped;
          // An error of the second read (its open, an output, a frame):
          // the causal read's outputs are whole.
          if (!s.error.empty()) s.error += " (in the second read; the causal read's outputs kept)";
        }
      }
    }
  }
  if (!run) return s;
  s.frames = run->frames;
  s.tracked = run->tracked;
  s.mean = run->mean_pad;
  s.interrupted = run->stopped || stopped_in_second;
  if (run->error) s.error = run->error->message;
  return s;
}

namespace {

// One read of an opened input into every output of `options` (opened anew:
// a second pass rewrites them); nullopt with s->error set when an output
// cannot be opened.
std::optional<RunStats> RunAnalysis(const std::string& input, AnalysisInput& opened,
                                    const AnalyzeInputOptions& options,
                                    const PepFapTemplates& templates, const PadPepModel& model,
                                    AvatarRendering* rendering, BatchResult* result,
                                    const std::string& staging) {
  BatchResult& s = *result;
  const AnalyzeOutputs& o = options.outputs;
  const auto out_path = [&](const char* suffix) { return OutPath(o, input, suffix) + staging; };
  const capture::SourceInfo& info = opened.info;
  const std::string stem = std::filesystem::path(input).stem().string();
  // One sink per output; rows are flushed as they go, so an interruption
  // keeps what was computed.
  std::vector<FrameSink*> sinks;
  std::vector<std::unique_ptr<FrameSink>> owned;
  auto csv = CsvSink::Open(out_path(".pad.csv"));
  if (!csv) {
    s.error = csv.error().message;
    return std::nullopt;
  }
  sinks.push_back(csv->get());
  if (o.jsonl) {
    auto j = JsonlSink::Open(out_path(".pad.jsonl"));
    if (!j) {
      s.error = j.error().message;
      return std::nullopt;
    }
    owned.push_back(std::move(*j));
    sinks.push_back(owned.back().get());
  }
  const double fps = info.fps > 0 ? info.fps : capture::SourceOptions().image_sequence_fps;
  std::optional<FapSink> fap;
  if (o.fap) {
    fap.emplace(out_path(".fap"), stem, fps, templates, model);
    sinks.push_back(&*fap);
  }
  std::optional<ResynthSink> resynth;
  if (!o.resynth.empty()) {
    auto r = ResynthSink::Create(o.resynth, fps, templates, model, rendering->avatar);
    if (!r) {
      s.error = r.error().message;
      return std::nullopt;
    }
    resynth.emplace(std::move(*r));
    sinks.push_back(&*resynth);
  }
  std::optional<ReportSink> report;
  if (o.report) {
    ReportOptions rep;
    rep.output_dir = o.output_dir;
    rep.keyframes = o.keyframes;
    rep.link_fap = o.fap;
    report.emplace(rep, input, info, templates, model, rendering);
    sinks.push_back(&*report);
  }
  if (options.extra_sink) {
    auto extra = options.extra_sink();
    if (!extra) {
      s.error = extra.error().message;
      return std::nullopt;
    }
    if (*extra) {
      owned.push_back(std::move(*extra));
      sinks.push_back(owned.back().get());
    }
  }
  RunOptions ro;
  ro.stop = options.stop;
  int frames = 0;
  ro.on_frame = [&](const capture::Frame&, const PipelineFrame&) {
    ++frames;
    if (options.on_frame) options.on_frame(input, frames, info.frame_count);
  };
  return options.staged_when_spare && BatchSpareJobs() > 0
             ? RunPipelineStaged(*opened.source, opened.pipeline, sinks, ro)
             : RunPipeline(*opened.source, opened.pipeline, sinks, ro);
}

}  // namespace

std::string BatchProgressLine(const BatchResult& r, size_t finished, size_t total) {
  const std::string count = fmt::format("[{}/{}]", finished, total);
  if (r.interrupted && r.error.empty() && r.second_read)
    return fmt::format("{} {}: interrupted before its second read (against the clip's calm face) "
                       "had finished: the causal read's {} rows kept; not marked done",
                       count, r.input, r.frames);
  if (r.interrupted && r.error.empty())
    return fmt::format("{} {}: interrupted after {} frames (rows kept; not marked done)", count,
                       r.input, r.frames);
  if (r.skipped) return fmt::format("{} {}: already done, skipped (--force redoes it)", count, r.input);
  if (!r.error.empty()) return fmt::format("{} {}: {}", count, r.input, r.error);
  return fmt::format("{} {}: done, {} frames, face in {}", count, r.input, r.frames, r.tracked);
}

std::string BatchSummaryTable(const std::vector<BatchResult>& results,
                              const AnalyzeOutputs& outputs) {
  std::string out = fmt::format("{:<40} {:>7} {:>7} {:>7} {:>7} {:>7}  {}\n", "input", "frames",
                                "tracked", "P", "A", "D", "csv");
  for (const BatchResult& r : results) {
    const std::string name = std::filesystem::path(r.input).filename().string();
    const std::string csv = OutPath(outputs, r.input, ".pad.csv");
    if (r.skipped) {
      out += fmt::format("{:<40} {:>7} {:>7} {:>7} {:>7} {:>7}  {}  (already done)\n", name, "-",
                         "-", "-", "-", "-", csv);
    } else {
      out += fmt::format("{:<40} {:>7} {:>7} {:7.3f} {:7.3f} {:7.3f}  {}{}\n", name, r.frames,
                         r.tracked, r.mean.p, r.mean.a, r.mean.d, r.frames > 0 ? csv : "-",
                         r.error.empty() ? "" : "  (error: " + r.error + ")");
    }
  }
  return out;
}

std::vector<report::IndexEntry> BatchIndexEntries(const std::vector<BatchResult>& results,
                                                  const AnalyzeOutputs& outputs) {
  std::vector<report::IndexEntry> index;
  for (const BatchResult& r : results) {
    report::IndexEntry e;
    e.input = std::filesystem::path(r.input).filename().string();
    const std::string html = OutPath(outputs, r.input, ".html");
    if (outputs.report && std::filesystem::exists(html))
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
  return index;
}

Status WriteBatchIndex(const std::vector<BatchResult>& results, const AnalyzeOutputs& outputs) {
  const std::string path = (std::filesystem::path(outputs.output_dir) / "index.html").string();
  return WriteFileAtomic(path, report::BatchIndexHtml(BatchIndexEntries(results, outputs)));
}

int TenthPassed(int64_t frames, int64_t frame_count) {
  if (frame_count <= 0 || frames <= 0 || frames > frame_count) return 0;
  const int64_t before = (frames - 1) * 10 / frame_count, now = frames * 10 / frame_count;
  return now == before ? 0 : static_cast<int>((before + 1) * 10);
}

std::string AnalyzeSettings(const PipelineOptions& p, TwoPass two_pass, const std::string& pad_pep,
                            const std::string& pep_fap, const std::string& gain) {
  std::string neutral;
  for (const std::string& n : p.neutral_images) neutral += " " + n;
  return fmt::format("neutral{}\ntemporal {}\ndrift {}\npad_pep {}\npep_fap {}\n", neutral,
                     p.temporal ? 1 : 0, p.drift_sd_per_sqrt_s, pad_pep, pep_fap) +
         fmt::format("prior {}\ncategory_hold {}\ncategory_tau {}\n",
                     p.prior == inverse::PriorKind::kCategories ? "categories" : "neutral",
                     p.categories.category_hold_s, p.categories.pad_time_constant_s) +
         fmt::format("sequence {}\npasses {}\nstranger_model {}\ngain {}\n", p.sequence ? 1 : 0,
                     two_pass == TwoPass::kOff           ? "1"
                     : two_pass == TwoPass::kClipState ? "2 clip_state"
                                                       : "2 clip_posterior",
                     p.stranger_model, gain) +
         fmt::format("neutral_noise_sd {}\nneutral_noise_reference {}\nneutral_noise_pairs {}\n"
                     "blanket_confidence {}\n",
                     p.analyzer.measure.neutral_noise_reference_sd,
                     p.neutral_noise_per_pep ? "per_pep" : "single",
                     p.analyzer.measure.neutral_noise_pair_correlation ? "correlated" : "independent",
                     p.analyzer.measure.carried_uncertainty_replaces_confidence ? 0 : 1) +
         // Only when on, so that the digests of earlier runs stay valid.
         (p.analyzer.measure.lips_from_image ? std::string("lips_from_image 1\n") : std::string()) +
         (p.analyzer.measure.neutral_noise_full_covariance ? std::string("neutral_noise_full_covariance 1\n")
                                                           : std::string()) +
         (p.mixture_decision == inverse::MixtureDecision::kEvidence ? std::string("mixture_evidence 1\n")
                                                                    : std::string());
}

Status CheckAnalyzeInputs(const std::vector<std::string>& inputs, const AnalyzeOutputs& outputs) {
  if (Status st = CheckDistinctStems(inputs); !st) return st;
  if (Status st = CheckOutputNotInput(outputs.resynth, "--resynth", inputs); !st) return st;
  if (!outputs.resynth.empty() && inputs.size() != 1) {
    return Error{"--resynth writes one video: give exactly one input (got " +
                 std::to_string(inputs.size()) + ")"};
  }
  return Status::Ok();
}

}  // namespace padface::runtime
