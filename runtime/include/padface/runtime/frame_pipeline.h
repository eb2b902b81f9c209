#pragma once
// FramePipeline: one frame in, tracking + PEPs + PAD out. The per-frame path
// that analyze, replay and live share, so that the three cannot drift apart:
//   Frame --FaceAnalyzer--> FrameAnalysis (state, landmarks, pose, PEPs)
//         --PadFilter (Ceres inverse + temporal prior, or the category
//           filter under the category prior)--> PadEstimate
// and the one CSV / JSON Lines row format of a processed frame (the
// per-frame schema, padface/core/frame_columns.h).
// No command-line dependency: the options are a struct (the apps bind their
// flags to it, apps/padface/pipeline_flags.h), and errors about an option
// start with the option's field name ("neutral_images: ...",
// "stranger_model: ...") for the apps to map to their flag names.
// THREAD SAFETY: one thread per pipeline, or one per stage of Track / Finish
// (see there); move-only.

#include <nlohmann/json.hpp>
#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/core/model_files.h"
#include "padface/core/status.h"
#include "padface/inverse/estimator.h"
#include "padface/tracking/face_analyzer.h"

namespace padface::runtime {

struct PipelineOptions {
  std::vector<std::string> neutral_images;  // empty: the stranger default; or one profile .json
  // A neutral already known (e.g. the first pass of a two-pass analysis);
  // overrides neutral_images.
  std::optional<tracking::NeutralFace> neutral_face;
  // neutral_face is an estimate from the clip (two-pass), not the person's
  // own neutral: the category PEP offsets stay off with it.
  bool neutral_face_estimated = false;
  // The model's category PEP offsets (EstimatorOptions::use_category_pep_
  // offsets), used on the frames whose PEPs are measured against the
  // person's own neutral (NeutralMode::kGiven: neutral images, a profile, a
  // neutral clip, a calibration window; not the stranger neutral, not the
  // two-pass estimate), switched when the neutral mode changes (during a
  // calibration window the previous frame's choice is kept: the neutral
  // does not change until it ends). false: never (--no-category-pep-offsets).
  bool category_pep_offsets = true;
  // An image folder is a sequence of one face (tracking state, temporal
  // prior, One Euro filter, adapting neutral), not a set of unrelated
  // stills (--sequence).
  bool sequence = false;
  // The learned stranger neutral model (--stranger-model); empty: the
  // shipped models/stranger_neutral.json.
  std::string stranger_model;
  bool temporal = true;                     // PAD temporal prior (never on stills)
  double drift_sd_per_sqrt_s = inverse::PadFilterOptions().drift_sd_per_sqrt_s;
  // PAD prior; kCategories (the default) needs a model with a category prior
  // (kNeutral, the weak prior toward neutral, for one without). With the
  // temporal prior on video it is the category filter (CategoryFilter);
  // on stills and with temporal off, the per-frame category prior. (The
  // default since issue 13's fourth round: README, "The category prior on
  // video".)
  inverse::PriorKind prior = inverse::PriorKind::kCategories;
  inverse::CategoryFilterOptions categories;  // the category filter's time constants
  // How the category prior's component is chosen (EstimatorOptions::
  // mixture_decision; --mixture-evidence: by the PEPs' marginal likelihood).
  inverse::MixtureDecision mixture_decision = inverse::MixtureDecision::kJointMap;
  // true (--neutral-noise-per-pep-reference): a predicted neutral's per-PEP
  // uncertainty is weighed against each PEP's own residual spread in `model`
  // (PepMeasureOptions::neutral_noise_reference_per_pep, set by Create;
  // issue 13, twelfth round). false (the default): the single
  // analyzer.measure.neutral_noise_reference_sd for every PEP.
  bool neutral_noise_per_pep = false;
  tracking::AnalyzerOptions analyzer;
};

// The combinations of PipelineOptions that cannot mean what they say, which
// `analyze`, `replay` and the Python module refuse (each naming its own
// options).
enum class PipelineConflict {
  kNone,
  // analyzer.measure.neutral_noise_full_covariance with
  // neutral_noise_reference_sd 0 (the neutral's uncertainty ignored: nothing
  // to weigh).
  kFullCovarianceWithoutNoise,
  // mixture_decision kEvidence without prior kCategories (no components).
  kEvidenceWithoutCategories,
};
PipelineConflict ConflictOf(const PipelineOptions& options);

struct PipelineFrame {
  tracking::FrameAnalysis analysis;
  inverse::PadEstimate estimate;
  bool ok = false;  // a face with PEPs was measured and used
};

class FramePipeline {
 public:
  // is_still: the input is a single image or an image folder: each image is
  // analysed as if alone (exhaustive detection, no temporal filters, the
  // track, the neutral and the PAD state forgotten before every image)
  // unless options.sequence. Fails with the neutral image or model that is
  // unusable.
  static Expected<FramePipeline> Create(const PipelineOptions& options,
                                        const PepFapTemplates& templates, const PadPepModel& model,
                                        bool is_still);

