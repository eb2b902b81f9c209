#include "frame_pipeline.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "neutral_images.h"

namespace padface::app {
namespace {

// The stranger default of the options: the learned model given, else the shipped one.
Expected<NeutralEstimator> StrangerOf(const PipelineOptions& options) {
  if (options.stranger_model.empty()) return NeutralEstimator::DefaultStranger(options.analyzer.stranger);
  auto model = LoadStrangerNeutralModel(options.stranger_model);
  if (!model) return Error{"--stranger-model: " + model.error().message};
  return NeutralEstimator::Learned(std::make_shared<const StrangerNeutralModel>(std::move(*model)),
                                   options.analyzer.stranger);
}

}  // namespace

Expected<FramePipeline> FramePipeline::Create(const PipelineOptions& options,
                                              const PepFapTemplates& templates,
                                              const PadPepModel& model, bool is_still) {
  is_still = is_still && !options.sequence;
  auto stranger = StrangerOf(options);
  if (!stranger) return stranger.error();
  auto analyzer = FaceAnalyzer::Create(options.analyzer, templates, std::move(*stranger));
  if (!analyzer) return analyzer.error();
  if (options.neutral_face) {
    analyzer->neutral() = NeutralEstimator::Given(*options.neutral_face);
  } else if (!options.neutral_images.empty()) {
    if (Status st = UseNeutralImages(*analyzer, options.neutral_images); !st) return st.error();
  }
  EstimatorOptions eo;
  eo.prior = options.prior;
  auto estimator = PadEstimator::Create(model, eo);
  if (!estimator) return estimator.error();
  PadFilterOptions fo;
  fo.temporal = options.temporal && !is_still;
  fo.drift_sd_per_sqrt_s = options.drift_sd_per_sqrt_s;
  fo.categories = options.categories;
  auto filter = PadFilter::Create(*estimator, fo);
  if (!filter) return filter.error();
  return FramePipeline(std::move(*analyzer), std::move(*filter), is_still);
}

Expected<PipelineFrame> FramePipeline::Process(const Frame& f) {
  PipelineFrame out;
  // Stills are stills: nothing of one image carries over to the next.
  if (is_still_) Reset();
  out.analysis = analyzer_.Analyze(f.image_bgr, f.index, f.timestamp_s, is_still_);
  // Stills of a folder carry increasing nominal timestamps; guard anyway.
  const double t = std::max(f.timestamp_s, last_t_ + 1e-6);
  last_t_ = t;
  out.ok = out.analysis.has_peps && out.analysis.track.landmarks_px.has_value();
  auto est = filter_.Update(t, out.analysis.peps, out.ok);
  if (!est) return est.error();
  out.estimate = std::move(*est);
  return out;
}

void FramePipeline::Reset() {
  analyzer_.Reset();
  filter_.Reset();
}

Expected<std::optional<NeutralFace>> ClipNeutral(FrameSource& source, const PipelineOptions& options,
                                                 const PepFapTemplates& templates, int* frames_used) {
  auto stranger = StrangerOf(options);
  if (!stranger) return stranger.error();
  auto analyzer = FaceAnalyzer::Create(options.analyzer, templates, std::move(*stranger));
  if (!analyzer) return analyzer.error();
  const bool still = IsStills(source.info()) && !options.sequence;
  int used = 0;
  double last_t = -1e300;
  while (true) {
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
  return analyzer->neutral().Current();
}

void AddPipelineFlags(CLI::App* sub, PipelineOptions* options) {
  sub->add_option("--neutral", options->neutral_images,
                  "neutral image(s) of the person, or a profile from 'padface calibrate' "
                  "(me.neutral.json); else the stranger default");
  sub->add_flag("--sequence", options->sequence,
                "an image folder is one face over time (tracking, temporal prior, adapting "
                "neutral); default: unrelated stills, each analysed alone");
  sub->add_option("--stranger-model", options->stranger_model,
                  "learned stranger neutral model (default: the shipped "
                  "models/stranger_neutral.json; 'padface neutral train')");
  sub->add_option("--neutral-noise-sd", options->analyzer.measure.neutral_noise_reference_sd,
                  "the PEP noise a predicted (stranger) neutral's uncertainty is weighed against "
                  "(0: ignore that uncertainty)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_flag_callback(
      "--no-temporal", [options] { options->temporal = false; },
      "per-frame PAD, no temporal prior");
  sub->add_option("--drift", options->drift_sd_per_sqrt_s,
                  "temporal prior: PAD drift per sqrt(second)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  AddCategoryFilterFlags(sub, &options->categories, "--prior categories on video");
  AddPriorFlag(sub, &options->prior,
               " (categories on video: the category filter, a switching filter over the "
               "categories; per frame with --no-temporal)");
}

void AddCategoryFilterFlags(CLI::App* sub, CategoryFilterOptions* options,
                            const std::string& when) {
  sub->add_option("--category-hold", options->category_hold_s,
                  when + ": the category filter's mean seconds in one category (0: none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--category-tau", options->pad_time_constant_s,
                  when + ": the category filter's PAD time constant within a category, "
                  "seconds (0: none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
}

void AddPriorFlag(CLI::App* sub, PriorKind* prior, const std::string& what) {
  sub->add_option_function<std::string>(
         "--prior",
         [prior](const std::string& name) {
           *prior = name == "categories" ? PriorKind::kCategories : PriorKind::kNeutral;
         },
         "PAD prior: neutral (weak, toward neutral; default) or categories (the "
         "model's category prior: one Gaussian per expression category of its training "
         "labels)" + what)
      ->check(CLI::IsMember({"neutral", "categories"}));
}

std::string PadCsvHeader() {
  std::string h = "frame,timestamp,state,confidence,yaw_deg,pitch_deg,roll_deg";
  for (const PepInfo& p : PepTable()) h += "," + std::string(p.code);
  for (const PepInfo& p : PepTable()) h += ",conf_" + std::string(p.code);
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

}  // namespace padface::app
