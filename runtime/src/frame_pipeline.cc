#include "padface/runtime/frame_pipeline.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "padface/runtime/neutral_images.h"
#include "padface/core/frame_columns.h"

namespace padface::runtime {
using tracking::FaceAnalyzer;
using tracking::FrameAnalysis;
using tracking::LoadStrangerNeutralModel;
using tracking::NeutralEstimator;
using tracking::NeutralFace;
using tracking::NeutralModeName;
using tracking::StrangerNeutralModel;
using tracking::TrackStateName;
using inverse::EstimatorOptions;
using inverse::PadEstimate;
using inverse::PadEstimator;
using inverse::PadFilter;
using inverse::PadFilterOptions;
namespace {

using capture::DecodeAhead;
using capture::Frame;
using capture::FrameSource;
using capture::OpenFrameSource;
using capture::SourceInfo;

// The stranger default of the options: the learned model given, else the shipped one.
Expected<NeutralEstimator> StrangerOf(const PipelineOptions& options) {
  if (options.stranger_model.empty()) return NeutralEstimator::DefaultStranger(options.analyzer.stranger);
  auto model = LoadStrangerNeutralModel(options.stranger_model);
  if (!model) return Error{"stranger_model: " + model.error().message};
  return NeutralEstimator::Learned(std::make_shared<const StrangerNeutralModel>(std::move(*model)),
                                   options.analyzer.stranger);
}

}  // namespace

PipelineConflict ConflictOf(const PipelineOptions& options) {
  const auto& measure = options.analyzer.measure;
  if (measure.neutral_noise_full_covariance && !(measure.neutral_noise_reference_sd > 0))
    return PipelineConflict::kFullCovarianceWithoutNoise;
  if (options.mixture_decision == inverse::MixtureDecision::kEvidence &&
      options.prior != inverse::PriorKind::kCategories)
    return PipelineConflict::kEvidenceWithoutCategories;
  return PipelineConflict::kNone;
}

Expected<FramePipeline> FramePipeline::Create(const PipelineOptions& options,
                                              const PepFapTemplates& templates,
                                              const PadPepModel& model, bool is_still) {
  is_still = is_still && !options.sequence;
  auto stranger = StrangerOf(options);
  if (!stranger) return stranger.error();
  tracking::AnalyzerOptions ao = options.analyzer;
  ao.measure = tracking::WithModelResidualReference(ao.measure, model, options.neutral_noise_per_pep);
  auto analyzer = FaceAnalyzer::Create(ao, templates, std::move(*stranger));
  if (!analyzer) return analyzer.error();
  if (options.neutral_face) {
    analyzer->neutral() = options.neutral_face_estimated
                              ? NeutralEstimator::Estimated(*options.neutral_face)
                              : NeutralEstimator::Given(*options.neutral_face);
  } else if (!options.neutral_images.empty()) {
    if (Status st = UseNeutralImages(*analyzer, options.neutral_images); !st) return st.error();
  }
  EstimatorOptions eo;
  eo.prior = options.prior;
  eo.mixture_decision = options.mixture_decision;
  auto estimator = PadEstimator::Create(model, eo);
  if (!estimator) return estimator.error();
  PadFilterOptions fo;
  fo.temporal = options.temporal && !is_still;
  fo.drift_sd_per_sqrt_s = options.drift_sd_per_sqrt_s;
  fo.categories = options.categories;
  auto filter = PadFilter::Create(*estimator, fo);
  if (!filter) return filter.error();
  const bool offsets =
      options.category_pep_offsets && !(options.neutral_face && options.neutral_face_estimated);
  return FramePipeline(std::move(*analyzer), std::move(*filter), is_still, offsets);
}

Expected<PipelineFrame> FramePipeline::Process(const Frame& f) {
  // Stills are stills: nothing of one image carries over to the next.
  if (is_still_) Reset();
  return Finish(f, Track(f));
}

tracking::TrackedFrame FramePipeline::Track(const Frame& f) {
  return analyzer_.Observe(f.image_bgr, f.index, f.timestamp_s, is_still_);
}

Expected<PipelineFrame> FramePipeline::Finish(const Frame& f, tracking::TrackedFrame tracked) {
  PipelineFrame out;
  out.analysis = analyzer_.Measure(std::move(tracked));
  // Stills of a folder carry increasing nominal timestamps; guard anyway.
  const double t = std::max(f.timestamp_s, last_t_ + 1e-6);
  last_t_ = t;
  out.ok = out.analysis.has_peps && out.analysis.track.landmarks_px.has_value();
  // The category PEP offsets where the PEPs are measured against the
  // person's own neutral (PipelineOptions::category_pep_offsets).
  if (out.analysis.neutral_mode == tracking::NeutralMode::kGiven) {
    filter_.UseCategoryPepOffsets(offsets_when_given_);
  } else if (out.analysis.neutral_mode == tracking::NeutralMode::kStranger ||
             out.analysis.neutral_mode == tracking::NeutralMode::kEstimated) {
    filter_.UseCategoryPepOffsets(false);
  }
  auto est = filter_.Update(t, out.analysis.peps, out.ok);
  if (!est) return est.error();
  out.estimate = std::move(*est);
  return out;
}

void FramePipeline::Reset() {
  analyzer_.Reset();
  filter_.Reset();
}

namespace {

// A first pass: every frame of `source` tracked and fed to a stranger
// neutral estimator (the one the causal read uses); the analyzer after the
// last frame.
Expected<FaceAnalyzer> FirstPass(FrameSource& source, const PipelineOptions& options,
                                 const PepFapTemplates& templates, int* frames_used,
                                 const std::atomic<bool>* stop) {
  auto stranger = StrangerOf(options);
  if (!stranger) return stranger.error();
  auto analyzer = FaceAnalyzer::Create(options.analyzer, templates, std::move(*stranger));
  if (!analyzer) return analyzer.error();
  const bool still = IsStills(source.info()) && !options.sequence;
  int used = 0;
  double last_t = -1e300;
  while (!(stop && stop->load())) {
    auto next = source.Next();
    if (!next) return next.error();
    if (!next->has_value()) break;
    const Frame& f = **next;
    const double t = std::max(f.timestamp_s, last_t + 1e-6);
    last_t = t;
    if (still) analyzer->tracker().Reset();
    if (analyzer->Analyze(f.image_bgr, f.index, t, still).has_peps) ++used;
  }
  if (frames_used) *frames_used = used;
  return analyzer;
}

}  // namespace

Expected<std::optional<NeutralFace>> ClipNeutral(FrameSource& source, const PipelineOptions& options,
                                                 const PepFapTemplates& templates, int* frames_used,
                                                 const std::atomic<bool>* stop) {
  auto analyzer = FirstPass(source, options, templates, frames_used, stop);
  if (!analyzer) return analyzer.error();
  // The learned model's posterior given every frame kept (issue 13,
  // thirteenth round); the causal estimate only without a learned model.
  if (auto clip = analyzer->neutral().ClipPosteriorNeutral()) return clip;
  return analyzer->neutral().Current();
}

bool ClipShowsCalmAndExpressiveFace(const ClipFirstPass& pass) {
  const NeutralEstimator::CausalState& state = pass.state;
  int calm = 0, expressive = 0;
  for (double e : state.own_energies) {
    calm += e <= kTwoPassCalmEnergy;
    expressive += e >= kTwoPassExpressiveEnergy;
  }
  return pass.calm_neutral && calm >= kTwoPassMinSamples && expressive >= kTwoPassMinSamples;
}

ClipFirstPass ClipStateOf(const FaceAnalyzer& analyzer) {
  ClipFirstPass out;
  out.state = analyzer.neutral().ClipEndState();
  out.calm_neutral = analyzer.neutral().CalmFramesNeutral(kTwoPassCalmEnergy, &out.calm_n_eff,
                                                          &out.state.own_energies);
  return out;
}

Expected<ClipFirstPass> ClipCausalState(FrameSource& source, const PipelineOptions& options,
                                        const PepFapTemplates& templates, int* frames_used,
                                        const std::atomic<bool>* stop) {
  auto analyzer = FirstPass(source, options, templates, frames_used, stop);
  if (!analyzer) return analyzer.error();
  return ClipStateOf(*analyzer);
}

bool TwoPassApplies(const PipelineOptions& options, const SourceInfo& info) {
  return options.neutral_images.empty() && !options.neutral_face &&
         (!IsStills(info) || options.sequence);
}

Expected<AnalysisInput> OpenAnalysisInput(const std::string& path, const PipelineOptions& options,
                                TwoPass two_pass, const PepFapTemplates& templates,
                                const PadPepModel& model, bool decode_ahead,
                                const std::atomic<bool>* stop) {
  auto source = OpenFrameSource(path);
  if (!source) return source.error();
  const SourceInfo info = (*source)->info();
  PipelineOptions po = options;
  // Two passes, for a clip without a given neutral (never on stills: each
  // is read alone). kClipState (issue 13, fourteenth round): the first pass
  // runs the causal neutral over the whole clip; when the clip shows both
  // calm face and expression (ClipShowsCalmAndExpressiveFace), the second
  // measures every frame, those before the calm too, against the neutral
  // of the calm frames with the uncertainty their n_eff earns; any other
  // clip is read by the second pass as the causal read reads it (the same
  // rows). kClipPosterior (thirteenth round):
  // every frame against the learned model's posterior given all frames.
  if (two_pass != TwoPass::kOff && TwoPassApplies(po, info)) {
    auto first = OpenFrameSource(path);
    if (!first) return first.error();
    std::unique_ptr<FrameSource> pass1 = std::move(*first);
    if (decode_ahead) pass1 = DecodeAhead(std::move(pass1));
    if (two_pass == TwoPass::kClipPosterior) {
      auto neutral = ClipNeutral(*pass1, po, templates, nullptr, stop);
      if (!neutral) return neutral.error();
      po.neutral_face = *neutral;  // none found: the second pass stays a stranger's
      po.neutral_face_estimated = true;  // the clip's estimate: no category PEP offsets
    } else {
      auto state = ClipCausalState(*pass1, po, templates, nullptr, stop);
      if (!state) return state.error();
      if (ClipShowsCalmAndExpressiveFace(*state)) {
        po.neutral_face = std::move(state->calm_neutral);
        po.neutral_face_estimated = true;
      }
    }
  }
  auto pipeline = FramePipeline::Create(po, templates, model, IsStills(info));
  if (!pipeline) return pipeline.error();
  std::unique_ptr<FrameSource> frames = std::move(*source);
  if (decode_ahead) frames = DecodeAhead(std::move(frames));
  return AnalysisInput{std::move(frames), info, std::move(*pipeline)};
}

std::string PadCsvHeader() {
  std::string h = "frame,timestamp,state,confidence,yaw_deg,pitch_deg,roll_deg";
  for (int i = 0; i < kPepCount; ++i) h += "," + PepColumn(i);
  for (int i = 0; i < kPepCount; ++i) h += "," + PepConfidenceColumn(i);
  return h + ",P,A,D,sigma_P,sigma_A,sigma_D,residual,nearest_word,neutral_mode\n";
}

std::string PadCsvRow(const Frame& f, const PipelineFrame& p) {
  const FrameAnalysis& a = p.analysis;
  const PadEstimate& e = p.estimate;
  constexpr double kDeg = 180.0 / M_PI;
  std::string row = fmt::format("{},{:.6f},{},{:.4f}", f.index, f.timestamp_s,
                                TrackStateName(a.track.state), a.track.confidence);
  if (a.pose) {
    row += fmt::format(",{:.2f},{:.2f},{:.2f}", a.pose->yaw_rad * kDeg, a.pose->pitch_rad * kDeg,
                       a.pose->roll_rad * kDeg);
  } else {
    row += ",,,";
  }
  for (const PepInfo& pi : PepTable()) row += fmt::format(",{:.5f}", a.peps.value[pi.id]);
  for (const PepInfo& pi : PepTable()) row += fmt::format(",{:.4f}", a.peps.confidence[pi.id]);
  row += fmt::format(
      ",{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{},{},{}\n", e.pad.p, e.pad.a, e.pad.d, e.sigma.p,
      e.sigma.a, e.sigma.d,
      std::isnan(e.residual_rms) ? std::string() : fmt::format("{:.4f}", e.residual_rms),
      e.nearest_word, NeutralModeName(a.neutral_mode));
  return row;
}

nlohmann::ordered_json PadJsonRow(const Frame& f, const PipelineFrame& p) {
  const FrameAnalysis& a = p.analysis;
  const PadEstimate& e = p.estimate;
  nlohmann::ordered_json j;
  j["frame"] = f.index;
  j["timestamp"] = f.timestamp_s;
  j["state"] = TrackStateName(a.track.state);
  j["confidence"] = a.track.confidence;
  nlohmann::ordered_json peps = nlohmann::ordered_json::object();
  for (const PepInfo& pi : PepTable()) peps[std::string(pi.code)] = a.peps.value[pi.id];
  j["peps"] = peps;
  j["pad"] = {e.pad.p, e.pad.a, e.pad.d};
  j["sigma"] = {e.sigma.p, e.sigma.a, e.sigma.d};
  j["nearest_word"] = std::string(e.nearest_word);
  return j;
}

}  // namespace padface::runtime