  // Timestamps must increase; a repeated one is nudged forward by 1 us.
  Expected<PipelineFrame> Process(const capture::Frame& frame);
  // Process in two stages (FaceAnalyzer::Observe / Measure), for the staged
  // run (staged_run.h): on a clip, Process(f) == Finish(f, Track(f)); Track
  // of frame t+1 may run on one thread while Finish of frame t runs on
  // another (each stage on one thread, Finish in Track's order). Not for
  // stills (Process resets everything before each one).
  tracking::TrackedFrame Track(const capture::Frame& frame);
  Expected<PipelineFrame> Finish(const capture::Frame& frame, tracking::TrackedFrame tracked);
  bool is_still() const { return is_still_; }

  tracking::FaceAnalyzer& analyzer() { return analyzer_; }
  // Forget the track and the PAD state (e.g. after a camera came back).
  void Reset();

 private:
  FramePipeline(tracking::FaceAnalyzer analyzer, inverse::PadFilter filter, bool is_still,
                bool offsets_when_given)
      : analyzer_(std::move(analyzer)),
        filter_(std::move(filter)),
        is_still_(is_still),
        offsets_when_given_(offsets_when_given) {}
  tracking::FaceAnalyzer analyzer_;
  inverse::PadFilter filter_;
  bool is_still_;
  bool offsets_when_given_;  // PipelineOptions::category_pep_offsets, not with an estimated neutral
  double last_t_ = -1e300;
};

// A single image or an image folder: a set of stills, each analysed alone
// unless PipelineOptions::sequence (SourceInfo::is_still is true for a single
// image only: the capture layer reads a folder as a sequence).
inline bool IsStills(const capture::SourceInfo& info) {
  return info.kind == capture::SourceKind::kImage || info.kind == capture::SourceKind::kImageSequence;
}

// The first pass of a two-pass analysis: the person's neutral from a whole
// source (every frame tracked and fed to the learned stranger neutral; the
// neutral is the model's posterior given all the frames it kept,
// NeutralEstimator::ClipPosteriorNeutral, issue 13's thirteenth round, with
// its uncertainty carried into the second pass's PEP weights). nullopt when
// no usable face was seen. `frames_used` (optional) gets the count of frames
// with a face. For video frames: a still's neutral is mirror-averaged
// (PredictNeutral), which this clip posterior is not, so OpenAnalysisInput
// never calls it on stills.
// `stop` (may be null): the first pass ends early when it is set (the
// neutral from the frames seen so far; the read after it stops at once).
Expected<std::optional<tracking::NeutralFace>> ClipNeutral(capture::FrameSource& source, const PipelineOptions& options,
                                                 const PepFapTemplates& templates,
                                                 int* frames_used = nullptr,
                                                 const std::atomic<bool>* stop = nullptr);

// The first pass of the two-pass read that is `analyze`'s default for video
// files (issue 13, fourteenth round): the causal stranger neutral (the one
// the one-pass read adapts frame by frame) run over the whole source, its
// state at the end (NeutralEstimator::ClipEndState: its samples and each
// one's own expression energy), and the neutral of the clip's calm frames
// alone (NeutralEstimator::CalmFramesNeutral at kTwoPassCalmEnergy, with
// its n_eff): the one the second pass measures against when the clip shows
// calm face and expression. (Not the estimate given every sample, the
// median of all: where half a clip smiles it takes in the smile, and the
// calm half then reads DIS: docs/history/unseen-faces.md, fourteenth round.)
struct ClipFirstPass {
  tracking::NeutralEstimator::CausalState state;
  std::optional<tracking::NeutralFace> calm_neutral;
  double calm_n_eff = 1;
};
Expected<ClipFirstPass> ClipCausalState(capture::FrameSource& source, const PipelineOptions& options,
                                        const PepFapTemplates& templates,
                                        int* frames_used = nullptr,
                                        const std::atomic<bool>* stop = nullptr);

// How `analyze` reads a video file without a given neutral.
enum class TwoPass {
  kOff,        // one pass: the neutral adapts causally (as live and replay read)
  kClipState,  // ClipCausalState first; calm face and expression seen: every
               // frame against the calm frames' neutral; else the causal read
  kClipPosterior,  // ClipNeutral first (the thirteenth round's --two-pass)
};
// Whether kClipState measures a clip against its calm frames' neutral:
// only when the clip shows both calm face and expression, each frame judged
// alone by the learned model (CausalState::own_energies: its expression
// energy against its own single-frame neutral): at least
// kTwoPassMinSamples samples at or below kTwoPassCalmEnergy and as many at
// or above kTwoPassExpressiveEnergy. A clip of calm face only is read by
// the causal neutral from calm face from its first frame on, and one that
// holds an expression has no calm face to learn the person's neutral from:
// for both the second pass is the causal read (the same rows as one pass).
// Only where calm and expression both occur does their order matter (an
// expression before the calm: the causal read cannot use the calm for it).
// What did not work (docs/history/unseen-faces.md, fourteenth round): the calm
// seconds (counted against the clip's own neutral: CREMA-D's held ANG
// earns 1.0 s, its NEU 0.7 s) and the spread of the energies against the
// clip's neutral (held ANG 2.6, held NEU 0.7, NEU joined to DIS 1.1).
// The energies are set on CREMA-D actor 1001 (NEU frames 0.10 to 0.37;
// HAP's least expressive 0.35, most 1.5; ANG, SAD, FEA overlap NEU).
inline constexpr double kTwoPassCalmEnergy = 0.3;
inline constexpr double kTwoPassExpressiveEnergy = 1.0;
inline constexpr int kTwoPassMinSamples = 3;
bool ClipShowsCalmAndExpressiveFace(const ClipFirstPass& pass);
// The first pass's result from an analyzer that has seen the whole clip
// (ClipCausalState's, or a finished causal read's: its neutral estimator
// has seen the same frames).
ClipFirstPass ClipStateOf(const tracking::FaceAnalyzer& analyzer);
// Whether a second pass can apply: no neutral given, and a video (or a
// folder read as a sequence).
bool TwoPassApplies(const PipelineOptions& options, const capture::SourceInfo& info);

// One input as `analyze` runs it: the source opened and its pipeline (a
// still or image folder each image alone unless options.sequence). With
// two_pass (not kOff) and no neutral given, a clip is read first by a pass
// of ClipCausalState (kClipState) or ClipNeutral (kClipPosterior) over a
// second opening of the source. With decode_ahead the
// next frames decode on their own thread (DecodeAhead; the same frames, so
// the same results): worth it when a core is spare, e.g. one job on two
// cores (six CREMA-D clips -j 1: about 14% less wall time), a loss when
// every core already runs a job (the same clips -j 2: slower). Errors about
// an option start with its field name, as FramePipeline::Create's.
struct AnalysisInput {
  std::unique_ptr<capture::FrameSource> source;
  capture::SourceInfo info;
  FramePipeline pipeline;
};
// `stop` (may be null) as for ClipNeutral.
Expected<AnalysisInput> OpenAnalysisInput(const std::string& path, const PipelineOptions& options,
                                TwoPass two_pass, const PepFapTemplates& templates,
                                const PadPepModel& model, bool decode_ahead = false,
                                const std::atomic<bool>* stop = nullptr);

// The per-frame CSV (header ends with a newline; a row too).
std::string PadCsvHeader();
std::string PadCsvRow(const capture::Frame& frame, const PipelineFrame& p);
// The same frame as one JSON object (for --jsonl).
nlohmann::ordered_json PadJsonRow(const capture::Frame& frame, const PipelineFrame& p);

}  // namespace padface::runtime
