#include "padface/inverse/estimator.h"

#include <ceres/ceres.h>
#include <ceres/tiny_solver.h>
#include <ceres/tiny_solver_autodiff_function.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "padface/core/pad_pep_equation.h"
#include "padface/inverse/category_filter.h"
#include "padface/inverse/residuals.h"

namespace padface::inverse {
namespace {

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

// One PEP that takes part in a frame's fit.
struct UsedPep {
  int index;
  double y;
  double confidence;
};

std::vector<UsedPep> UsedPeps(const PepObservation& obs, const EstimatorOptions& o) {
  std::vector<UsedPep> used;
  used.reserve(kPepCount);
  for (int i = 0; i < kPepCount; ++i) {
    const double c = obs.confidence[PepAt(i)];
    const double y = obs.value[PepAt(i)];
    PADFACE_CHECK(std::isfinite(c) && c >= 0.0 && c <= 1.0, "PEP confidence must be in [0, 1]");
    if (c < o.min_confidence || c <= 0.0) continue;
    PADFACE_CHECK(std::isfinite(y), "observed PEP must be finite");
    used.push_back({i, y, c});
  }
  return used;
}

// rho(s) of the options' loss (residuals.h), and rho'(s).
double Rho(const EstimatorOptions& o, double s) {
  return RobustRho(static_cast<int>(o.loss), o.loss_scale, s);
}

double RhoPrime(const EstimatorOptions& o, double s) {
  double r1, r2;
  RobustRhoDerivatives(static_cast<int>(o.loss), o.loss_scale, s, &r1, &r2);
  return r1;
}

ceres::LossFunction* MakeLoss(const EstimatorOptions& o, double confidence) {
  ceres::LossFunction* rho = nullptr;
  switch (o.loss) {
    case RobustLoss::kNone:
      break;
    case RobustLoss::kHuber:
      rho = new ceres::HuberLoss(o.loss_scale);
      break;
    case RobustLoss::kCauchy:
      rho = new ceres::CauchyLoss(o.loss_scale);
      break;
  }
  if (confidence == 1.0) return rho;
  return new ceres::ScaledLoss(rho, confidence, ceres::TAKE_OWNERSHIP);
}

// Normalised residual z_i, as PepResidual computes it (double only).
double PepZ(const PadPepCoefficients& c, const UsedPep& u, const double* x) {
  double z = 0.0;
  PepResidual(c, u.y)(x, &z);
  return z;
}

// Upper-triangular S with S^T S = covariance^-1.
Eigen::Matrix3d SqrtInformation(const Eigen::Matrix3d& covariance) {
  const Eigen::Matrix3d info = covariance.inverse();
  const Eigen::LLT<Eigen::Matrix3d> llt(0.5 * (info + info.transpose()));
  PADFACE_CHECK(llt.info() == Eigen::Success, "prior covariance must be positive definite");
  return llt.matrixU();
}

double PriorCost(const PadPrior& prior, const Eigen::Matrix3d& s, const double* x) {
  const Eigen::Vector3d r =
      s * Eigen::Vector3d(x[0] - prior.mean.p, x[1] - prior.mean.a, x[2] - prior.mean.d);
  return 0.5 * r.squaredNorm();
}

// The closed-form start: weighted linear least squares of the PEPs inside
// (-1, 1) in the lifted unknowns u = [P^2, A^2, D^2, P, A, D] (a ridge toward the
// prior keeps it determined for linear models or few PEPs), x = clamp(u[3..5]).
Pad LiftedLinearStart(const PadPepModel& model, const std::vector<UsedPep>& used,
                      const PadPrior& prior, double neutral_sd) {
  Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  const double ridge = 1.0 / (neutral_sd * neutral_sd);
  for (int k = 0; k < 3; ++k) {
    const double m = prior.mean[k];
    h(k, k) += ridge;
    g(k) += ridge * (m * m + neutral_sd * neutral_sd);
    h(3 + k, 3 + k) += ridge;
    g(3 + k) += ridge * m;
  }
  for (const UsedPep& u : used) {
    if (std::abs(u.y) >= 1.0) continue;  // at the clamp: not a linear equation
    const PadPepCoefficients& c = model.by_pep[u.index];
    Eigen::Matrix<double, 6, 1> row;
    row << c.a[0], c.a[1], c.a[2], c.b[0], c.b[1], c.b[2];
    const double w = u.confidence / (c.residual_sd * c.residual_sd);
    h += w * row * row.transpose();
    g += w * row * (u.y - c.d);
  }
  const Eigen::Matrix<double, 6, 1> sol = h.ldlt().solve(g);
  Pad x;
  for (int k = 0; k < 3; ++k) {
    x[k] = std::isfinite(sol(3 + k)) ? std::clamp(sol(3 + k), -1.0, 1.0) : prior.mean[k];
  }
  return x;
}

// Longest step of a screening descent, in PAD units.
constexpr double kMaxScreeningStep = 0.2;

// A screening descent: projected Newton on E over the box [-1, 1]^3, from
// `x`. Each iteration: the active set (coordinates at a bound whose gradient
// points out of the box) is held; the Newton step of the free coordinates
// comes from the exact Hessian, damped (mu I added) until positive definite;
// a backtracking (Armijo) line search along the step, projected onto the
// box. Stops when the step falls below `step_tolerance`, after
// `max_iterations`, or (*joined) as soon as the iterate comes within
// `merge_distance` of a minimum in `known` with E not below that minimum's
// (known_cost): it has entered that basin. (An iterate below a minimum's E
// can never end there: every step lowers E.)
// Returns the end point (in the box) and counts iterations into *iterations.
Eigen::Vector3d ScreeningDescent(const FrameObjective& f, Eigen::Vector3d x,
                                 const std::vector<Pad>& known,
                                 const std::vector<double>& known_cost, double merge_distance,
                                 int max_iterations, double step_tolerance, int* iterations,
                                 bool* joined, double* value) {
  *joined = false;
  x = x.cwiseMax(-1.0).cwiseMin(1.0);
  double e = f.Value(x);
  for (int it = 0; it < max_iterations; ++it) {
    ++*iterations;
    Eigen::Vector3d g;
    Eigen::Matrix3d h;
    f.Derivatives(x, &g, &h);
    bool free[3];
    for (int k = 0; k < 3; ++k) free[k] = !((x(k) <= -1.0 && g(k) > 0.0) || (x(k) >= 1.0 && g(k) < 0.0));
    Eigen::Vector3d gf = g;
    for (int k = 0; k < 3; ++k) {
      if (free[k]) continue;
      gf(k) = 0.0;
      h.row(k).setZero();
      h.col(k).setZero();
      h(k, k) = 1.0;
    }
    if (gf.lpNorm<Eigen::Infinity>() < 1e-12) break;  // a KKT point
    // Damped Newton direction: H + mu I positive definite.
    double mu = 0.0;
    const double scale = 1e-6 * (1.0 + h.diagonal().cwiseAbs().maxCoeff());
    Eigen::Vector3d d = -gf;  // steepest descent if no damping helps
    for (int attempt = 0; attempt < 40; ++attempt) {
      const Eigen::LLT<Eigen::Matrix3d> llt(h + mu * Eigen::Matrix3d::Identity());
      if (llt.info() == Eigen::Success) {
        const Eigen::Vector3d newton = -llt.solve(gf);
        if (newton.allFinite() && newton.dot(gf) < 0.0) {
          d = newton;
          break;
        }
      }
      mu = mu == 0.0 ? scale : 4.0 * mu;
    }
    // At most kMaxScreeningStep per iteration (a trust region: a full Newton
    // step can leap over the start's basin), then backtracking along the
    // projected step.
    if (d.norm() > kMaxScreeningStep) d *= kMaxScreeningStep / d.norm();
    double alpha = 1.0;
    Eigen::Vector3d xn;
    double en = e;
    bool accepted = false;
    for (int ls = 0; ls < 30; ++ls, alpha *= 0.5) {
      xn = (x + alpha * d).cwiseMax(-1.0).cwiseMin(1.0);
      en = f.Value(xn);
      // Armijo, and strictly lower (the projection can make g.(xn - x) > 0).
      if (en < e && en <= e + 1e-4 * g.dot(xn - x)) {
        accepted = true;
        break;
      }
    }
    if (!accepted) break;  // no descent left at this precision
    const double step = (xn - x).norm();
    x = xn;
    e = en;
    if (step < step_tolerance) break;
    const Pad here{x(0), x(1), x(2)};
    for (size_t j = 0; j < known.size(); ++j) {
      if (e >= known_cost[j] && Distance(known[j], here) <= merge_distance) {
        *joined = true;
        *value = e;
        return x;
      }
    }
  }
  *value = e;
  return x;
}

// The model as component k of `prior` sees it: Eq. 3's constant d_i plus the
// component's PEP offset, so the component predicts clamp(f(x) + offset), the
// PEP's range kept (a measured PEP is clamped to [-1, 1]; clamp(f(x)) +
// offset could ask for a PEP outside it). Null without offsets for k.
std::unique_ptr<PadPepModel> ShiftedModel(const PadPepModel& model, const PadPriorMixture& prior,
                                          size_t k) {
  if (k >= prior.pep_offsets.size()) return nullptr;
  // Only what the solver reads of a model (per frame and component: no
  // copy of the description or the category prior).
  auto out = std::make_unique<PadPepModel>();
  out->order = model.order;
  out->by_pep = model.by_pep;
  out->pad_misfit_sd = model.pad_misfit_sd;
  out->category_prior_misfit_sd = model.category_prior_misfit_sd;
  for (int i = 0; i < kPepCount; ++i) out->by_pep[i].d += prior.pep_offsets[k][i];
  return out;
}

// Generalised least squares of PepObservation::correlated_noise (estimator.h,
// "Correlated noise"), as the per-PEP problem the solver already minimises.
// Over the PEPs G it mixes (used, a shared share s_i in (0, 1), not observed
// at the clamp), the normalised residuals z = (f(x) - y) / sigma have the
// covariance C (peps.h). With C = L L^T (Cholesky, G in PepId order), the
// innovations e = diag(L) L^-1 z are z_k less what the earlier PEPs' residuals
// predict of it, uncorrelated, with the variances L_kk^2: so z^T C^-1 z =
// sum_k e_k^2 / L_kk^2, and e_k is a PEP of its own, a linear combination of
// Eq. 3's quadratics and so a quadratic of the same form, with confidence
// 1 / L_kk^2 (<= c_k / (1 - s_k), the PEP's base confidence, <= 1 as
// MeasurePeps makes them). Each is scaled
// (sd'_k) so that neither its model nor its value can reach the clamp in the
// box: the combination is not clamped (its PEPs' own clamps are dropped,
// which is why a PEP observed at the clamp stays out of G). The robust loss
// then acts on each innovation in its own units as on a PEP.
struct Whitening {
  bool active = false;
  // Slot k's combination: e_k = sum_j w[k][j] (f_j - y_j), then x sd[k].
  std::array<std::array<double, kPepCount>, kPepCount> w{};
  std::array<double, kPepCount> sd{};
  std::array<bool, kPepCount> mixed{};
  PepObservation obs;  // the innovations' values and confidences, no correlated noise
  // The correlation given was not a covariance (not positive definite): the
  // PEPs are weighed as independent and the estimate's solver message says
  // so. MeasurePeps never makes one (a positive diagonal plus a Gram
  // matrix); ParsePepRows refuses one.
  bool not_covariance = false;
};

Whitening MakeWhitening(const PepObservation& obs, const PadPepModel& model,
                        const EstimatorOptions& o) {
  Whitening out;
  out.obs.value = obs.value;
  out.obs.confidence = obs.confidence;
  if (!obs.correlated_noise) return out;
  const PepNoiseCorrelation& n = *obs.correlated_noise;
  std::vector<UsedPep> g;
  for (const UsedPep& u : UsedPeps(obs, o)) {
    const double s = n.share[PepAt(u.index)];
    if (std::isfinite(s) && s > 0.0 && s < 1.0 && std::abs(u.y) < 1.0) g.push_back(u);
  }
  const int m = static_cast<int>(g.size());
  if (m < 2) return out;
  Eigen::MatrixXd c(m, m);
  bool correlated = false;
  for (int a = 0; a < m; ++a) {
    const double sa = n.share[PepAt(g[a].index)];
    c(a, a) = 1.0 / g[a].confidence;
    for (int b = 0; b < a; ++b) {
      const double sb = n.share[PepAt(g[b].index)];
      double r = n.correlation[g[a].index * kPepCount + g[b].index];
      r = std::isfinite(r) ? std::clamp(r, -1.0, 1.0) : 0.0;
      correlated = correlated || r != 0.0;
      c(a, b) = c(b, a) = r * std::sqrt(sa * sb / (g[a].confidence * g[b].confidence));
    }
  }
  if (!correlated) return out;  // the same problem
  const Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success) {  // not a covariance: independent weights, said so
    out.not_covariance = true;
    return out;
  }
  const Eigen::MatrixXd l = llt.matrixL();
  const Eigen::MatrixXd l_inv =
      l.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(m, m));
  for (int a = 0; a < m; ++a) {
    const int k = g[a].index;
    // The confidence 1 / L_kk^2 is at most the PEP's independent share's,
    // c_k / (1 - s_k) (a measurement's base confidence, <= 1); a larger one
    // (an observation whose shares say otherwise) goes into the combination
    // (e_k sqrt(conf) at confidence 1: the same weight).
    const double conf = 1.0 / (l(a, a) * l(a, a));
    const double scale = conf > 1.0 ? std::sqrt(conf) : 1.0;
    double bound = 0.0, y = 0.0;
    for (int b = 0; b <= a; ++b) {
      const int j = g[b].index;
      const PadPepCoefficients& cj = model.by_pep[j];
      const double wkj = scale * l(a, a) * l_inv(a, b) / cj.residual_sd;
      out.w[k][j] = wkj;
      double reach = std::abs(cj.d) + 2.0;  // |f_j| in the box, a category's offset, |y_j|
      for (int t = 0; t < 3; ++t) reach += std::abs(cj.a[t]) + std::abs(cj.b[t]);
      bound += std::abs(wkj) * reach;
      y += wkj * g[b].y;
    }
    out.mixed[k] = true;
    out.sd[k] = 0.5 / bound;
    out.obs.value[PepAt(k)] = out.sd[k] * y;
    out.obs.confidence[PepAt(k)] = std::min(conf, 1.0);
  }
  out.active = true;
  return out;
}

