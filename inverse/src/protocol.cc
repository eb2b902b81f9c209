#include "padface/inverse/protocol.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>

#include "padface/core/pad_pep_equation.h"
#include "padface/inverse/estimator.h"
#include "padface/synth/forward.h"

namespace padface::inverse {
using synth::PadToPeps;

double MeanIgnoringNan(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v) {
    if (!std::isnan(x)) {
      s += x;
      ++n;
    }
  }
  return n ? s / n : std::numeric_limits<double>::quiet_NaN();
}

Expected<PaperSplit> MakePaperSplit(const std::vector<PadPepSample>& samples,
                                    const SplitOptions& options) {
  PADFACE_CHECK(options.test_per_subject >= 0 && options.folds >= 2, "bad split options");
  // subject -> label -> sample indices (ordered maps: reproducible).
  std::map<std::string, std::map<std::string, std::vector<size_t>>> by_subject;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].subject.empty() || samples[i].label.empty()) {
      return Error{"sample '" + samples[i].name + "' needs a subject and an expression label"};
    }
    by_subject[samples[i].subject][samples[i].label].push_back(i);
  }
  PaperSplit split;
  std::set<size_t> test;
  uint64_t salt = 0;
  for (auto& [subject, labels] : by_subject) {
    if (static_cast<int>(labels.size()) < options.test_per_subject) {
      return Error{"subject " + subject + " has " + std::to_string(labels.size()) +
                   " expressions, fewer than the " + std::to_string(options.test_per_subject) +
                   " different ones the test set needs"};
    }
    std::vector<std::string> names;
    for (const auto& [label, idx] : labels) names.push_back(label);
    std::vector<size_t> order(names.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    SeededShuffle(&order, options.seed * 1000003ull + ++salt);
    std::mt19937_64 pick(options.seed ^ (0x5851F42D4C957F2Dull * salt));
    for (int t = 0; t < options.test_per_subject; ++t) {
      const std::vector<size_t>& idx = labels[names[order[t]]];
      test.insert(idx[pick() % idx.size()]);
    }
  }
  split.test.assign(test.begin(), test.end());
  std::vector<size_t> rest;
  std::vector<std::string> groups;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (!test.count(i)) {
      rest.push_back(i);
      groups.push_back(samples[i].subject);
    }
  }
  auto folds = GroupedKFold(groups, options.folds, options.seed);
  if (!folds) return folds.error();
  for (const auto& f : *folds) {
    std::vector<size_t> mapped;
    for (size_t j : f) mapped.push_back(rest[j]);
    split.folds.push_back(std::move(mapped));
  }
  return split;
}

