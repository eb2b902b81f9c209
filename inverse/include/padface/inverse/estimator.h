#pragma once
// The inverse: PAD from observed PEPs, per frame and over time.
//
// WHAT THIS REPRESENTS
// PadEstimator finds, for one PepObservation, the PAD x in [-1, 1]^3 that
// minimises (a MAP estimate under a Gaussian prior)
//   E(x) = sum_i 1/2 c_i rho(z_i(x)^2) + 1/2 (x - m)^T Sigma0^-1 (x - m)
// where, for every PEP i with confidence c_i >= min_confidence,
//   z_i(x) = (clamp(f_i(x), -1, 1) - y_i) / sigma_i,  f_i = Eq. 3 of the paper,
//   sigma_i = the model's residual_sd of PEP i (its spread on validation data),
//   rho     = the robust loss (Cauchy by default, scale in units of sigma_i),
// and N(m, Sigma0) is the prior: the weak prior toward neutral (per frame), or
// the previous frame's posterior carried forward in time (PadFilter).
//
// The forward model clamps PEPs to [-1, 1] (PadToPeps), and so does the
// inverse: it fits the clamped model, y_i = clamp(f_i(x)) + noise. An
// observation at the clamp (y_i = +1) is met by every x whose model value
// reaches +1 or beyond (a one-sided residual); where the model is beyond the
// clamp, that PEP says nothing about x (zero derivative, no information in
// the covariance). Noise-free data from PadToPeps is explained exactly by the
// true PAD. (An unclamped model with one-sided residuals only for y at +-1
// was tried first: noisy PEPs of a saturated face, y = 1 - |noise|, then
// dragged the estimate, and only 64.8% / 92.3% of true PADs fell inside the
// 1-/2-sigma intervals, against 68.6% / 95.3% now; inverse_estimator_test.)
//
// Global minimum: E can have several local minima (the model is quadratic, the
// robust loss redescends). Each frame evaluates E on a coarse grid over the
// box and runs screening descents from the distinct starts in this order:
// the warm start (previous frame), a closed-form start (weighted linear
// least squares in the lifted unknowns [P^2, A^2, D^2, P, A, D]), the local
// minima of the grid from the lowest, the prior's mean; a start next to a
// minimum already found is skipped, and a descent stops as soon as it
// reaches one (within start_merge_distance, E not below that minimum's).
// A screening descent is a projected Newton method on FrameObjective
// (residuals.h: E with its exact gradient and Hessian, which need no
// logarithm): the Newton step damped until the Hessian is positive definite,
// at most 0.2 PAD units long, an Armijo line search along it projected onto
// the box, coordinates at a bound with the gradient pointing out held. The
// lowest minimum is then polished by Levenberg-Marquardt (ceres::TinySolver
// on FrameResiduals, the robust loss folded into the residuals: same E, no
// allocation), the box kept by an active set: a coordinate that leaves it is
// held at its bound while the others descend, and released when E's gradient
// points back into the box. (TinySolver for the screening too, as before:
// 2x to 3x slower per frame for the same minima, since every iteration takes
// a logarithm per PEP. ceres::Solve with parameter bounds was tried: ~100 us
// per solve on this problem, and it hit its iteration limit on minima at a
// bound; the Ceres problem of PepResidual + scaled Cauchy/Huber loss +
// GaussianPadPrior + bounds is still built for ceres::Covariance, and tested
// to have the same E.)
//
// Uncertainty: the 3x3 covariance is the inverse Gauss-Newton Hessian at the
// solution, H = sum_i c_i rho'(z_i^2) grad z_i grad z_i^T + Sigma0^-1, which
// is what ceres::Covariance computes for the Ceres problem (selectable, and
// tested equal: CovarianceMethod::kCeres). With no usable PEP (all
// confidences 0, or tracking lost) the estimate is the prior's mean and its
// sigmas are the prior's width (neutral_sd per frame): never a confident
// number. The covariance ignores the box bounds (a PAD on a bound gets the
// sigma of its curvature there).
//
// Correlated noise (issue 13, seventeenth round): an observation that
// carries PepObservation::correlated_noise (peps.h; the stranger neutral's
// error, shared across PEPs, PepMeasureOptions::neutral_noise_full_covariance)
// is weighed by generalised least squares: with the normalised residuals
// z = (f(x) - y) / sigma of the PEPs that share the error and their noise
// covariance C (1 / c_i on the diagonal, peps.h), E's PEP part is
//   sum_k 1/2 c~_k rho(e_k^2),  e = diag(L) L^-1 z,  C = L L^T,  c~_k = 1 / L_kk^2,
// for a Gaussian loss exactly 1/2 z^T C^-1 z: e_k is PEP k's residual less
// what the earlier PEPs' residuals (PepId order) predict of it, its
// conditional variance 1 / c~_k. A pair of PEPs that share all their error
// (correlation 1, share -> 1) then counts as one measurement, not two, and
// with the correlation the identity E is the independent one exactly. Each
// e_k is a linear combination of Eq. 3's quadratics, so a PEP of the same
// form: the solver (grid, starts, descents, covariance) runs unchanged on
// these virtual PEPs (estimator.cc, Whitening). Their combinations are not
// clamped (scaled never to reach the clamp in the box), so a PEP observed
// at the clamp is left out of them, weighed alone as before; residual_rms
// and outlier_peps then count the innovations.
//
// THREAD SAFETY: PadEstimator is immutable after Create; Estimate is const and
// may be called from several threads. PadFilter holds per-stream state: one
// per stream, not shared between threads.