// What an estimate says when its correlated noise was not a covariance.
void SayIfNotCovariance(const Whitening& w, PadEstimate* est) {
  if (w.not_covariance) {
    est->solver.message = "the correlated noise is not a covariance (not positive definite): "
                          "the PEPs weighed as independent";
  }
}

// `model`'s PEPs with the mixed slots replaced by their innovations (only
// what the solver reads, as ShiftedModel).
std::unique_ptr<PadPepModel> WhitenedModel(const Whitening& w, const PadPepModel& model) {
  auto out = std::make_unique<PadPepModel>();
  out->order = model.order;
  out->by_pep = model.by_pep;
  out->pad_misfit_sd = model.pad_misfit_sd;
  out->category_prior_misfit_sd = model.category_prior_misfit_sd;
  for (int k = 0; k < kPepCount; ++k) {
    if (!w.mixed[k]) continue;
    PadPepCoefficients c;
    c.a = {0, 0, 0};
    c.b = {0, 0, 0};
    c.d = 0;
    for (int j = 0; j < kPepCount; ++j) {
      const double wkj = w.w[k][j] * w.sd[k];
      if (wkj == 0.0) continue;
      const PadPepCoefficients& cj = model.by_pep[j];
      for (int t = 0; t < 3; ++t) {
        c.a[t] += wkj * cj.a[t];
        c.b[t] += wkj * cj.b[t];
      }
      c.d += wkj * cj.d;
    }
    c.residual_sd = w.sd[k];
    out->by_pep[k] = c;
  }
  return out;
}

}  // namespace

