#pragma once
// CategoryFilter: the category prior over time. A switching (interacting
// multiple model) filter whose state is which expression category the face is
// in and a continuous PAD per category.
//
// WHAT THIS REPRESENTS
// The model's category prior (PadPepModel::category_prior) is a mixture of K
// Gaussians N(m_k, S_k) with weights w_k (normalised to sum to 1 here). The
// filter's state after a frame is, per category k, its probability mu_k and
// a Gaussian N(x_k, C_k) of PAD given that category. Between frames dt apart
// (CategoryFilterOptions):
//   - the category is kept with probability s = exp(-dt / category_hold_s),
//     else redrawn from the weights w; a redrawn category's PAD starts from
//     its own Gaussian N(m_k, S_k). Predicted probability
//       mu_k^- = s mu_k + (1 - s) w_k;
//   - within a kept category PAD follows an Ornstein-Uhlenbeck process toward
//     m_k with stationary covariance S_k, phi = exp(-dt / pad_time_constant_s):
//       N(m_k + phi (x_k - m_k), phi^2 C_k + (1 - phi^2) S_k);
//   - the predicted prior of category k is the moment-matched Gaussian of
//     those two cases, weighted s mu_k / mu_k^- and (1 - s) w_k / mu_k^-.
// Each frame's PEPs then update every category at once
// (PadEstimator::EstimateMixture on the predicted mixture): the estimate is
// the minimum of the predicted mixture's objective (hard assignment, as the
// per-frame category prior), its covariance the responsibility-weighted
// second moment of all categories' estimates about it (so the sigmas include
// the uncertainty of which category holds), and the sigmas add the model's
// category_prior_misfit_sd. The new probabilities are the Laplace evidence of
// each category's posterior:
//   mu_k  ~  exp(-score_k) |C_k|^1/2
// (score_k = E_k + 1/2 log|P_k^-| - log mu_k^-, PadEstimator's mixture score).
//
// With both time constants 0 (no coupling) every frame's prior is the
// category prior itself, and the estimates equal the per-frame category
// prior's (PadEstimator::Estimate with PriorKind::kCategories; tested). The
// first frame of a stream (or after Reset) is always that.
//
// A frame without usable PEPs (tracking lost, every confidence 0) moves the
// state by the prediction only; the estimate is the predicted mixture's mean
// and second moment (no misfit added). Before any state exists it is the
// estimator's prior toward neutral, as PadFilter's.
//
// THREAD SAFETY: per-stream state; one per stream, not shared between threads.

#include <Eigen/Core>
#include <vector>

#include "padface/core/status.h"
#include "padface/inverse/estimator.h"

namespace padface::inverse {

class CategoryFilter {
 public:
  // Fails when the options are invalid, the estimator's model has no
  // category prior, or the estimator does not compute covariances.
  static Expected<CategoryFilter> Create(const PadEstimator& estimator,
                                         const CategoryFilterOptions& options);

  // One frame at timestamp_s (seconds, any origin; strictly after the
  // previous Update's until Reset: fails otherwise, or when not finite).
  // tracking_ok false: the PEPs are ignored.
  Expected<PadEstimate> Update(double timestamp_s, const PepObservation& obs, bool tracking_ok);

  // Forget the past: the next Update starts from the category prior.
  void Reset();

  // The mixture the next Update at timestamp_s would use as its prior
  // (weights mu_k^-, one Gaussian per category): the category prior itself
  // without a state. Requires timestamp_s after the last Update's when the
  // state is set.
  PadPriorMixture PredictPrior(double timestamp_s) const;

  // Per category (the model's category_prior order): its probability after
  // the last Update (the prior weights before any).
  const std::vector<double>& probabilities() const { return probability_; }
  // The name of the most probable category after the last Update (the
  // model file's label, e.g. "HA"); empty before any.
  const std::string& most_probable() const;
  bool has_state() const { return has_state_; }
  const CategoryFilterOptions& options() const { return options_; }
  // The category PEP offsets on or off from the next Update on
  // (EstimatorOptions::use_category_pep_offsets), the state kept.
  void UseCategoryPepOffsets(bool on);

 private:
  CategoryFilter(const PadEstimator& estimator, const CategoryFilterOptions& options);
  PadEstimator estimator_;
  CategoryFilterOptions options_;
  PadPriorMixture categories_;  // weights normalised to sum to 1
  std::vector<std::string> names_;
  bool has_state_ = false;
  double last_timestamp_s_ = 0.0;
  Pad last_pad_{};
  std::vector<double> probability_;
  std::vector<PadPrior> state_;  // N(x_k, C_k) per category
};

}  // namespace padface::inverse