#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "padface/core/emotion_words.h"
#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"
#include "padface/core/status.h"

namespace padface::inverse {

enum class RobustLoss { kNone = 0, kHuber = 1, kCauchy = 2 };

// The prior of per-frame estimates (Estimate(obs, warm_start), PadFilter
// without the temporal prior).
enum class PriorKind {
  kNeutral,     // the weak prior toward neutral, N(neutral, neutral_sd^2 I)
  kCategories,  // the model's category prior (PadPepModel::category_prior):
                // one Gaussian per expression category of the training labels,
                // as a mixture (Estimate(obs, PadPriorMixture, ...)); with no
                // PEP observed, the prior toward neutral
};

// How a mixture prior's component is chosen (Estimate(obs, PadPriorMixture,
// ...), the category prior and the category filter's estimate).
enum class MixtureDecision {
  // The joint MAP over (PAD, component): the lowest E_k(x_k) - log w_k +
  // 1/2 log|Sigma_k| (the default; its 1/2 log|Sigma_k| favours a narrow
  // component however little the PEPs say).
  kJointMap,
  // The component of highest marginal likelihood of the PEPs, PAD
  // integrated out under it (Laplace): the lowest
  //   E_k(x_k) - log w_k + 1/2 log|Sigma_k| - 1/2 log|C_k|,
  // C_k the component's posterior (fit) covariance at x_k, i.e.
  // -log w_k + min_x [PEP part + Mahalanobis part] + 1/2 log|I + Sigma_k H_k|
  // up to a constant (H_k the PEPs' information): a component's width costs
  // only as far as the PEPs resolve PAD inside it (issue 13, eighteenth
  // round). The estimate is that component's minimum; its responsibilities
  // (the reported covariance) are the same evidences. Needs compute_covariance.
  kEvidence,
};

enum class CovarianceMethod {
  kGaussNewton,  // the 3x3 Gauss-Newton Hessian inverted in Eigen (fast)
  kCeres,        // ceres::Covariance (DENSE_SVD) on the bounded Ceres problem
};

struct EstimatorOptions {
  // Robust loss on each PEP's normalised residual z_i (units of residual_sd).
  RobustLoss loss = RobustLoss::kCauchy;
  // Scale of the robust loss, in units of residual_sd. > 0.
  double loss_scale = 3.0;
  // Prior of per-frame estimates. kCategories needs a model with a
  // category prior (Create fails otherwise) and is per frame only (PadFilter
  // refuses it with the temporal prior).
  PriorKind prior = PriorKind::kNeutral;
  // Mean of the weak prior toward neutral. In [-1, 1]^3.
  Pad neutral{0.0, 0.0, 0.0};
  // Width (standard deviation per dimension) of the prior toward neutral; the
  // sigma reported when no PEP is observed. > 0. (0.6 ~ the spread of a
  // uniform distribution over [-1, 1], 0.577.)
  double neutral_sd = 0.6;
  // PEPs whose confidence is below this are missing. In [0, 1].
  double min_confidence = 1e-6;
  // Multi-start: points per axis of the screening grid over [-1, 1]^3. In [2, 41].
  int grid_points_per_axis = 7;
  // Multi-start: at most this many local descents per frame. >= 1.
  int max_local_solves = 6;
  // Starts closer than this (Euclidean, PAD units) are merged. >= 0.
  double start_merge_distance = 0.05;
  // Iterations per local descent (screening Newton, and the Levenberg-Marquardt
  // polish). >= 1.
  int max_iterations = 50;
  // Compute the 3x3 covariance (needed by PadFilter's temporal prior).
  bool compute_covariance = true;
  // How (same result; kCeres builds the Ceres problem: ~+25 us per frame).
  CovarianceMethod covariance_method = CovarianceMethod::kGaussNewton;
  // A PEP whose |z_i| at the solution exceeds this counts as an outlier in
  // PadEstimate::outlier_peps (reporting only). > 0.
  double outlier_z = 4.0;
  // Vocabulary of PadEstimate::nearest_word.
  Vocabulary vocabulary = Vocabulary::kPaper;
  // The category prior's PEP offsets (CategoryPriorComponent::pep_offset,
  // learned from PEPs measured against each person's own neutral): used by
  // the category prior (CategoryPrior(), the category filter) only when on.
  // Off by default: measured against a stranger neutral they cost (README
  // "Unseen faces", eighth round); the frame pipeline turns them on where
  // the neutral is the person's own (PipelineOptions::category_pep_offsets).
  bool use_category_pep_offsets = false;
  // How a mixture prior's component is chosen (MixtureDecision).
  MixtureDecision mixture_decision = MixtureDecision::kJointMap;