PadPriorMixture MixtureOf(const std::vector<CategoryPriorComponent>& components) {
  PadPriorMixture mixture;
  for (const CategoryPriorComponent& c : components) {
    PadPrior p;
    p.mean = Pad{c.mean[0], c.mean[1], c.mean[2]};
    p.covariance = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(c.covariance.data());
    mixture.weights.push_back(c.weight);
    mixture.components.push_back(p);
    mixture.pep_offsets.push_back(c.pep_offset);
  }
  return mixture;
}

Status EstimatorOptions::Validate() const {
  auto bad = [](const std::string& field, const std::string& what) {
    return Status(Error{"estimator options: " + field + ": " + what});
  };
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale)) {
    return bad("loss_scale", "must be > 0, got " + Num(loss_scale));
  }
  if (!neutral.InUnitBox())
    return bad("neutral", "must lie in [-1, 1]^3, got " + FormatPad(neutral));
  if (!(neutral_sd > 0.0) || !std::isfinite(neutral_sd)) {
    return bad("neutral_sd", "must be > 0, got " + Num(neutral_sd));
  }
  if (!(min_confidence >= 0.0 && min_confidence <= 1.0)) {
    return bad("min_confidence", "must be in [0, 1], got " + Num(min_confidence));
  }
  if (grid_points_per_axis < 2 || grid_points_per_axis > 41) {
    return bad("grid_points_per_axis",
               "must be in [2, 41], got " + std::to_string(grid_points_per_axis));
  }
  if (max_local_solves < 1) {
    return bad("max_local_solves", "must be >= 1, got " + std::to_string(max_local_solves));
  }
  if (!(start_merge_distance >= 0.0) || !std::isfinite(start_merge_distance)) {
    return bad("start_merge_distance", "must be >= 0, got " + Num(start_merge_distance));
  }
  if (max_iterations < 1) {
    return bad("max_iterations", "must be >= 1, got " + std::to_string(max_iterations));
  }
  if (!(outlier_z > 0.0)) return bad("outlier_z", "must be > 0, got " + Num(outlier_z));
  if (mixture_decision == MixtureDecision::kEvidence && !compute_covariance) {
    return bad("mixture_decision", "the marginal likelihood (kEvidence) needs compute_covariance");
  }
  return Status::Ok();
}

Expected<PadEstimator> PadEstimator::Create(const PadPepModel& model,
                                            const EstimatorOptions& options) {
  if (Status s = options.Validate(); !s) return s.error();
  for (int i = 0; i < kPepCount; ++i) {
    const PadPepCoefficients& c = model.by_pep[i];
    bool finite = std::isfinite(c.d);
    for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(c.a[k]) && std::isfinite(c.b[k]);
    const std::string code(Info(PepAt(i)).code);
    if (!finite) return Error{"PAD-PEP model: PEP " + code + ": non-finite coefficient"};
    if (!(c.residual_sd > 0.0) || !std::isfinite(c.residual_sd)) {
      return Error{"PAD-PEP model: PEP " + code + ": residual_sd must be > 0, got " +
                   Num(c.residual_sd)};
    }
  }
  PadEstimator est(model, options);
  est.categories_ = MixtureOf(model.category_prior);
  if (!options.use_category_pep_offsets) est.categories_.pep_offsets.clear();
  for (size_t k = 0; k < model.category_prior.size(); ++k) {
    // The model file validates these; a model built in code may not be.
    const double w = est.categories_.weights[k];
    const PadPrior& p = est.categories_.components[k];
    const Eigen::LLT<Eigen::Matrix3d> llt(p.covariance);
    const bool spd = p.covariance.allFinite() && p.covariance.isApprox(p.covariance.transpose()) &&
                     llt.info() == Eigen::Success && p.covariance.determinant() > 0.0;
    if (!(std::isfinite(w) && w > 0.0) || !p.mean.InUnitBox() || !spd) {
      return Error{"PAD-PEP model: category prior '" + model.category_prior[k].category +
                   "': needs a weight > 0, a mean in [-1, 1]^3 and a symmetric positive "
                   "definite covariance"};
    }
  }
  if (options.prior == PriorKind::kCategories && est.categories_.components.empty()) {
    return Error{"estimator options: prior: the category prior needs a PAD-PEP model with one "
                 "(\"category_prior\", written by 'padface train' from labelled data)"};
  }
  return est;
}

PadPrior PadEstimator::NeutralPrior() const {
  PadPrior p;
  p.mean = options_.neutral;
  p.covariance = Eigen::Matrix3d::Identity() * (options_.neutral_sd * options_.neutral_sd);
  return p;
}

namespace {

// E(x) of `used` under `model` (the model solved: model_, shifted or
// whitened) and `prior`.
double ObjectiveOf(const PadPepModel& model, const std::vector<UsedPep>& used,
                   const EstimatorOptions& o, const PadPrior& prior, const Pad& pad) {
  const double x[3] = {pad.p, pad.a, pad.d};
  double e = PriorCost(prior, SqrtInformation(prior.covariance), x);
  for (const UsedPep& u : used) {
    const double z = PepZ(model.by_pep[u.index], u, x);
    e += 0.5 * u.confidence * Rho(o, z * z);
  }
  return e;
}

}  // namespace

double PadEstimator::Objective(const PepObservation& obs, const PadPrior& prior,
                               const Pad& pad) const {
  if (obs.correlated_noise) {  // the generalised least squares (Whitening above)
    const Whitening w = MakeWhitening(obs, model_, options_);
    if (w.active) {
      return ObjectiveOf(*WhitenedModel(w, model_), UsedPeps(w.obs, options_), options_, prior, pad);
    }
  }
  return ObjectiveOf(model_, UsedPeps(obs, options_), options_, prior, pad);
}

// A mixture component is solved in full when one descent from its mean
// comes within this of the best component's (E units: a density ratio e).
constexpr double kMixtureMargin = 1.0;

// Step (PAD units) below which a screening descent stops; Newton's next step
// would be far smaller. (The polish uses TinySolver's tolerances 1e-10 /
// 1e-8 / 1e-10.)
constexpr double kScreeningTolerance = 1e-4;

