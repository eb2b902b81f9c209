#include "padface/inverse/category_filter.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <fmt/core.h>

namespace padface::inverse {
namespace {

Eigen::Vector3d Vec(const Pad& p) { return Eigen::Vector3d(p.p, p.a, p.d); }
Pad PadOf(const Eigen::Vector3d& v) { return Pad{v(0), v(1), v(2)}; }

// exp(-dt / tau), 0 for tau == 0 (no coupling).
double Persistence(double dt, double tau) { return tau > 0.0 ? std::exp(-dt / tau) : 0.0; }

}  // namespace

Status CategoryFilterOptions::Validate() const {
  auto bad = [](const std::string& field, double v) {
    return Status(Error{"category filter options: " + field + ": must be >= 0 and finite, got " +
                        fmt::format("{:g}", v)});
  };
  if (!(category_hold_s >= 0.0) || !std::isfinite(category_hold_s)) {
    return bad("category_hold_s", category_hold_s);
  }
  if (!(pad_time_constant_s >= 0.0) || !std::isfinite(pad_time_constant_s)) {
    return bad("pad_time_constant_s", pad_time_constant_s);
  }
  return Status::Ok();
}

CategoryFilter::CategoryFilter(const PadEstimator& estimator, const CategoryFilterOptions& options)
    : estimator_(estimator), options_(options), categories_(estimator.CategoryPrior()) {
  double total = 0.0;
  for (double w : categories_.weights) total += w;
  for (double& w : categories_.weights) w /= total;
  for (const CategoryPriorComponent& c : estimator.model().category_prior) {
    names_.push_back(c.category);
  }
  Reset();
}

Expected<CategoryFilter> CategoryFilter::Create(const PadEstimator& estimator,
                                                const CategoryFilterOptions& options) {
  if (Status s = options.Validate(); !s) return s.error();
  if (estimator.CategoryPrior().components.empty()) {
    return Error{"category filter: the PAD-PEP model has no category prior (\"category_prior\", "
                 "written by 'padface train' from labelled data)"};
  }
  if (!estimator.options().compute_covariance) {
    return Error{"category filter: needs an estimator with compute_covariance"};
  }
  return CategoryFilter(estimator, options);
}

void CategoryFilter::UseCategoryPepOffsets(bool on) {
  estimator_.UseCategoryPepOffsets(on);
  categories_.pep_offsets = estimator_.CategoryPrior().pep_offsets;
}

void CategoryFilter::Reset() {
  has_state_ = false;
  last_timestamp_s_ = 0.0;
  last_pad_ = Pad{};
  probability_ = categories_.weights;
  state_ = categories_.components;
}

const std::string& CategoryFilter::most_probable() const {
  static const std::string kNone;
  if (!has_state_) return kNone;
  const size_t k = static_cast<size_t>(
      std::max_element(probability_.begin(), probability_.end()) - probability_.begin());
  return names_[k];
}

PadPriorMixture CategoryFilter::PredictPrior(double timestamp_s) const {
  if (!has_state_) return categories_;
  const double dt = timestamp_s - last_timestamp_s_;
  PADFACE_CHECK(dt > 0.0, "PredictPrior needs a timestamp after the last Update's");
  const double s = Persistence(dt, options_.category_hold_s);
  const double phi = Persistence(dt, options_.pad_time_constant_s);
  PadPriorMixture out;
  const size_t n = categories_.components.size();
  for (size_t k = 0; k < n; ++k) {
    const PadPrior& cat = categories_.components[k];
    const double w = categories_.weights[k];
    const double kept = s * probability_[k];
    const double mu = kept + (1.0 - s) * w;  // > 0: w > 0 and s < 1 for dt > 0
    // Kept: the OU step from N(x_k, C_k); redrawn: the category's Gaussian.
    const Eigen::Vector3d m = Vec(cat.mean);
    const Eigen::Vector3d kept_mean = m + phi * (Vec(state_[k].mean) - m);
    const Eigen::Matrix3d kept_cov =
        phi * phi * state_[k].covariance + (1.0 - phi * phi) * cat.covariance;
    const double a = kept / mu, b = 1.0 - a;
    const Eigen::Vector3d mean = a * kept_mean + b * m;
    const Eigen::Vector3d dk = kept_mean - mean, dm = m - mean;
    PadPrior p;
    p.mean = PadOf(mean);
    p.covariance = a * (kept_cov + dk * dk.transpose()) + b * (cat.covariance + dm * dm.transpose());
    p.covariance = 0.5 * (p.covariance + p.covariance.transpose());
    out.weights.push_back(mu);
    out.components.push_back(p);
  }
  out.pep_offsets = categories_.pep_offsets;
  return out;
}

Expected<PadEstimate> CategoryFilter::Update(double timestamp_s, const PepObservation& obs,
                                             bool tracking_ok) {
  if (!std::isfinite(timestamp_s)) return Error{"timestamp is not finite"};
  if (has_state_ && !(timestamp_s > last_timestamp_s_)) {
    return Error{"timestamp " + fmt::format("{:g}", timestamp_s) + " s is not after the previous one (" +
                 fmt::format("{:g}", last_timestamp_s_) + " s); call Reset() to start a new stream"};
  }
  const double min_c = estimator_.options().min_confidence;
  bool any_pep = false;
  if (tracking_ok) {
    for (int i = 0; i < kPepCount; ++i) {
      const double c = obs.confidence[PepAt(i)];
      any_pep = any_pep || (c >= min_c && c > 0.0);
    }
  }
  const bool had_state = has_state_;
  PadEstimate est;
  if (!any_pep && !has_state_) {
    est = estimator_.Estimate(PepObservation{}, estimator_.NeutralPrior(), nullptr);
  } else if (!any_pep) {
    // The prediction alone: the predicted mixture's moments.
    const PadPriorMixture pred = PredictPrior(timestamp_s);
    double total = 0.0;
    for (double w : pred.weights) total += w;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < pred.components.size(); ++k) {
      mean += pred.weights[k] / total * Vec(pred.components[k].mean);
    }
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (size_t k = 0; k < pred.components.size(); ++k) {
      const Eigen::Vector3d d = Vec(pred.components[k].mean) - mean;
      cov += pred.weights[k] / total * (pred.components[k].covariance + d * d.transpose());
      probability_[k] = pred.weights[k] / total;
      state_[k] = pred.components[k];
    }
    est.pad = PadOf(mean.cwiseMax(-1.0).cwiseMin(1.0));
    est.covariance = cov;
    est.sigma = Pad{std::sqrt(cov(0, 0)), std::sqrt(cov(1, 1)), std::sqrt(cov(2, 2))};
    est.solver.covariance_ok = true;
    est.solver.message = "no PEP: the prediction";
    const WordMatch w = NearestWords(est.pad, estimator_.options().vocabulary, 1).front();
    est.nearest_word = w.word.name;
    est.nearest_distance = w.distance;
  } else {
    const PadPriorMixture pred = PredictPrior(timestamp_s);
    const MixtureEstimate me =
        estimator_.EstimateMixture(obs, pred, has_state_ ? &last_pad_ : nullptr,
                                   estimator_.model().category_prior_misfit_sd);
    est = me.estimate;
    // New probabilities: the Laplace evidence of each category.
    std::vector<double> log_evidence(me.components.size());
    double top = -std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < me.components.size(); ++k) {
      const MixtureComponentEstimate& c = me.components[k];
      const Eigen::Matrix3d& cov = c.covariance_ok ? c.covariance : pred.components[k].covariance;
      const double det = cov.determinant();
      log_evidence[k] = -c.score + (det > 0.0 ? 0.5 * std::log(det) : 0.0);
      if (!std::isfinite(log_evidence[k])) log_evidence[k] = -std::numeric_limits<double>::infinity();
      top = std::max(top, log_evidence[k]);
    }
    double total = 0.0;
    for (size_t k = 0; k < me.components.size(); ++k) {
      probability_[k] = std::exp(log_evidence[k] - top);
      total += probability_[k];
    }
    for (size_t k = 0; k < me.components.size(); ++k) {
      probability_[k] /= total;
      const MixtureComponentEstimate& c = me.components[k];
      state_[k].mean = c.pad;
      state_[k].covariance = c.covariance_ok ? c.covariance : pred.components[k].covariance;
    }
    has_state_ = true;
  }
  est.timestamp_s = timestamp_s;
  est.tracking_ok = tracking_ok;
  est.temporal_prior = had_state;
  if (has_state_) {
    last_timestamp_s_ = timestamp_s;
    last_pad_ = est.pad;
  }
  return est;
}

}  // namespace padface::inverse