  // Ok, or an error naming the first invalid field.
  Status Validate() const;
};

// Solver statistics of one Estimate. The defaults say "not run".
struct EstimateSolverSummary {
  int starts_considered = 0;   // distinct starts after merging
  int local_solves = 0;        // descents run (each with its active-set rounds)
  int iterations = 0;          // of all descents together (screening Newton + TinySolver polish)
  int at_bounds = 0;           // coordinates of the answer on the box's bounds
  bool converged = false;      // the winning descent stopped on a tolerance
  bool covariance_ok = false;  // the covariance was computed (Hessian positive definite)
  std::string message = "not run";
};

// The estimate of one frame. The defaults say "not run".
struct PadEstimate {
  double timestamp_s = std::numeric_limits<double>::quiet_NaN();  // PadFilter only
  Pad pad{};                                                      // MAP estimate, in [-1, 1]^3
  Eigen::Matrix3d covariance =
      Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());  // rows/cols P, A, D
  Pad sigma{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
            std::numeric_limits<double>::quiet_NaN()};  // sqrt(diag(covariance))
  // Confidence-weighted RMS of z_i over the observed PEPs at the solution
  // (1 ~ fits as well as the model's validation data); NaN when none observed.
  double residual_rms = std::numeric_limits<double>::quiet_NaN();
  double cost = std::numeric_limits<double>::quiet_NaN();  // E(x) at the solution
  int observed_peps = 0;  // PEPs used (confidence >= min_confidence)
  int outlier_peps = 0;   // observed PEPs with |z_i| > outlier_z
  bool tracking_ok = false;
  bool temporal_prior = false;    // the prior came from the previous frame
  std::string_view nearest_word;  // in options.vocabulary; static storage
  double nearest_distance = std::numeric_limits<double>::quiet_NaN();
  EstimateSolverSummary solver;
};