PadEstimate PadEstimator::Estimate(const PepObservation& obs, const Pad* warm_start) const {
  if (std::optional<MixtureEstimate> m = EstimateCategories(obs, warm_start)) return std::move(m->estimate);
  return Solve(obs, NeutralPrior(), warm_start, model_.pad_misfit_sd);
}

std::optional<MixtureEstimate> PadEstimator::EstimateCategories(const PepObservation& obs,
                                                                const Pad* warm_start) const {
  if (options_.prior != PriorKind::kCategories || UsedPeps(obs, options_).empty()) return std::nullopt;
  return EstimateMixture(obs, categories_, warm_start, model_.category_prior_misfit_sd);
}

PadEstimate PadEstimator::Estimate(const PepObservation& obs, const PadPrior& prior,
                                   const Pad* warm_start) const {
  return Solve(obs, prior, warm_start, model_.pad_misfit_sd);
}

namespace {

// The screening grid: E(x) at n^3 points of the box, index (ip * n + ia) * n + id.
struct ScreeningGrid {
  int n = 0;
  std::vector<double> axis;  // the n grid values of each axis, -1 ... 1
  std::vector<double> cost;  // E at each point

  Pad At(int idx) const { return Pad{axis[idx / (n * n)], axis[(idx / n) % n], axis[idx % n]}; }
};

// E(x) on the grid. f_i is separable in P, A, D, so each PEP's value at a
// grid point is a sum of three per-axis terms.
ScreeningGrid ScreenGrid(const PadPepModel& model, const std::vector<UsedPep>& used,
                         const EstimatorOptions& o, const PadPrior& prior,
                         const Eigen::Matrix3d& sqrt_info) {
  ScreeningGrid grid;
  const int n = grid.n = o.grid_points_per_axis;
  std::vector<double>& axis = grid.axis;
  axis.resize(n);
  for (int j = 0; j < n; ++j) axis[j] = -1.0 + 2.0 * j / (n - 1);
  const int n3 = n * n * n;
  std::vector<double>& grid_cost = grid.cost;
  grid_cost.assign(n3, 0.0);
  // Cauchy terms of full-confidence PEPs: sum_i log(1 + t_i) is taken as the
  // log of a running product, one log per point for every 8 PEPs instead of
  // one per PEP and point (8 factors stay below 1e130 for residual_sd >=
  // 1e-8, far from overflow).
  const bool cauchy = o.loss == RobustLoss::kCauchy;
  const double k2 = o.loss_scale * o.loss_scale;
  std::vector<double> product(n3, 1.0);
  std::vector<double> term(3 * n);
  std::vector<double> f_pa(n * n);
  int in_product = 0;
  auto flush = [&] {
    for (int idx = 0; idx < n3; ++idx) {
      grid_cost[idx] += 0.5 * k2 * std::log(product[idx]);
      product[idx] = 1.0;
    }
    in_product = 0;
  };
  for (const UsedPep& u : used) {
    const PadPepCoefficients& c = model.by_pep[u.index];
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < n; ++j) term[k * n + j] = Eq3Term(c.a[k], c.b[k], axis[j]);
    }
    for (int ip = 0; ip < n; ++ip) {
      for (int ia = 0; ia < n; ++ia) f_pa[ip * n + ia] = c.d + term[ip] + term[n + ia] - u.y;
    }
    const double inv_sd = 1.0 / c.residual_sd;
    const double* td = &term[2 * n];
    const double lo = -1.0 - u.y, hi = 1.0 - u.y;  // the clamp, shifted by y
    if (cauchy && u.confidence == 1.0) {
      const double s = inv_sd * inv_sd / k2;
      for (int pa = 0; pa < n * n; ++pa) {
        double* prod = &product[pa * n];
        for (int id = 0; id < n; ++id) {
          const double diff = std::min(std::max(f_pa[pa] + td[id], lo), hi);
          prod[id] *= 1.0 + diff * diff * s;
        }
      }
      if (++in_product == 8) flush();
    } else {
      const double half_c = 0.5 * u.confidence;
      for (int pa = 0; pa < n * n; ++pa) {
        for (int id = 0; id < n; ++id) {
          const double diff = std::min(std::max(f_pa[pa] + td[id], lo), hi);
          const double z = diff * inv_sd;
          grid_cost[pa * n + id] += half_c * Rho(o, z * z);
        }
      }
    }
  }
  if (in_product > 0) flush();
  int idx = 0;
  for (int ip = 0; ip < n; ++ip) {
    for (int ia = 0; ia < n; ++ia) {
      for (int id = 0; id < n; ++id, ++idx) {
        const double x[3] = {axis[ip], axis[ia], axis[id]};
        grid_cost[idx] += PriorCost(prior, sqrt_info, x);
      }
    }
  }
  return grid;
}

// Local minima of the grid (no lower 6-neighbour), lowest first.
std::vector<int> GridMinima(const ScreeningGrid& grid) {
  const int n = grid.n;
  const std::vector<double>& grid_cost = grid.cost;
  std::vector<int> grid_minima;
  for (int ip = 0; ip < n; ++ip) {
    for (int ia = 0; ia < n; ++ia) {
      for (int id = 0; id < n; ++id) {
        const int idx = (ip * n + ia) * n + id;
        const double v = grid_cost[idx];
        bool is_min = true;
        const int nb[3] = {ip, ia, id};
        for (int k = 0; k < 3 && is_min; ++k) {
          for (int step : {-1, 1}) {
            int q[3] = {nb[0], nb[1], nb[2]};
            q[k] += step;
            if (q[k] < 0 || q[k] >= n) continue;
            if (grid_cost[(q[0] * n + q[1]) * n + q[2]] < v) {
              is_min = false;
              break;
            }
          }
        }
        if (is_min) grid_minima.push_back(idx);
      }
    }
  }
  std::sort(grid_minima.begin(), grid_minima.end(),
            [&](int l, int r) { return grid_cost[l] < grid_cost[r]; });
  return grid_minima;
}

// The starts, in order of preference (warm, closed form, grid minima lowest
// first, the prior's mean), clamped to the box and merged when close. The
// warm and closed-form starts are never merged away (they can be exact where
// the coarse grid is not).
std::vector<Pad> DescentStarts(const PadPepModel& model, const std::vector<UsedPep>& used,
                               const EstimatorOptions& o, const PadPrior& prior,
                               const Pad* warm_start, const ScreeningGrid& grid) {
  std::vector<Pad> starts;
  auto add_start = [&](const Pad& s, bool mergeable) {
    Pad c{std::clamp(s.p, -1.0, 1.0), std::clamp(s.a, -1.0, 1.0), std::clamp(s.d, -1.0, 1.0)};
    if (!c.IsFinite()) return;
    for (const Pad& e : starts) {
      if (Distance(e, c) <= (mergeable ? o.start_merge_distance : 0.0)) return;
    }
    starts.push_back(c);
  };
  if (warm_start != nullptr) add_start(*warm_start, false);
  if (!used.empty()) add_start(LiftedLinearStart(model, used, prior, o.neutral_sd), false);
  for (int m : GridMinima(grid)) add_start(grid.At(m), true);
  add_start(prior.mean, true);
  return starts;
}

// The lowest minimum the descents found (cost infinite: none usable).
struct DescentResult {
  Eigen::Vector3d x;
  double cost = std::numeric_limits<double>::infinity();
};