namespace {

std::vector<PadPepSample> Subset(const std::vector<PadPepSample>& s, const std::vector<size_t>& idx) {
  std::vector<PadPepSample> out;
  for (size_t i : idx) out.push_back(s[i]);
  return out;
}

// Per PEP correlation of measured and predicted (clamped model output), and
// the residuals.
std::array<double, kPepCount> Correlations(const PadPepModel& model,
                                           const std::vector<PadPepSample>& rows,
                                           std::array<std::vector<double>, kPepCount>* residuals) {
  std::array<double, kPepCount> out{};
  for (int p = 0; p < kPepCount; ++p) {
    std::vector<double> measured, predicted;
    for (const PadPepSample& r : rows) {
      measured.push_back(r.peps[PepAt(p)]);
      predicted.push_back(PadToPeps(model, r.pad)[PepAt(p)]);
      if (residuals) (*residuals)[p].push_back(measured.back() - predicted.back());
    }
    out[p] = rows.size() >= 2 ? PearsonCorrelation(measured, predicted)
                              : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

}  // namespace

Expected<ProtocolResult> RunPaperProtocol(const std::vector<PadPepSample>& samples,
                                          const PaperSplit& split, ModelOrder order,
                                          const std::vector<PepId>& peps_for_selection,
                                          double quadratic_ridge) {
  const int k = static_cast<int>(split.folds.size());
  PADFACE_CHECK(k >= 2, "the protocol needs at least 2 folds");
  ProtocolResult result;
  result.order = order;
  std::vector<PadPepModel> models;
  std::vector<std::array<double, kPepCount>> fold_corr;
  std::array<std::vector<double>, kPepCount> residuals;
  for (int f = 0; f < k; ++f) {
    std::vector<size_t> train;
    for (int g = 0; g < k; ++g) {
      if (g != f) train.insert(train.end(), split.folds[g].begin(), split.folds[g].end());
    }
    auto model = FitPadPepModel(Subset(samples, train), order, 1e-6, quadratic_ridge);
    if (!model) return Error{"fold " + std::to_string(f + 1) + ": " + model.error().message};
    fold_corr.push_back(Correlations(*model, Subset(samples, split.folds[f]), &residuals));
    models.push_back(*model);
  }
  // Min / max / avg over folds per PEP.
  for (int p = 0; p < kPepCount; ++p) {
    CorrelationStats& s = result.per_pep[p];
    std::vector<double> v;
    for (int f = 0; f < k; ++f) v.push_back(fold_corr[f][p]);
    s.avg = MeanIgnoringNan(v);
    s.min = std::numeric_limits<double>::quiet_NaN();
    s.max = std::numeric_limits<double>::quiet_NaN();
    for (double x : v) {
      if (std::isnan(x)) continue;
      s.valid_folds++;
      s.min = std::isnan(s.min) ? x : std::min(s.min, x);
      s.max = std::isnan(s.max) ? x : std::max(s.max, x);
    }
    double ss = 0;
    for (double r : residuals[p]) ss += r * r;
    result.validation_residual_sd[p] = residuals[p].empty() ? 1.0 : std::sqrt(ss / residuals[p].size());
  }
  // The fold model with the average performance.
  std::vector<double> fold_mean(k);
  for (int f = 0; f < k; ++f) {
    std::vector<double> v;
    for (PepId id : peps_for_selection) v.push_back(fold_corr[f][Index(id)]);
    fold_mean[f] = MeanIgnoringNan(v);
  }
  const double overall = MeanIgnoringNan(fold_mean);
  double best = std::numeric_limits<double>::infinity();
  for (int f = 0; f < k; ++f) {
    const double dist = std::isnan(fold_mean[f]) ? std::numeric_limits<double>::infinity()
                                                 : std::abs(fold_mean[f] - overall);
    if (dist < best) {
      best = dist;
      result.selected_fold = f;
    }
  }
  if (result.selected_fold < 0) result.selected_fold = 0;
  result.selected_model = models[result.selected_fold];
  const auto test_corr = Correlations(result.selected_model, Subset(samples, split.test), nullptr);
  for (int p = 0; p < kPepCount; ++p) result.per_pep[p].test = test_corr[p];
  return result;
}

std::vector<CategoryPriorComponent> CategoryPriorOf(const std::vector<PadPepSample>& samples) {
  std::map<std::string, std::vector<size_t>> by_label;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].label.empty()) return {};
    by_label[samples[i].label].push_back(i);
  }
  std::vector<CategoryPriorComponent> out;
  for (const auto& [label, idx] : by_label) {
    CategoryPriorComponent c;
    c.category = label;
    c.weight = static_cast<double>(idx.size()) / samples.size();
    for (size_t i : idx) {
      for (int d = 0; d < 3; ++d) c.mean[d] += samples[i].pad[d];
    }
    // Divided once and clamped: labels all at +-1 must give a mean at +-1
    // exactly (the model file requires the box).
    for (int d = 0; d < 3; ++d) c.mean[d] = std::clamp(c.mean[d] / idx.size(), -1.0, 1.0);
    for (size_t i : idx) {
      for (int r = 0; r < 3; ++r) {
        for (int q = 0; q < 3; ++q) {
          c.covariance[3 * r + q] += (samples[i].pad[r] - c.mean[r]) * (samples[i].pad[q] - c.mean[q]) /
                                     std::max<double>(1.0, idx.size() - 1.0);
        }
      }
    }
    for (int r = 0; r < 3; ++r) c.covariance[4 * r] += 1e-4;
    out.push_back(c);
  }
  return out;
}