// A Gaussian prior N(mean, covariance) on PAD. covariance: symmetric positive
// definite 3x3.
struct PadPrior {
  Pad mean{};
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
};

// A mixture of Gaussian priors, sum_k w_k N(mean_k, covariance_k), e.g. one
// component per expression category of the training labels (posed PADs
// cluster at the categories). weights > 0 (need not sum to 1), one per
// component, at least one component.
struct PadPriorMixture {
  std::vector<double> weights;
  std::vector<PadPrior> components;
  // Optional (empty, or one per component): under component k the PEPs are
  // explained as clamp(f(x) + pep_offsets[k]) (CategoryPriorComponent::pep_offset).
  std::vector<std::array<double, kPepCount>> pep_offsets;
};

// One component of a mixture estimate (PadEstimator::EstimateMixture).
struct MixtureComponentEstimate {
  // The component's minimum: its full solve (multi-start, polish), or, when
  // it was not solved in full, the end of one screening descent from its mean.
  Pad pad{};
  // The fit covariance there (no misfit added): the full solve's, else the
  // inverse of E_k's exact Hessian at the descent's end. Valid when
  // covariance_ok.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  bool covariance_ok = false;
  bool solved_in_full = false;
  // E_k(pad) - log w_k + 1/2 log|Sigma_k|: the mixture objective there.
  double score = std::numeric_limits<double>::quiet_NaN();
  // score - 1/2 log|covariance|: -log of the component's Laplace marginal
  // likelihood of the PEPs up to a constant common to all components
  // (MixtureDecision::kEvidence); NaN without a covariance.
  double evidence = std::numeric_limits<double>::quiet_NaN();
};

// A mixture estimate with every component's part.
struct MixtureEstimate {
  PadEstimate estimate;  // what Estimate(obs, mixture, ...) returns
  std::vector<MixtureComponentEstimate> components;  // in the mixture's order
  size_t winner = 0;  // the component whose minimum is the estimate
};

// A model file's category prior as a mixture: weight w_k, N(mean_k,
// covariance_k) per component, in the same order (not validated here).
PadPriorMixture MixtureOf(const std::vector<CategoryPriorComponent>& components);

class PadEstimator {
 public:
  // Fails when the options are invalid or a model field is unusable
  // (non-finite coefficient, residual_sd <= 0).
  static Expected<PadEstimator> Create(const PadPepModel& model, const EstimatorOptions& options);

  // The per-frame estimate under options().prior (the prior toward neutral by
  // default). With kCategories the reported sigmas add the model's
  // category_prior_misfit_sd instead of pad_misfit_sd.
  // Requires every confidence in [0, 1] and every value with a confidence
  // >= min_confidence finite (checked: PADFACE_CHECK; parsers validate input).
  // warm_start: an extra start (e.g. the previous frame's PAD); may be null.
  PadEstimate Estimate(const PepObservation& obs, const Pad* warm_start = nullptr) const;

  // Estimate(obs, warm_start)'s read where it is the category prior's, with
  // every component's part (EstimateMixture on the model's category prior
  // and its category_prior_misfit_sd): when options().prior is kCategories
  // and a PEP is usable; else nothing (Estimate then uses the prior toward
  // neutral).
  std::optional<MixtureEstimate> EstimateCategories(const PepObservation& obs,
                                                    const Pad* warm_start = nullptr) const;

  // The estimate under any Gaussian prior. Requires prior.covariance SPD
  // (checked).
  PadEstimate Estimate(const PepObservation& obs, const PadPrior& prior,
                       const Pad* warm_start) const;