// Screening descents (projected Newton on FrameObjective: exact derivatives,
// no logarithm but one per line-search point) from the starts, up to
// max_local_solves of them; they find the basins and rank them.
DescentResult ScreeningDescents(const PadPepModel& model, const std::vector<UsedPep>& used,
                                const EstimatorOptions& o, const PadPrior& prior,
                                const Eigen::Matrix3d& sqrt_info, const std::vector<Pad>& starts,
                                EstimateSolverSummary* solver) {
  DescentResult best;
  best.x = Eigen::Vector3d(prior.mean.p, prior.mean.a, prior.mean.d);
  std::vector<Pad> minima;  // where the descents so far ended
  std::vector<double> minima_cost;  // E there
  FrameObjective objective(static_cast<int>(o.loss), o.loss_scale, prior.mean,
                           sqrt_info.transpose() * sqrt_info);
  for (const UsedPep& u : used) objective.AddPep(model.by_pep[u.index], u.y, u.confidence);
  for (size_t s = 0; s < starts.size() && solver->local_solves < o.max_local_solves; ++s) {
    // A start next to a minimum already found lies in its basin: skip it.
    bool known = false;
    for (const Pad& m : minima) known = known || Distance(m, starts[s]) <= o.start_merge_distance;
    if (known) continue;
    ++solver->local_solves;
    bool joined = false;
    double cost = 0.0;
    const Eigen::Vector3d v = ScreeningDescent(
        objective, Eigen::Vector3d(starts[s].p, starts[s].a, starts[s].d), minima, minima_cost,
        o.start_merge_distance, o.max_iterations, kScreeningTolerance, &solver->iterations,
        &joined, &cost);
    if (joined || !v.allFinite() || !std::isfinite(cost)) continue;
    minima.push_back(Pad{v(0), v(1), v(2)});
    minima_cost.push_back(cost);
    if (cost < best.cost) {
      best.cost = cost;
      best.x = v;
    }
  }
  return best;
}

// The polish of the screening's winner `best` (finite cost): TinySolver with
// an active set for the box. best.cost becomes E as TinySolver's residuals
// give it; best is replaced when the polish lowers it. Sets converged and
// message of `solver`.
void PolishDescent(const PadPepModel& model, const std::vector<UsedPep>& used,
                   const EstimatorOptions& o, const PadPrior& prior,
                   const Eigen::Matrix3d& sqrt_info, DescentResult* best,
                   EstimateSolverSummary* solver) {
  FrameResiduals frame(static_cast<int>(o.loss), o.loss_scale, prior.mean, sqrt_info);
  for (const UsedPep& u : used) {
    frame.SetPep(u.index, model.by_pep[u.index], u.y, u.confidence);
  }
  using AutoDiffFrame =
      ceres::TinySolverAutoDiffFunction<FrameResiduals, FrameResiduals::kResiduals, 3>;
  const AutoDiffFrame frame_fn(frame);
  ceres::TinySolver<AutoDiffFrame> tiny;
  tiny.options.max_num_iterations = o.max_iterations;
  tiny.options.gradient_tolerance = 1e-10;
  tiny.options.parameter_tolerance = 1e-8;
  tiny.options.function_tolerance = 1e-10;
  tiny.options.cost_threshold = 0.0;
  // One descent from v with the active set for the box: descend; hold a
  // coordinate that left the box at its bound and descend in the others;
  // release a held one whose gradient points into the box (a negative KKT
  // multiplier); until neither happens. Returns whether it stopped on a
  // tolerance; v ends inside the box (or non-finite).
  auto descend = [&](Eigen::Vector3d* v) {
    for (int k = 0; k < 3; ++k) frame.Release(k);
    bool stopped_on_tolerance = false;
    for (int round = 0; round < 8; ++round) {
      const auto& summary = tiny.Solve(frame_fn, v);
      solver->iterations += summary.iterations;
      stopped_on_tolerance = summary.status != decltype(tiny)::HIT_MAX_ITERATIONS;
      if (!v->allFinite()) break;
      bool changed = false;
      for (int k = 0; k < 3; ++k) {
        if (!frame.held(k) && std::abs((*v)(k)) > 1.0) {
          (*v)(k) = (*v)(k) > 0 ? 1.0 : -1.0;
          frame.Hold(k, (*v)(k));
          changed = true;
        }
      }
      if (changed) continue;
      // KKT: the gradient of E in each held coordinate, all released.
      FrameResiduals free_frame = frame;
      for (int k = 0; k < 3; ++k) free_frame.Release(k);
      using Jet = ceres::Jet<double, 3>;
      const Jet xj[3] = {Jet((*v)(0), 0), Jet((*v)(1), 1), Jet((*v)(2), 2)};
      Jet r[FrameResiduals::kResiduals];
      free_frame(xj, r);
      Eigen::Vector3d grad = Eigen::Vector3d::Zero();
      for (const Jet& ri : r) grad += ri.a * ri.v;
      for (int k = 0; k < 3; ++k) {
        if (frame.held(k) && grad(k) * (*v)(k) > 0.0) {  // E falls moving inward
          frame.Release(k);
          changed = true;
        }
      }
      if (!changed) break;
    }
    for (int k = 0; k < 3; ++k) frame.Release(k);
    if (v->allFinite()) *v = v->cwiseMax(-1.0).cwiseMin(1.0);
    return stopped_on_tolerance;
  };
  auto cost_at = [&](const Eigen::Vector3d& v) {
    double r[FrameResiduals::kResiduals];
    frame(v.data(), r);
    return 0.5 * Eigen::Map<Eigen::Matrix<double, FrameResiduals::kResiduals, 1>>(r).squaredNorm();
  };
  best->cost = cost_at(best->x);
  Eigen::Vector3d v = best->x;
  const bool stopped_on_tolerance = descend(&v);
  if (v.allFinite() && cost_at(v) <= best->cost) {
    best->x = v;
    best->cost = cost_at(v);
  }
  solver->converged = stopped_on_tolerance;
  solver->message = stopped_on_tolerance ? "converged" : "hit max_iterations";
}

// The fit residual (confidence-weighted RMS of z), the outlier count and the
// Gauss-Newton Hessian of E at x (the prior's information when no PEP is used).
Eigen::Matrix3d FitAtSolution(const PadPepModel& model, const std::vector<UsedPep>& used,
                              const EstimatorOptions& o, const Eigen::Matrix3d& sqrt_info,
                              const double* x, PadEstimate* est) {
  Eigen::Matrix3d hessian = sqrt_info.transpose() * sqrt_info;
  if (!used.empty()) {
    double sum_cz2 = 0.0, sum_c = 0.0;
    using Jet = ceres::Jet<double, 3>;
    const Jet xj[3] = {Jet(x[0], 0), Jet(x[1], 1), Jet(x[2], 2)};
    for (const UsedPep& u : used) {
      Jet zj;
      PepResidual(model.by_pep[u.index], u.y)(xj, &zj);
      const double z = zj.a;
      sum_cz2 += u.confidence * z * z;
      sum_c += u.confidence;
      if (std::abs(z) > o.outlier_z) ++est->outlier_peps;
      hessian += u.confidence * RhoPrime(o, z * z) * zj.v * zj.v.transpose();
    }
    est->residual_rms = std::sqrt(sum_cz2 / sum_c);
  }
  return hessian;
}

