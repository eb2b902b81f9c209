#pragma once
// The residuals of the inverse (PAD from PEPs), one small templated functor
// each, for Ceres. x = [P, A, D] is the single 3-vector parameter block.
//
// THREAD SAFETY: immutable functors.

#include <array>
#include <cmath>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "padface/core/model_files.h"
#include "padface/core/pad.h"

namespace padface {

// One observed PEP i against the forward model exactly as PadToPeps defines
// it (Eq. 3, clamped to [-1, 1]), in units of the PEP's residual spread
// sigma_i (residual_sd of the model file):
//   f_i(x) = a_i . [P^2, A^2, D^2] + b_i . [P, A, D] + d_i
//   z_i(x) = (clamp(f_i(x), -1, 1) - y_i) / sigma_i
// An observation at the clamp (y_i = +1) is thus met by any x whose model
// value reaches +1 or beyond (a one-sided residual), and a model value beyond
// the clamp carries no information about x (zero derivative). z_i is
// continuous; its derivative jumps where f_i = +-1. The PEP's confidence c_i
// and the robust loss rho act through the loss function:
// cost_i = 1/2 c_i rho(z_i^2).
class PepResidual {
 public:
  PepResidual() = default;  // a zero model with sigma 1 (placeholder of an unused PEP)
  PepResidual(const PadPepCoefficients& c, double observed)
      : a_(c.a), b_(c.b), d_(c.d), inv_sd_(1.0 / c.residual_sd), y_(observed) {}

  template <typename T>
  bool operator()(const T* x, T* z) const {
    T f = T(d_);
    for (int k = 0; k < 3; ++k) f += (a_[k] * x[k] + b_[k]) * x[k];
    if (f > 1.0) f = T(1.0);
    if (f < -1.0) f = T(-1.0);
    z[0] = (f - y_) * inv_sd_;
    return true;
  }

  static ceres::CostFunction* Create(const PadPepCoefficients& c, double observed) {
    return new ceres::AutoDiffCostFunction<PepResidual, 1, 3>(new PepResidual(c, observed));
  }

 private:
  std::array<double, 3> a_{};
  std::array<double, 3> b_{};
  double d_ = 0.0;
  double inv_sd_ = 1.0;
  double y_ = 0.0;
};

// A Gaussian prior on PAD, N(m, Sigma), as a residual:
//   r(x) = S (x - m),   S^T S = Sigma^-1   (S: 3x3 square root of the information)
//   cost = 1/2 |r|^2 = 1/2 (x - m)^T Sigma^-1 (x - m)
// Used for the weak prior toward neutral (Sigma = prior_sd^2 I) and for the
// temporal prior (the previous frame's posterior carried forward in time).
class GaussianPadPrior {
 public:
  GaussianPadPrior(const Pad& mean, const Eigen::Matrix3d& sqrt_information)
      : m_{mean.p, mean.a, mean.d}, s_(sqrt_information) {}

  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < 3; ++i) {
      r[i] = T(0.0);
      for (int k = 0; k < 3; ++k) r[i] += s_(i, k) * (x[k] - m_[k]);
    }
    return true;
  }

  static ceres::CostFunction* Create(const Pad& mean, const Eigen::Matrix3d& sqrt_information) {
    return new ceres::AutoDiffCostFunction<GaussianPadPrior, 3, 3>(
        new GaussianPadPrior(mean, sqrt_information));
  }

 private:
  std::array<double, 3> m_;
  Eigen::Matrix3d s_;
};

// sqrt(rho(s) / s) for the robust losses of the estimator (Ceres conventions:
// rho(s) ~ s for small s; k the loss scale):
//   none:   rho(s) = s
//   Huber:  rho(s) = s                        for s <= k^2
//           rho(s) = 2 k sqrt(s) - k^2        otherwise
//   Cauchy: rho(s) = k^2 log(1 + s / k^2)     (series for s / k^2 < 1e-4)
// kind: 0 none, 1 Huber, 2 Cauchy (RobustLoss of estimator.h).
template <typename T>
T RobustScale(int kind, double k, const T& s) {
  const double k2 = k * k;
  if (kind == 1) {
    if (s <= k2) return T(1.0);
    using std::sqrt;
    return sqrt((2.0 * k * sqrt(s) - k2) / s);
  }
  if (kind == 2) {
    using std::log;
    using std::sqrt;
    const T t = s / k2;
    if (t < 1e-4) return sqrt(1.0 - t * (0.5 - t / 3.0));
    return sqrt(log(1.0 + t) / t);  // log, not log1p: faster, and exact enough for t >= 1e-4
  }
  return T(1.0);
}

// All residuals of one frame in a single functor, with the robust loss folded
// into each PEP's residual, so that plain least squares (ceres::TinySolver)
// minimises the same E(x) as the Ceres problem of PepResidual + loss +
// GaussianPadPrior:
//   rt_i(x) = sqrt(c_i) z_i(x) sqrt(rho(z_i^2) / z_i^2),  i = 0..17
//             (1/2 rt_i^2 = 1/2 c_i rho(z_i^2); rt_i = 0 for an unused PEP)
//   rt_18..20(x) = S (x - m)                               the prior
// For the box [-1, 1]^3 (an active-set method) some coordinates can be held
// at a value: x_k is then replaced by that constant (zero derivative).
class FrameResiduals {
 public:
  static constexpr int kResiduals = 21;

  FrameResiduals(int loss_kind, double loss_scale, const Pad& prior_mean,
                 const Eigen::Matrix3d& prior_sqrt_information)
      : loss_kind_(loss_kind), loss_scale_(loss_scale),
        prior_(prior_mean, prior_sqrt_information) {
    sqrt_c_.fill(0.0);
  }
  void SetPep(int i, const PadPepCoefficients& c, double observed, double confidence) {
    peps_[i] = PepResidual(c, observed);
    sqrt_c_[i] = std::sqrt(confidence);
  }

  void Hold(int k, double value) {
    held_[k] = true;
    held_value_[k] = value;
  }
  void Release(int k) { held_[k] = false; }
  bool held(int k) const { return held_[k]; }

  template <typename T>
  bool operator()(const T* x_in, T* r) const {
    T x[3];
    for (int k = 0; k < 3; ++k) x[k] = held_[k] ? T(held_value_[k]) : x_in[k];
    for (int i = 0; i < 18; ++i) {
      if (sqrt_c_[i] == 0.0) {
        r[i] = T(0.0);
        continue;
      }
      T z;
      peps_[i](x, &z);
      r[i] = sqrt_c_[i] * z * RobustScale(loss_kind_, loss_scale_, T(z * z));
    }
    return prior_(x, r + 18);
  }

 private:
  int loss_kind_;
  double loss_scale_;
  std::array<PepResidual, 18> peps_{};
  std::array<double, 18> sqrt_c_{};
  GaussianPadPrior prior_;
  std::array<bool, 3> held_{false, false, false};
  std::array<double, 3> held_value_{0.0, 0.0, 0.0};
};

}  // namespace padface