  // The estimate under a mixture prior, with the mixture's density replaced
  // by its largest weighted component (hard assignment):
  //   E(x) = sum_i 1/2 c_i rho(z_i^2)
  //          + min_k [1/2 (x - m_k)^T Sigma_k^-1 (x - m_k) - log w_k + 1/2 log|Sigma_k|],
  // which is -log of the mixture density up to at most log K. Minimised as
  // the lowest of the components' own estimates (each its own global
  // search); only the components that one screening descent from their mean
  // brings within 1 (E units) of the best are solved in full (tested to give
  // the exhaustive answer). The result (PAD, solver summary) is the winning
  // component's; the covariance (and the sigmas from it) is the
  // responsibility-weighted second moment of every component's estimate
  // about the answer (which component explains the frame is uncertain too);
  // cost is E above. With pep_offsets, component k's E_k is E with Eq. 3's
  // constants d_i + pep_offsets[k][i]: the component predicts each PEP as
  // clamp(f(x) + offset), in the PEPs' range as a measurement is. With
  // options().mixture_decision kEvidence the winner (and the
  // responsibilities) are by each component's Laplace marginal likelihood
  // instead (MixtureDecision; the screening's margin on the same score).
  // Requires a valid mixture (checked: sizes, weights > 0, SPD covariances).
  PadEstimate Estimate(const PepObservation& obs, const PadPriorMixture& prior,
                       const Pad* warm_start) const;

  // The same as Estimate(obs, prior, warm_start), with every component's
  // minimum, covariance and score (for filters that carry the components in
  // time, e.g. CategoryFilter), and misfit_sd (per dimension, >= 0) added to
  // the reported sigmas.
  MixtureEstimate EstimateMixture(const PepObservation& obs, const PadPriorMixture& prior,
                                  const Pad* warm_start,
                                  const std::array<double, 3>& misfit_sd) const;

  // E(x) of the class comment for `obs` under `prior` at any x (not only in
  // the box): what Estimate minimises. For tests and diagnostics.
  double Objective(const PepObservation& obs, const PadPrior& prior, const Pad& x) const;

  PadPrior NeutralPrior() const;
  // The model's category prior as a mixture (empty without one); its
  // pep_offsets only with options().use_category_pep_offsets.
  const PadPriorMixture& CategoryPrior() const { return categories_; }
  // Turns the category PEP offsets on or off (options().use_category_pep_offsets).
  void UseCategoryPepOffsets(bool on);
  const EstimatorOptions& options() const { return options_; }
  const PadPepModel& model() const { return model_; }

 private:
  PadEstimator(const PadPepModel& model, const EstimatorOptions& options)
      : model_(model), options_(options) {}
  // Estimate under `prior`, reporting sigmas with `misfit` added; with
  // `shifted`, that model (a component's, its PEP offsets in Eq. 3's
  // constants) instead of model().
  PadEstimate Solve(const PepObservation& obs, const PadPrior& prior, const Pad* warm_start,
                    const std::array<double, 3>& misfit,
                    const PadPepModel* shifted = nullptr) const;
  PadEstimate SolveMixture(const PepObservation& obs, const PadPriorMixture& prior,
                           const Pad* warm_start, const std::array<double, 3>& misfit) const;
  PadPepModel model_;
  EstimatorOptions options_;
  PadPriorMixture categories_;
};