// The Ceres problem at x (for ceres::Covariance): one PepResidual with its
// scaled robust loss per used PEP, the prior, the box.
std::unique_ptr<ceres::Problem> CeresProblem(const PadPepModel& model,
                                             const std::vector<UsedPep>& used,
                                             const EstimatorOptions& o, const PadPrior& prior,
                                             const Eigen::Matrix3d& sqrt_info, double* x) {
  auto problem = std::make_unique<ceres::Problem>();
  for (const UsedPep& u : used) {
    problem->AddResidualBlock(PepResidual::Create(model.by_pep[u.index], u.y),
                              MakeLoss(o, u.confidence), x);
  }
  problem->AddResidualBlock(GaussianPadPrior::Create(prior.mean, sqrt_info), nullptr, x);
  for (int k = 0; k < 3; ++k) {
    problem->SetParameterLowerBound(x, k, -1.0);
    problem->SetParameterUpperBound(x, k, 1.0);
  }
  return problem;
}

// The covariance of the fit at x, by options.covariance_method, into
// est->covariance (covariance_ok when it could be computed), and the reported
// sigmas: the fit's uncertainty and the model's misfit from validation
// (PadPepModel::pad_misfit_sd), independent. The covariance itself stays the
// fit's (the temporal prior carries it forward). With no PEP observed the
// estimate is the prior alone: no misfit to add.
void CovarianceAt(const PadPepModel& model, const std::vector<UsedPep>& used,
                  const EstimatorOptions& o, const PadPrior& prior,
                  const Eigen::Matrix3d& sqrt_info, const Eigen::Matrix3d& hessian, double* x,
                  const std::array<double, 3>& misfit, PadEstimate* est) {
  if (o.covariance_method == CovarianceMethod::kGaussNewton) {
    const Eigen::LLT<Eigen::Matrix3d> llt(hessian);
    if (llt.info() == Eigen::Success) {
      est->covariance = llt.solve(Eigen::Matrix3d::Identity());
      est->solver.covariance_ok = true;
    }
  } else {
    const std::unique_ptr<ceres::Problem> problem =
        CeresProblem(model, used, o, prior, sqrt_info, x);
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.num_threads = 1;
    co.apply_loss_function = true;
    ceres::Covariance covariance(co);
    std::vector<std::pair<const double*, const double*>> blocks = {{x, x}};
    if (covariance.Compute(blocks, problem.get())) {
      double c[9];
      covariance.GetCovarianceBlock(x, x, c);
      est->covariance = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(c);
      est->solver.covariance_ok = true;
    }
  }
  if (est->solver.covariance_ok) {
    const std::array<double, 3> m = used.empty() ? std::array<double, 3>{} : misfit;
    est->sigma = Pad{std::sqrt(est->covariance(0, 0) + m[0] * m[0]),
                     std::sqrt(est->covariance(1, 1) + m[1] * m[1]),
                     std::sqrt(est->covariance(2, 2) + m[2] * m[2])};
  }
}

}  // namespace

// The steps: the screening grid, the starts (warm, closed form, grid minima,
// prior mean), screening descents from them, the polish of the best, the fit
// at the solution, its covariance.
PadEstimate PadEstimator::Solve(const PepObservation& obs, const PadPrior& prior,
                                const Pad* warm_start, const std::array<double, 3>& misfit,
                                const PadPepModel* shifted) const {
  if (obs.correlated_noise) {  // the generalised least squares (Whitening above)
    const Whitening w = MakeWhitening(obs, model_, options_);
    if (!w.active) {
      PadEstimate est = Solve(w.obs, prior, warm_start, misfit, shifted);
      SayIfNotCovariance(w, &est);
      return est;
    }
    const std::unique_ptr<PadPepModel> wm = WhitenedModel(w, shifted ? *shifted : model_);
    return Solve(w.obs, prior, warm_start, misfit, wm.get());
  }
  const EstimatorOptions& o = options_;
  const PadPepModel& model = shifted ? *shifted : model_;
  const std::vector<UsedPep> used = UsedPeps(obs, o);
  const Eigen::Matrix3d sqrt_info = SqrtInformation(prior.covariance);

  const ScreeningGrid grid = ScreenGrid(model, used, o, prior, sqrt_info);
  const std::vector<Pad> starts = DescentStarts(model, used, o, prior, warm_start, grid);

  PadEstimate est;
  est.solver.starts_considered = static_cast<int>(starts.size());
  DescentResult best = ScreeningDescents(model, used, o, prior, sqrt_info, starts, &est.solver);
  if (std::isfinite(best.cost)) {
    PolishDescent(model, used, o, prior, sqrt_info, &best, &est.solver);
  }
  if (!std::isfinite(best.cost)) {  // nothing usable (cannot happen with a prior): the prior's mean
    // The model solved here (shifted or whitened), not model_.
    best.cost = ObjectiveOf(model, used, o, prior, Pad{best.x(0), best.x(1), best.x(2)});
    est.solver.message = "no descent usable; the prior's mean";
  }

  double x[3] = {best.x(0), best.x(1), best.x(2)};
  est.pad = Pad{x[0], x[1], x[2]};
  for (int k = 0; k < 3; ++k) est.solver.at_bounds += std::abs(x[k]) >= 1.0;
  est.cost = best.cost;
  est.observed_peps = static_cast<int>(used.size());
  est.tracking_ok = true;

  const Eigen::Matrix3d hessian = FitAtSolution(model, used, o, sqrt_info, x, &est);
  if (o.compute_covariance) {
    CovarianceAt(model, used, o, prior, sqrt_info, hessian, x, misfit, &est);
  }

  const WordMatch w = NearestWords(est.pad, o.vocabulary, 1).front();
  est.nearest_word = w.word.name;
  est.nearest_distance = w.distance;
  return est;
}

PadEstimate PadEstimator::Estimate(const PepObservation& obs, const PadPriorMixture& prior,
                                   const Pad* warm_start) const {
  return SolveMixture(obs, prior, warm_start, model_.pad_misfit_sd);
}

PadEstimate PadEstimator::SolveMixture(const PepObservation& obs, const PadPriorMixture& prior,
                                       const Pad* warm_start,
                                       const std::array<double, 3>& misfit) const {
  return EstimateMixture(obs, prior, warm_start, misfit).estimate;
}

