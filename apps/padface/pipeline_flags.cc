#include "pipeline_flags.h"

#include <utility>

#include "number_options.h"

namespace padface::app {
using inverse::CategoryFilterOptions;
using inverse::PriorKind;

void AddPipelineFlags(CLI::App* sub, PipelineOptions* options) {
  sub->add_option("--neutral", options->neutral_images,
                  "neutral image(s) of the person (read as stills), one neutral clip (read as "
                  "video frames, the median shape), or a profile from 'padface calibrate' "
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
      ->check(FiniteNonNegative());
  sub->add_flag_callback(
      "--neutral-noise-per-pep-reference", [options] { options->neutral_noise_per_pep = true; },
      "weigh a predicted neutral's per-PEP uncertainty against each PEP's own residual spread in "
      "the PAD-PEP model (the inverse-variance weight), not the single --neutral-noise-sd");
  sub->add_flag_callback(
      "--neutral-noise-correlated-pairs",
      [options] { options->analyzer.measure.neutral_noise_pair_correlation = true; },
      "weigh a left / right PEP pair by the correlation of its predicted neutral's errors, not as "
      "two independent measurements (honest sigmas; lower JAFFE accuracy)");
  sub->add_flag_callback(
      "--neutral-noise-full-covariance",
      [options] { options->analyzer.measure.neutral_noise_full_covariance = true; },
      kNeutralNoiseFullCovarianceHelp);
  sub->add_flag_callback(
      "--mixture-evidence",
      [options] { options->mixture_decision = inverse::MixtureDecision::kEvidence; },
      kMixtureEvidenceHelp);
  sub->add_flag_callback(
      "--lips-from-image", [options] { options->analyzer.measure.lips_from_image = true; },
      kLipsFromImageHelp);
  sub->add_flag_callback(
      "--stranger-blanket-confidence",
      [options] { options->analyzer.measure.carried_uncertainty_replaces_confidence = false; },
      "also weaken every PEP by the stranger neutral's blanket confidence (0.7) on top of its "
      "per-PEP uncertainty (the behaviour before issue 13's eleventh round)");
  sub->add_flag_callback(
      "--no-temporal", [options] { options->temporal = false; },
      "per-frame PAD, no temporal prior");
  sub->add_option("--drift", options->drift_sd_per_sqrt_s,
                  "temporal prior: PAD drift per sqrt(second)")
      ->capture_default_str()
      ->check(FinitePositive());
  AddCategoryFilterFlags(sub, &options->categories, "--prior categories on video");
  sub->add_flag_callback(
      "--no-category-pep-offsets", [options] { options->category_pep_offsets = false; },
      "--prior categories: never use the model's category PEP offsets (default: used where the "
      "PEPs are measured against the person's own neutral, not a stranger's)");
  AddPriorFlag(sub, &options->prior,
               " (categories on video: the category filter, a switching filter over the "
               "categories; per frame with --no-temporal)");
}

std::string PipelineFlagsConflict(const PipelineOptions& options) {
  switch (runtime::ConflictOf(options)) {
    case runtime::PipelineConflict::kNone:
      break;
    case runtime::PipelineConflict::kFullCovarianceWithoutNoise:
      return "--neutral-noise-full-covariance needs --neutral-noise-sd > 0 (it weighs the "
             "stranger neutral's shared error against that noise; 0 ignores the error, so the "
             "option would do nothing)";
    case runtime::PipelineConflict::kEvidenceWithoutCategories:
      return "--mixture-evidence needs --prior categories (it chooses among the category "
             "prior's components; the weak prior has none)";
  }
  return "";
}

void AddCategoryFilterFlags(CLI::App* sub, CategoryFilterOptions* options,
                            const std::string& when) {
  sub->add_option("--category-hold", options->category_hold_s,
                  when + ": the category filter's mean seconds in one category (0: none)")
      ->capture_default_str()
      ->check(FiniteNonNegative());
  sub->add_option("--category-tau", options->pad_time_constant_s,
                  when + ": the category filter's PAD time constant within a category, "
                  "seconds (0: none)")
      ->capture_default_str()
      ->check(FiniteNonNegative());
}

void AddPriorFlag(CLI::App* sub, PriorKind* prior, const std::string& what) {
  sub->add_option_function<std::string>(
         "--prior",
         [prior](const std::string& name) {
           *prior = name == "categories" ? PriorKind::kCategories : PriorKind::kNeutral;
         },
         std::string("PAD prior: neutral (weak, toward neutral") +
             (*prior == PriorKind::kNeutral ? "; default" : "") +
             ") or categories (the model's category prior: one Gaussian per expression "
             "category of its training labels" +
             (*prior == PriorKind::kCategories ? "; default" : "") + ")" + what)
      ->check(CLI::IsMember({"neutral", "categories"}));
}

std::string WithFlagNames(const std::string& message) {
  static const std::pair<const char*, const char*> kFlags[] = {
      {"neutral_images: ", "--neutral: "}, {"stranger_model: ", "--stranger-model: "}};
  std::string out = message;
  for (const auto& [field, flag] : kFlags) {
    for (size_t at = out.find(field); at != std::string::npos; at = out.find(field, at)) {
      // Only at the start of a message part (the start, or after ": ").
      if (at == 0 || (at >= 2 && out.compare(at - 2, 2, ": ") == 0)) {
        out.replace(at, std::string(field).size(), flag);
        at += std::string(flag).size();
      } else {
        at += std::string(field).size();
      }
    }
  }
  return out;
}

}  // namespace padface::app