namespace {

// The offset o with mean clamp(f_j + o) = mean y_j (the clamp to [-1, 1] as
// the inverse predicts a PEP under a component): mean(y - f) when no
// f_j + o leaves the range (exact), else found by bisection (the mean is
// non-decreasing in o); +-2 bounds it (a PEP and f at the clamp differ by
// at most 2).
double ClampedMeanOffset(const std::vector<double>& f, const std::vector<double>& y) {
  const double n = static_cast<double>(f.size());
  double target = 0.0, o = 0.0;
  for (size_t j = 0; j < f.size(); ++j) {
    target += y[j];
    o += y[j] - f[j];
  }
  target /= n;
  o /= n;
  auto mean_at = [&](double off) {
    double m = 0.0;
    for (double v : f) m += std::clamp(v + off, -1.0, 1.0) / n;
    return m;
  };
  if (std::all_of(f.begin(), f.end(), [&](double v) { return std::abs(v + o) <= 1.0; })) return o;
  double lo = -2.0, hi = 2.0;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (mean_at(mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

void SetCategoryPepOffsets(const std::vector<PadPepSample>& samples, PadPepModel* model) {
  for (CategoryPriorComponent& c : model->category_prior) {
    c.pep_offset.fill(0.0);
    for (int i = 0; i < kPepCount; ++i) {
      std::vector<double> f, y;
      for (const PadPepSample& s : samples) {
        if (s.label != c.category) continue;
        f.push_back(Eq3<double>(model->by_pep[i], s.pad));
        y.push_back(s.peps.values()[i]);
      }
      if (!f.empty()) c.pep_offset[i] = ClampedMeanOffset(f, y);
    }
  }
}

Expected<TrainingResult> TrainWithPaperProtocol(const std::vector<PadPepSample>& samples,
                                                ModelOrder order, const SplitOptions& split_options,
                                                double quadratic_ridge,
                                                const MisfitInverse& misfit_inverse,
                                                bool category_pep_offsets) {
  TrainingResult out;
  auto split = MakePaperSplit(samples, split_options);
  if (!split) return split.error();
  out.split = *split;
  const ModelOrder other = order == ModelOrder::kLinear ? ModelOrder::kQuadratic : ModelOrder::kLinear;
  auto main_result = RunPaperProtocol(samples, out.split, order, PaperPeps(), quadratic_ridge);
  if (!main_result) return main_result.error();
  auto other_result = RunPaperProtocol(samples, out.split, other, PaperPeps(), quadratic_ridge);
  if (!other_result) return other_result.error();
  out.main = *main_result;
  out.other_order = *other_result;
  auto model = FitPadPepModel(samples, order, 1e-3, quadratic_ridge);
  if (!model) return model.error();
  for (int p = 0; p < kPepCount; ++p) {
    model->by_pep[p].residual_sd = std::max(1e-3, out.main.validation_residual_sd[p]);
  }
  model->category_prior = CategoryPriorOf(samples);
  if (category_pep_offsets) SetCategoryPepOffsets(samples, &*model);
  const bool categories = !model->category_prior.empty();
  // Model misfit in PAD: invert each validation fold with the model of the
  // other folds (weights from validation) and keep, per dimension, the error
  // variance the fit covariance does not explain; the same under the
  // category prior of the other folds' labels.
  std::array<double, 3> err2{}, fit2{}, err2c{}, fit2c{};
  size_t n = 0;
  const int k = static_cast<int>(out.split.folds.size());
  for (int f = 0; f < k; ++f) {
    std::vector<PadPepSample> train;
    for (int g = 0; g < k; ++g) {
      if (g == f) continue;
      for (size_t i : out.split.folds[g]) train.push_back(samples[i]);
    }
    auto fold_model = FitPadPepModel(train, order, 1e-3, quadratic_ridge);
    if (!fold_model) return fold_model.error();
    for (int p = 0; p < kPepCount; ++p) fold_model->by_pep[p].residual_sd = model->by_pep[p].residual_sd;
    auto estimator = PadEstimator::Create(*fold_model, {});
    if (!estimator) return estimator.error();
    fold_model->category_prior = CategoryPriorOf(train);
    EstimatorOptions per_category;
    per_category.prior = PriorKind::kCategories;
    // Without the PEP offsets (EstimatorOptions::use_category_pep_offsets
    // off): the misfit of the category prior as the stranger path uses it,
    // so that a model with offsets reads stranger-measured PEPs exactly as
    // one without (the sigmas too); with the offsets it is conservative.
    auto category_estimator =
        categories ? PadEstimator::Create(*fold_model, per_category) : estimator;
    if (!category_estimator) return category_estimator.error();
    for (size_t i : out.split.folds[f]) {
      PepObservation obs;
      obs.value = samples[i].peps;
      for (double& c : obs.confidence.values()) c = 1.0;
      const PadEstimate e = misfit_inverse ? misfit_inverse(*estimator, obs, train)
                                           : estimator->Estimate(obs);
      const PadEstimate ec = categories ? category_estimator->Estimate(obs) : e;
      for (int d = 0; d < 3; ++d) {
        const double err = e.pad[d] - samples[i].pad[d];
        err2[d] += err * err;
        fit2[d] += e.sigma[d] * e.sigma[d];
        const double errc = ec.pad[d] - samples[i].pad[d];
        err2c[d] += errc * errc;
        fit2c[d] += ec.sigma[d] * ec.sigma[d];
      }
      ++n;
    }
  }
  for (int d = 0; d < 3; ++d) {
    model->pad_misfit_sd[d] = n ? std::sqrt(std::max(0.0, (err2[d] - fit2[d]) / n)) : 0.0;
    model->category_prior_misfit_sd[d] =
        n && categories ? std::sqrt(std::max(0.0, (err2c[d] - fit2c[d]) / n)) : 0.0;
  }
  out.model = *model;
  return out;
}

}  // namespace padface::inverse