MixtureEstimate PadEstimator::EstimateMixture(const PepObservation& obs,
                                              const PadPriorMixture& prior, const Pad* warm_start,
                                              const std::array<double, 3>& misfit_sd) const {
  PADFACE_CHECK(!prior.components.empty() && prior.weights.size() == prior.components.size(),
                "a prior mixture needs one weight per component and at least one component");
  if (obs.correlated_noise) {  // the generalised least squares (Whitening above)
    const Whitening w = MakeWhitening(obs, model_, options_);
    if (!w.active) {
      MixtureEstimate m = EstimateMixture(w.obs, prior, warm_start, misfit_sd);
      SayIfNotCovariance(w, &m.estimate);
      return m;
    }
    // Each component's model (its PEP offsets in it) whitened alike.
    const std::unique_ptr<PadPepModel> wm = WhitenedModel(w, model_);
    PadEstimator white = *this;
    white.model_ = *wm;
    PadPriorMixture p = prior;
    for (auto& offsets : p.pep_offsets) {
      std::array<double, kPepCount> mixed = offsets;
      for (int k = 0; k < kPepCount; ++k) {
        if (!w.mixed[k]) continue;
        double v = 0.0;
        for (int j = 0; j < kPepCount; ++j) v += w.w[k][j] * offsets[j];
        mixed[k] = w.sd[k] * v;
      }
      offsets = mixed;
    }
    return white.EstimateMixture(w.obs, p, warm_start, misfit_sd);
  }
  const size_t n = prior.components.size();
  // Screening: per component k, one Newton descent from its mean on
  // E_k(x) = E(x) under N(m_k, Sigma_k), plus c_k = -log w_k + 1/2 log|Sigma_k|.
  // The components whose screened E_k + c_k lies within kMixtureMargin of
  // the lowest are then solved in full (multi-start, polish, covariance);
  // the lowest wins.
  const std::vector<UsedPep> used = UsedPeps(obs, options_);
  std::vector<std::unique_ptr<PadPepModel>> shifted(n);
  for (size_t k = 0; k < n; ++k) shifted[k] = ShiftedModel(model_, prior, k);
  std::vector<double> offset(n), screened(n);
  int screening_iterations = 0;
  std::vector<Eigen::Vector3d> screened_x(n);
  std::vector<Eigen::Matrix3d> screened_cov(n);
  std::vector<bool> screened_cov_ok(n, false);
  // The decision's score of a component at its minimum: the joint MAP's
  // E_k + c_k, or with kEvidence that less 1/2 log|C_k| (C_k the posterior
  // covariance there). Where C_k is missing or not positive definite (the
  // exact Hessian at a screening end point need not be), the component's
  // prior covariance Sigma_k stands in: the PEPs only narrow the
  // Gauss-Newton posterior, so |Sigma_k| bounds |C_k| from above and the
  // component is screened optimistically, never dropped for a failed
  // factorisation.
  const bool by_evidence = options_.mixture_decision == MixtureDecision::kEvidence;
  auto decision = [by_evidence, &prior](size_t k, double score, bool cov_ok,
                                        const Eigen::Matrix3d& cov) {
    if (!by_evidence) return score;
    double det = cov_ok ? cov.determinant() : 0.0;
    if (!(det > 0.0 && std::isfinite(det))) det = prior.components[k].covariance.determinant();
    return score - 0.5 * std::log(det);
  };
  std::vector<double> screened_decision(n);
  double lowest = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < n; ++k) {
    const double w = prior.weights[k];
    PADFACE_CHECK(std::isfinite(w) && w > 0.0, "prior mixture weights must be > 0");
    const PadPrior& c = prior.components[k];
    const double det = c.covariance.determinant();
    PADFACE_CHECK(std::isfinite(det) && det > 0.0, "prior covariance must be positive definite");
    offset[k] = -std::log(w) + 0.5 * std::log(det);
    const Eigen::Matrix3d s = SqrtInformation(c.covariance);
    FrameObjective objective(static_cast<int>(options_.loss), options_.loss_scale, c.mean,
                             s.transpose() * s);
    const PadPepModel& model_k = shifted[k] ? *shifted[k] : model_;
    for (const UsedPep& u : used) objective.AddPep(model_k.by_pep[u.index], u.y, u.confidence);
    bool joined = false;
    double value = 0.0;
    screened_x[k] = ScreeningDescent(objective, Eigen::Vector3d(c.mean.p, c.mean.a, c.mean.d), {},
                                     {}, 0.0, options_.max_iterations, kScreeningTolerance,
                                     &screening_iterations, &joined, &value);
    screened[k] = value + offset[k];
    screened_decision[k] = screened[k];
    if (!options_.compute_covariance) {
      lowest = std::min(lowest, screened_decision[k]);
      continue;
    }
    // Laplace approximation of the component's posterior there (for the
    // covariance below): the inverse of E_k's exact Hessian.
    Eigen::Vector3d g;
    Eigen::Matrix3d h;
    objective.Derivatives(screened_x[k], &g, &h);
    const Eigen::LLT<Eigen::Matrix3d> llt(h);
    if (llt.info() == Eigen::Success) {
      screened_cov[k] = llt.solve(Eigen::Matrix3d::Identity());
      screened_cov_ok[k] = true;
    }
    screened_decision[k] = decision(k, screened[k], screened_cov_ok[k], screened_cov[k]);
    lowest = std::min(lowest, screened_decision[k]);
  }
  std::vector<PadEstimate> solved(n);
  std::vector<bool> is_solved(n, false);
  std::vector<double> solved_decision(n, std::numeric_limits<double>::infinity());
  size_t best = n;
  for (size_t k = 0; k < n; ++k) {
    if (!(screened_decision[k] <= lowest + kMixtureMargin)) continue;
    // (Its own multi-start. Adding the screening's end point as a start was
    // tried: it lost the exhaustive answer in 3 of 200 random tests, against
    // none without; the weights below stay <= 1 either way.)
    solved[k] = Solve(obs, prior.components[k], warm_start, misfit_sd, shifted[k].get());
    solved[k].cost += offset[k];
    is_solved[k] = true;
    // The full solve's covariance; where it has none, the screening's.
    const bool own = solved[k].solver.covariance_ok;
    solved_decision[k] = decision(k, solved[k].cost, own || screened_cov_ok[k],
                                  own ? solved[k].covariance : screened_cov[k]);
    if (best == n || solved_decision[k] < solved_decision[best]) best = k;
  }
  if (best == n) {  // no finite screening value (cannot happen with finite input): the first
    best = 0;
    solved[0] = Solve(obs, prior.components[0], warm_start, misfit_sd, shifted[0].get());
    solved[0].cost += offset[0];
    is_solved[0] = true;
  }
  MixtureEstimate result;
  result.winner = best;
  result.components.resize(n);
  for (size_t k = 0; k < n; ++k) {
    MixtureComponentEstimate& ce = result.components[k];
    // The full solve where it has a covariance, else the screening's end
    // point and its exact Hessian's inverse.
    const bool full = is_solved[k] && solved[k].solver.covariance_ok;
    const bool from_solve = full || (is_solved[k] && !screened_cov_ok[k]);
    ce.solved_in_full = from_solve;
    ce.score = from_solve ? solved[k].cost : screened[k];
    ce.pad = from_solve ? solved[k].pad : Pad{screened_x[k](0), screened_x[k](1), screened_x[k](2)};
    ce.covariance_ok = full || screened_cov_ok[k];
    if (ce.covariance_ok) ce.covariance = full ? solved[k].covariance : screened_cov[k];
    if (ce.covariance_ok && ce.covariance.determinant() > 0.0) {
      ce.evidence = ce.score - 0.5 * std::log(ce.covariance.determinant());
    }
  }
  PadEstimate& out = result.estimate;
  out = solved[best];
  out.solver.iterations += screening_iterations;
  // Uncertainty: which component explains the frame is uncertain too. The
  // reported covariance is the second moment about the answer x* of every
  // component's estimate x_k (each taken as a Gaussian N(x_k, C_k)),
  // weighted by r_k ~ exp(-(E_k + c_k)), the objective's own weight of that
  // component (no Laplace evidence factor |C_k|^1/2):
  //   C = sum_k r_k [C_k + (x_k - x*)(x_k - x*)^T],
  // with the full solve's x_k, E_k, C_k where there is one, else the
  // screening descent's end, E_k there and its exact Hessian's inverse.
  // With kEvidence the weights are the evidences, r_k ~ exp(-evidence_k)
  // (the posterior probability of each component).
  auto weight_of = [by_evidence](const MixtureComponentEstimate& ce) {
    return by_evidence ? ce.evidence : ce.score;
  };
  if (!used.empty() && out.solver.covariance_ok) {
    double lowest_used = std::numeric_limits<double>::infinity();  // none of the weights exceeds 1
    for (const MixtureComponentEstimate& ce : result.components) {
      if (ce.covariance_ok && std::isfinite(weight_of(ce))) {
        lowest_used = std::min(lowest_used, weight_of(ce));
      }
    }
    double total = 0.0;
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    const Eigen::Vector3d x(out.pad.p, out.pad.a, out.pad.d);
    for (const MixtureComponentEstimate& ce : result.components) {
      if (!ce.covariance_ok || !std::isfinite(weight_of(ce))) continue;
      const double r = std::exp(-(weight_of(ce) - lowest_used));
      const Eigen::Vector3d d = Eigen::Vector3d(ce.pad.p, ce.pad.a, ce.pad.d) - x;
      c += r * (ce.covariance + d * d.transpose());
      total += r;
    }
    if (total > 0.0) {  // (else no component has an evidence: the winner's own covariance)
      out.covariance = c / total;
      out.sigma = Pad{std::sqrt(out.covariance(0, 0) + misfit_sd[0] * misfit_sd[0]),
                      std::sqrt(out.covariance(1, 1) + misfit_sd[1] * misfit_sd[1]),
                      std::sqrt(out.covariance(2, 2) + misfit_sd[2] * misfit_sd[2])};
    }
  }
  return result;
}