// The temporal model of CategoryFilter (category_filter.h): which
// expression category the face is in, and a PAD per category, over time.
struct CategoryFilterOptions {
  // Mean time in one category, seconds. Between frames dt apart the category
  // is kept with probability exp(-dt / category_hold_s), else redrawn from the
  // category prior's weights (which may draw the same one again; the PAD of a
  // redrawn category starts from that category's Gaussian). 0: the category
  // is not coupled in time. >= 0, finite. (0.5 s, with pad_time_constant_s
  // 1 s: of holds 0.5-4 s and time constants 0.1-1 s swept on the bundled
  // recordings, CREMA-D and the avatar closed loop, the setting that read
  // CREMA-D 4/6 and the closed loop best while the least steady of the
  // steadiest rows; the hold mattered less than the time constant: README,
  // "The category prior on video", fourth round.)
  double category_hold_s = 0.5;
  // Time constant of PAD within a category, seconds: an Ornstein-Uhlenbeck
  // process toward the category's mean whose stationary spread is the
  // category's covariance. 0: PAD is not coupled in time (each frame starts
  // from the category's Gaussian). >= 0, finite. (1 s: see category_hold_s.)
  double pad_time_constant_s = 1.0;

  Status Validate() const;
};

class CategoryFilter;

struct PadFilterOptions {
  // Temporal prior on (true) or per-frame estimates (false; the previous
  // frame is then only a warm start). With the category prior (estimator
  // prior kCategories) the temporal prior is CategoryFilter's switching
  // model (options `categories`); with the prior toward neutral, the
  // Ornstein-Uhlenbeck process below.
  bool temporal = false;
  // PAD is modelled as an Ornstein-Uhlenbeck process around the neutral
  // prior: it drifts by drift_sd_per_sqrt_s * sqrt(dt) over dt seconds and
  // relaxes toward neutral with time constant tau = 2 neutral_sd^2 /
  // drift_sd^2, so that its stationary spread is the neutral prior. Larger:
  // more responsive, less smooth. > 0.
  double drift_sd_per_sqrt_s = 0.25;
  // The category prior's temporal model (temporal on, prior kCategories).
  CategoryFilterOptions categories;

  Status Validate() const;
};

// Per-stream estimates over time. Time is an input: timestamps (seconds,
// any origin) must increase strictly between Updates until Reset.
// Under the category prior with temporal on, Update is CategoryFilter's.
class PadFilter {
 public:
  // Fails when either options are invalid, or when temporal is on and the
  // estimator does not compute covariances.
  static Expected<PadFilter> Create(const PadEstimator& estimator, const PadFilterOptions& options);
  PadFilter(PadFilter&&) noexcept;
  PadFilter& operator=(PadFilter&&) noexcept;
  ~PadFilter();

  // One frame. tracking_ok false: the face was lost; the PEPs are ignored and
  // the estimate is the prior (neutral, or the previous posterior carried
  // forward: its sigmas grow with time toward neutral_sd). Fails on a
  // non-finite timestamp or one not after the previous Update's.
  Expected<PadEstimate> Update(double timestamp_s, const PepObservation& obs, bool tracking_ok);

  // Forget the past: the next Update starts from the prior toward neutral.
  void Reset();

  // The prior the next Update at `timestamp_s` would use (requires a
  // timestamp after the last Update's when the state is set). Under the
  // category filter: the mean and covariance of its predicted mixture.
  PadPrior PredictPrior(double timestamp_s) const;

  const PadFilterOptions& options() const { return options_; }
  // The category filter in use (temporal on, category prior), else null.
  const CategoryFilter* category_filter() const { return category_.get(); }
  // Turns the category PEP offsets on or off from the next Update on (the
  // estimator's and the category filter's), keeping the filter's state: the
  // neutral the PEPs are measured against changed (e.g. a calibration ended).
  void UseCategoryPepOffsets(bool on);
  bool uses_category_pep_offsets() const { return estimator_.options().use_category_pep_offsets; }

 private:
  PadFilter(const PadEstimator& estimator, const PadFilterOptions& options);
  PadEstimator estimator_;
  PadFilterOptions options_;
  std::unique_ptr<CategoryFilter> category_;
  bool has_state_ = false;
  double last_timestamp_s_ = 0.0;
  Pad last_pad_{};
  Eigen::Matrix3d last_covariance_ = Eigen::Matrix3d::Identity();
};

}  // namespace padface::inverse
