#include "padface/inverse/evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "padface/core/emotion_words.h"
#include "padface/inverse/pad_labels.h"
#include "padface/inverse/protocol.h"

namespace padface::inverse {
PadPrior LabelGaussianPrior(const std::vector<PadPepSample>& samples) {
  PADFACE_CHECK(samples.size() >= 2, "a label prior needs at least 2 samples");
  // One category holding every sample: CategoryPriorOf's mean and covariance.
  std::vector<PadPepSample> one = samples;
  for (PadPepSample& s : one) s.label = "all";
  return MixtureOf(CategoryPriorOf(one)).components.front();
}

PadPriorMixture LabelMixturePrior(const std::vector<PadPepSample>& samples) {
  PADFACE_CHECK(!samples.empty(), "a label mixture prior needs samples");
  PadPriorMixture mixture = MixtureOf(CategoryPriorOf(samples));
  PADFACE_CHECK(!mixture.components.empty(), "a label mixture prior needs labelled samples");
  return mixture;
}

PadEstimate EstimateWithPrior(const PadEstimator& estimator, const PepObservation& obs,
                              EvaluationPrior prior, const std::vector<PadPepSample>& train) {
  switch (prior) {
    case EvaluationPrior::kNeutral:
      break;
    case EvaluationPrior::kLabelGaussian:
      return estimator.Estimate(obs, LabelGaussianPrior(train), nullptr);
    case EvaluationPrior::kLabelMixture:
      // The shipped path: the model's category prior (CategoryPriorOf the
      // training samples) and its misfit, when the estimator has it.
      if (estimator.options().prior == PriorKind::kCategories) return estimator.Estimate(obs, nullptr);
      return estimator.Estimate(obs, LabelMixturePrior(train), nullptr);
  }
  return estimator.Estimate(obs, estimator.NeutralPrior(), nullptr);
}

namespace {

// The estimator options for `prior`: the label mixture is the model's
// category prior (TrainWithPaperProtocol puts CategoryPriorOf the training
// samples into the model).
EstimatorOptions OptionsFor(EstimatorOptions o, EvaluationPrior prior) {
  if (prior == EvaluationPrior::kLabelMixture) o.prior = PriorKind::kCategories;
  return o;
}

// TrainWithPaperProtocol with pad_misfit_sd measured under `prior`.
Expected<TrainingResult> Train(const std::vector<PadPepSample>& train, ModelOrder order,
                               double ridge, EvaluationPrior prior,
                               bool category_pep_offsets = false) {
  MisfitInverse inverse;  // the category prior's misfit is the model's own
  if (prior == EvaluationPrior::kLabelGaussian) {
    inverse = [prior](const PadEstimator& e, const PepObservation& obs,
                      const std::vector<PadPepSample>& fold_train) {
      return EstimateWithPrior(e, obs, prior, fold_train);
    };
  }
  return TrainWithPaperProtocol(train, order, {}, ridge, inverse, category_pep_offsets);
}

// The joint read of sample i (SubjectDisjointOptions::joint).
PadEstimate JointEstimate(const PadEstimator& estimator, const SubjectDisjointOptions& options,
                          size_t i) {
  const PadPriorMixture& prior = estimator.CategoryPrior();
  const std::vector<CategoryPriorComponent>& names = estimator.model().category_prior;
  std::vector<PadEstimate> fits;
  std::vector<double> score;
  for (const JointHypotheses& j : options.joint) {
    size_t k = names.size();
    for (size_t c = 0; c < names.size(); ++c) {
      auto canon = CanonicalCategory(names[c].category);
      if (canon && *canon == j.category) k = c;
    }
    if (k == names.size()) continue;
    PadPriorMixture one{{prior.weights[k]}, {prior.components[k]}, {}};
    if (k < prior.pep_offsets.size()) one.pep_offsets = {prior.pep_offsets[k]};
    MixtureEstimate m = estimator.EstimateMixture(j.observations[i], one, nullptr,
                                                  estimator.model().category_prior_misfit_sd);
    score.push_back(m.estimate.cost - options.joint_shape_weight * j.log_posterior[i]);
    fits.push_back(std::move(m.estimate));
  }
  PADFACE_CHECK(!fits.empty(), "joint read: no hypothesis in the category prior");
  size_t best = 0;
  for (size_t h = 1; h < fits.size(); ++h) {
    if (score[h] < score[best]) best = h;
  }
  std::vector<double> r(fits.size());
  double sum = 0;
  for (size_t h = 0; h < fits.size(); ++h) sum += (r[h] = std::exp(score[best] - score[h]));
  PadEstimate out = fits[best];
  if (options.joint_soft) {
    Pad mean{0, 0, 0};
    for (size_t h = 0; h < fits.size(); ++h) {
      for (int d = 0; d < 3; ++d) mean[d] += r[h] / sum * fits[h].pad[d];
    }
    out.pad = mean;
  }
  for (int d = 0; d < 3; ++d) {
    double var = 0;
    for (size_t h = 0; h < fits.size(); ++h) {
      const double dx = fits[h].pad[d] - out.pad[d];
      var += r[h] / sum * (fits[h].sigma[d] * fits[h].sigma[d] + dx * dx);
    }
    out.sigma[d] = std::sqrt(var);
  }
  out.cost = score[best];
  return out;
}

}  // namespace

Expected<RidgeChoice> ChooseQuadraticRidge(const std::vector<PadPepSample>& samples,
                                           const std::vector<PepObservation>& observations,
                                           ModelOrder order, const EstimatorOptions& estimator_options,
                                           EvaluationPrior prior, const std::vector<double>& candidates) {
  if (samples.size() != observations.size()) {
    return Error{"samples and observations differ in number"};
  }
  if (candidates.empty()) return Error{"no ridge candidates"};
  for (double r : candidates) {
    if (!(r >= 0.0)) return Error{"ridge candidates must be >= 0"};
  }
  std::set<std::string> subjects;
  for (const PadPepSample& s : samples) subjects.insert(s.subject);
  if (subjects.size() < 3) return Error{"the nested ridge choice needs at least 3 subjects"};
  RidgeChoice out;
  double best = -std::numeric_limits<double>::infinity();
  for (double ridge : candidates) {
    std::array<std::vector<double>, 3> est, lab;
    for (const std::string& left_out : subjects) {
      std::vector<PadPepSample> train;
      for (const PadPepSample& s : samples) {
        if (s.subject != left_out) train.push_back(s);
      }
      auto trained = Train(train, order, ridge, prior);
      if (!trained) return Error{"leaving out " + left_out + ": " + trained.error().message};
      auto estimator = PadEstimator::Create(trained->model, OptionsFor(estimator_options, prior));
      if (!estimator) return estimator.error();
      for (size_t i = 0; i < samples.size(); ++i) {
        if (samples[i].subject != left_out) continue;
        const PadEstimate e = EstimateWithPrior(*estimator, observations[i], prior, train);
        for (int d = 0; d < 3; ++d) {
          est[d].push_back(e.pad[d]);
          lab[d].push_back(samples[i].pad[d]);
        }
      }
    }
    double score = 0.0;
    for (int d = 0; d < 3; ++d) score += PearsonCorrelation(est[d], lab[d]) / 3.0;
    out.scores.push_back(score);
    if (score > best) {  // NaN never wins
      best = score;
      out.ridge = ridge;
    }
  }
  return out;
}

Expected<SubjectDisjointResult> EvaluateSubjectDisjoint(
    const std::vector<PadPepSample>& samples, const std::vector<PepObservation>& observations,
    ModelOrder order, const EstimatorOptions& estimator_options,
    const SubjectDisjointOptions& options) {
  const std::vector<double>& ridge_candidates = options.ridge_candidates;
  if (samples.size() != observations.size()) {
    return Error{"samples and observations differ in number"};
  }
  if (!(options.test_pep_scale > 0.0) || !std::isfinite(options.test_pep_scale)) {
    return Error{"the test PEP scale must be a finite number > 0"};
  }
  if (options.test_pep_scale != 1.0 && !options.joint.empty()) {
    return Error{"the test PEP scale does not apply to the joint read"};
  }
  if (!options.joint.empty()) {
    if (options.prior != EvaluationPrior::kLabelMixture) {
      return Error{"the joint read needs the category prior"};
    }
    for (const JointHypotheses& j : options.joint) {
      if (j.observations.size() != samples.size() || j.log_posterior.size() != samples.size()) {
        return Error{"joint hypothesis " + j.category + ": not one observation per sample"};
      }
    }
  }
  static const std::array<const char*, 7> kCats = {"ANG", "DIS", "FEAR", "HAP", "NEU", "SAD", "SUR"};
  auto cat_index = [](const std::string& c) {
    return static_cast<int>(std::find(kCats.begin(), kCats.end(), c) - kCats.begin());
  };
  std::set<std::string> subjects;
  for (const PadPepSample& s : samples) subjects.insert(s.subject);
  SubjectDisjointResult out;
  out.estimates.resize(samples.size());
  for (const std::string& held : subjects) {
    std::vector<PadPepSample> train;
    for (const PadPepSample& s : samples) {
      if (s.subject != held) train.push_back(s);
    }
    double ridge = ridge_candidates.size() == 1 ? ridge_candidates[0] : 0.0;
    if (ridge_candidates.size() > 1) {
      std::vector<PepObservation> train_obs;
      for (size_t i = 0; i < samples.size(); ++i) {
        if (samples[i].subject != held) train_obs.push_back(observations[i]);
      }
      auto choice = ChooseQuadraticRidge(train, train_obs, order, estimator_options, options.prior,
                                         ridge_candidates);
      if (!choice) return Error{"holding out " + held + ": " + choice.error().message};
      ridge = choice->ridge;
    }
    out.ridge_by_subject[held] = ridge;
    auto trained = Train(train, order, ridge, options.prior, options.category_pep_offsets);
    if (!trained) return Error{"holding out " + held + ": " + trained.error().message};
    EstimatorOptions eo = OptionsFor(estimator_options, options.prior);
    eo.use_category_pep_offsets = options.category_pep_offsets;
    auto estimator = PadEstimator::Create(trained->model, eo);
    if (!estimator) return estimator.error();
    for (size_t i = 0; i < samples.size(); ++i) {
      if (samples[i].subject != held) continue;
      HeldOutEstimate& h = out.estimates[i];
      h.sample = i;
      if (!options.joint.empty()) {
        h.estimate = JointEstimate(*estimator, options, i);
      } else {
        PepObservation obs = observations[i];
        if (options.test_pep_scale != 1.0) {
          // The expression (the sample's own-neutral PEPs) scaled; what the
          // observation adds to it (a stranger neutral's error) kept.
          const double extra = options.test_pep_scale - 1.0;
          for (int p = 0; p < kPepCount; ++p) {
            double& v = obs.value.values()[p];
            v = std::clamp(v + extra * samples[i].peps.values()[p], -1.0, 1.0);
          }
        }
        // EstimateWithPrior's estimate; under the model's category prior
        // with every component's part.
        std::optional<MixtureEstimate> m;
        if (options.prior == EvaluationPrior::kLabelMixture) m = estimator->EstimateCategories(obs);
        if (m) {
          h.estimate = std::move(m->estimate);
          h.components = std::move(m->components);
          h.winner = m->winner;
          for (const CategoryPriorComponent& c : estimator->model().category_prior) {
            h.component_categories.push_back(c.category);
          }
        } else {
          h.estimate = EstimateWithPrior(*estimator, obs, options.prior, train);
        }
      }
      h.nearest_category = std::string(NearestWords(h.estimate.pad, Vocabulary::kJaffe, 1)[0].word.name);
    }
  }
  int correct = 0;
  std::array<int, 3> in1{}, in2{};
  std::array<std::vector<double>, 3> est, lab;
  for (size_t i = 0; i < samples.size(); ++i) {
    const PadEstimate& e = out.estimates[i].estimate;
    auto intended = CanonicalCategory(samples[i].label);
    if (!intended) return Error{"sample " + samples[i].name + ": " + intended.error().message};
    const int a = cat_index(*intended), b = cat_index(out.estimates[i].nearest_category);
    if (a < 7 && b < 7) out.confusion[a][b]++;
    correct += *intended == out.estimates[i].nearest_category;
    for (int d = 0; d < 3; ++d) {
      est[d].push_back(e.pad[d]);
      lab[d].push_back(samples[i].pad[d]);
      const double z = std::abs(e.pad[d] - samples[i].pad[d]) / e.sigma[d];
      in1[d] += z <= 1.0;
      in2[d] += z <= 2.0;
    }
  }
  const double n = static_cast<double>(samples.size());
  out.category_accuracy = correct / n;
  for (int d = 0; d < 3; ++d) {
    out.correlation[d] = PearsonCorrelation(est[d], lab[d]);
    out.within_1sigma[d] = in1[d] / n;
    out.within_2sigma[d] = in2[d] / n;
  }
  return out;
}

}  // namespace padface::inverse