// ---------------------------------------------------------------- PadFilter

Status PadFilterOptions::Validate() const {
  if (!(drift_sd_per_sqrt_s > 0.0) || !std::isfinite(drift_sd_per_sqrt_s)) {
    return Error{"filter options: drift_sd_per_sqrt_s: must be > 0, got " +
                 Num(drift_sd_per_sqrt_s)};
  }
  return categories.Validate();
}

PadFilter::PadFilter(const PadEstimator& estimator, const PadFilterOptions& options)
    : estimator_(estimator), options_(options) {}
PadFilter::PadFilter(PadFilter&&) noexcept = default;
PadFilter& PadFilter::operator=(PadFilter&&) noexcept = default;
PadFilter::~PadFilter() = default;

Expected<PadFilter> PadFilter::Create(const PadEstimator& estimator,
                                      const PadFilterOptions& options) {
  if (Status s = options.Validate(); !s) return s.error();
  if (options.temporal && !estimator.options().compute_covariance) {
    return Error{"filter options: temporal: needs an estimator with compute_covariance"};
  }
  PadFilter filter(estimator, options);
  if (options.temporal && estimator.options().prior == PriorKind::kCategories) {
    auto category = CategoryFilter::Create(estimator, options.categories);
    if (!category) return category.error();
    filter.category_ = std::make_unique<CategoryFilter>(std::move(*category));
  }
  return filter;
}

void PadEstimator::UseCategoryPepOffsets(bool on) {
  if (on == options_.use_category_pep_offsets &&
      categories_.pep_offsets.empty() == !on) return;  // unchanged: nothing to rebuild
  options_.use_category_pep_offsets = on;
  categories_.pep_offsets.clear();
  if (on) categories_.pep_offsets = MixtureOf(model_.category_prior).pep_offsets;
}

void PadFilter::UseCategoryPepOffsets(bool on) {
  if (on == estimator_.options().use_category_pep_offsets) return;
  estimator_.UseCategoryPepOffsets(on);
  if (category_) category_->UseCategoryPepOffsets(on);
}

void PadFilter::Reset() {
  has_state_ = false;
  last_timestamp_s_ = 0.0;
  last_pad_ = Pad{};
  last_covariance_ = Eigen::Matrix3d::Identity();
  if (category_) category_->Reset();
}

PadPrior PadFilter::PredictPrior(double timestamp_s) const {
  if (category_) {
    const PadPriorMixture m = category_->PredictPrior(timestamp_s);
    double total = 0.0;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < m.components.size(); ++k) {
      total += m.weights[k];
      mean += m.weights[k] * Eigen::Vector3d(m.components[k].mean.p, m.components[k].mean.a,
                                             m.components[k].mean.d);
    }
    mean /= total;
    PadPrior p;
    p.mean = Pad{mean(0), mean(1), mean(2)};
    p.covariance.setZero();
    for (size_t k = 0; k < m.components.size(); ++k) {
      const Eigen::Vector3d d = Eigen::Vector3d(m.components[k].mean.p, m.components[k].mean.a,
                                                m.components[k].mean.d) - mean;
      p.covariance += m.weights[k] / total * (m.components[k].covariance + d * d.transpose());
    }
    return p;
  }
  const PadPrior neutral = estimator_.NeutralPrior();
  if (!options_.temporal || !has_state_) return neutral;
  // Ornstein-Uhlenbeck transition over dt toward the neutral prior N(n, s^2 I):
  //   mean = n + phi (x - n),  cov = phi^2 P + s^2 (1 - phi^2) I,
  //   phi = exp(-dt / tau),    tau = 2 s^2 / q^2  (q: drift per sqrt(s)).
  const double s2 = estimator_.options().neutral_sd * estimator_.options().neutral_sd;
  const double q = options_.drift_sd_per_sqrt_s;
  const double tau = 2.0 * s2 / (q * q);
  const double dt = timestamp_s - last_timestamp_s_;
  PADFACE_CHECK(dt > 0.0, "PredictPrior needs a timestamp after the last Update's");
  const double phi = std::exp(-dt / tau);
  PadPrior p;
  for (int k = 0; k < 3; ++k) {
    p.mean[k] = neutral.mean[k] + phi * (last_pad_[k] - neutral.mean[k]);
  }
  p.covariance =
      phi * phi * last_covariance_ + s2 * (1.0 - phi * phi) * Eigen::Matrix3d::Identity();
  return p;
}

Expected<PadEstimate> PadFilter::Update(double timestamp_s, const PepObservation& obs,
                                        bool tracking_ok) {
  if (category_) return category_->Update(timestamp_s, obs, tracking_ok);
  if (!std::isfinite(timestamp_s)) return Error{"timestamp is not finite"};
  if (has_state_ && !(timestamp_s > last_timestamp_s_)) {
    return Error{"timestamp " + Num(timestamp_s) + " s is not after the previous one (" +
                 Num(last_timestamp_s_) + " s); call Reset() to start a new stream"};
  }
  PepObservation lost;  // every confidence 0
  const PepObservation& used = tracking_ok ? obs : lost;
  const PadPrior prior = PredictPrior(timestamp_s);
  const Pad warm = last_pad_;
  PadEstimate est = options_.temporal
                        ? estimator_.Estimate(used, prior, has_state_ ? &warm : nullptr)
                        : estimator_.Estimate(used, has_state_ ? &warm : nullptr);
  est.timestamp_s = timestamp_s;
  est.tracking_ok = tracking_ok;
  est.temporal_prior = options_.temporal && has_state_;
  has_state_ = true;
  last_timestamp_s_ = timestamp_s;
  last_pad_ = est.pad;
  if (est.solver.covariance_ok) {
    last_covariance_ = est.covariance;
  } else {
    last_covariance_ = prior.covariance;  // no better knowledge than the prior
  }
  return est;
}

}  // namespace padface::inverse
