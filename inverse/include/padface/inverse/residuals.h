#pragma once
// The residuals of the inverse (PAD from PEPs), one small templated functor
// each, for Ceres. x = [P, A, D] is the single 3-vector parameter block.
//
// THREAD SAFETY: immutable functors.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>

#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/pad_pep_equation.h"

namespace padface::inverse {

// One observed PEP i against the forward model exactly as PadToPeps defines
// it (Eq. 3, clamped to [-1, 1]), in units of the PEP's residual spread
// sigma_i (residual_sd of the model file):
//   f_i(x) = a_i . [P^2, A^2, D^2] + b_i . [P, A, D] + d_i   (Eq3, pad_pep_equation.h)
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
      : c_(c), inv_sd_(1.0 / c.residual_sd), y_(observed) {}

  // z_i and, in closed form, dz_i/dx_k = (2 a_ik x_k + b_ik) / sigma_i where
  // -1 <= f_i <= 1 (0 beyond the clamp, as the templated operator gives).
  // Returns false beyond the clamp (where z_i does not depend on x).
  bool Evaluate(const double* x, double* z, double* dz) const {
    double f = Eq3<double>(c_, x);
    const bool clamped = f > 1.0 || f < -1.0;
    f = std::clamp(f, -1.0, 1.0);
    *z = (f - y_) * inv_sd_;
    for (int k = 0; k < 3; ++k)
      dz[k] = clamped ? 0.0 : Eq3TermSlope(c_.a[k], c_.b[k], x[k]) * inv_sd_;
    return !clamped;
  }
  const std::array<double, 3>& a() const { return c_.a; }
  double inv_sd() const { return inv_sd_; }

  template <typename T>
  bool operator()(const T* x, T* z) const {
    z[0] = (Eq3Clamped<T>(c_, x) - y_) * inv_sd_;
    return true;
  }

  static ceres::CostFunction* Create(const PadPepCoefficients& c, double observed) {
    return new ceres::AutoDiffCostFunction<PepResidual, 1, 3>(new PepResidual(c, observed));
  }

 private:
  PadPepCoefficients c_;  // zero, residual_sd 1: the placeholder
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

// The robust loss folded into a residual: g(z) = z sqrt(rho(z^2) / z^2), so
// that g(z)^2 = rho(z^2) (Ceres conventions: rho(s) ~ s for small s; k the
// loss scale), with its derivative g'(z):
//   none:   rho(s) = s                     g = z, g' = 1
//   Huber:  rho(s) = s          (s <= k^2) g = z, g' = 1
//           rho(s) = 2k sqrt(s) - k^2      g = sign(z) sqrt(2k|z| - k^2),
//                                          g' = k / sqrt(2k|z| - k^2)
//   Cauchy: rho(s) = k^2 log(1 + s / k^2)  with t = z^2 / k^2, L = log(1 + t),
//           h = sqrt(L / t):               g = z h,
//                                          g' = h + t q / h,  q = d(L/t)/dt
//           (series for t < 1e-4: L/t = 1 - t/2 + t^2/3, q = -1/2 + 2t/3).
// kind: 0 none, 1 Huber, 2 Cauchy (RobustLoss of estimator.h).
inline void FoldRobust(int kind, double k, double z, double* g, double* dg) {
  if (kind == 1 && std::abs(z) > k) {
    const double root = std::sqrt(2.0 * k * std::abs(z) - k * k);
    *g = z > 0 ? root : -root;
    *dg = k / root;
    return;
  }
  if (kind == 2) {
    const double t = z * z / (k * k);
    double l_over_t, q;
    if (t < 1e-4) {
      l_over_t = 1.0 - t * (0.5 - t / 3.0);
      q = -0.5 + 2.0 * t / 3.0;
    } else {
      const double l = std::log(1.0 + t);
      l_over_t = l / t;
      q = (t / (1.0 + t) - l) / (t * t);
    }
    const double h = std::sqrt(l_over_t);
    *g = z * h;
    *dg = h + t * q / h;
    return;
  }
  *g = z;
  *dg = 1.0;
}

// rho(s) of the robust loss itself, and its first two derivatives (Ceres
// conventions, k the loss scale, kind as for FoldRobust; the formulas are
// tabled at FrameObjective below). The estimator's E, its grid and its
// Gauss-Newton covariance use these, and FrameObjective's derivatives.
inline double RobustRho(int kind, double k, double s) {
  const double k2 = k * k;
  if (kind == 1 && s > k2) return 2.0 * k * std::sqrt(s) - k2;
  if (kind == 2) return k2 * std::log(1.0 + s / k2);
  return s;
}

inline void RobustRhoDerivatives(int kind, double k, double s, double* r1, double* r2) {
  const double k2 = k * k;
  if (kind == 1 && s > k2) {
    *r1 = k / std::sqrt(s);
    *r2 = -0.5 * *r1 / s;
  } else if (kind == 2) {
    const double q = 1.0 / (1.0 + s / k2);
    *r1 = q;
    *r2 = -q * q / k2;
  } else {
    *r1 = 1.0;
    *r2 = 0.0;
  }
}

inline double FoldRobust(int kind, double k, double z) {
  double g, dg;
  FoldRobust(kind, k, z, &g, &dg);
  return g;
}

// For Jets, by the chain rule: g(z) with derivative g'(z) dz.
template <typename S, int N>
ceres::Jet<S, N> FoldRobust(int kind, double k, const ceres::Jet<S, N>& z) {
  double g, dg;
  FoldRobust(kind, k, z.a, &g, &dg);
  return ceres::Jet<S, N>(g, dg * z.v);
}

// All residuals of one frame in a single functor, with the robust loss folded
// into each PEP's residual, so that plain least squares (ceres::TinySolver)
// minimises the same E(x) as the Ceres problem of PepResidual + loss +
// GaussianPadPrior:
//   rt_i(x) = sqrt(c_i) g(z_i(x)),  g = FoldRobust,  i = 0..17
//             (1/2 rt_i^2 = 1/2 c_i rho(z_i^2); rt_i = 0 for an unused PEP)
//   rt_18..20(x) = S (x - m)                               the prior
// For the box [-1, 1]^3 (an active-set method) some coordinates can be held
// at a value: x_k is then replaced by that constant (zero derivative).
class FrameResiduals {
 public:
  static constexpr int kResiduals = 21;

  FrameResiduals(int loss_kind, double loss_scale, const Pad& prior_mean,
                 const Eigen::Matrix3d& prior_sqrt_information)
      : loss_kind_(loss_kind), loss_scale_(loss_scale), prior_(prior_mean, prior_sqrt_information) {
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
      r[i] = sqrt_c_[i] * FoldRobust(loss_kind_, loss_scale_, z);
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

// E(x) of one frame (estimator.h; the same E as 1/2 |FrameResiduals|^2) with
// its exact gradient and Hessian, for the screening descents of the
// estimator (a projected Newton method):
//   E(x)      = sum_i 1/2 c_i rho(s_i) + 1/2 (x - m)^T L (x - m),   s_i = z_i(x)^2
//   grad E(x) = sum_i c_i rho'(s_i) z_i grad z_i + L (x - m)
//   hess E(x) = sum_i c_i [(rho'(s_i) + 2 s_i rho''(s_i)) grad z_i grad z_i^T
//                          + rho'(s_i) z_i hess z_i] + L
// with z_i of PepResidual, grad z_i = (2 a_i o x + b_i) / sigma_i and
// hess z_i = diag(2 a_i) / sigma_i (both 0 where the clamp holds f_i), L the
// prior's information (S^T S), and rho, rho', rho'' (k the loss scale):
//   none:   s,                   1,                 0
//   Huber:  s,                   1,                 0                 (s <= k^2)
//           2k sqrt(s) - k^2,    k / sqrt(s),       -k / (2 s^1.5)    (s > k^2)
//   Cauchy: k^2 log(1 + s/k^2),  1 / (1 + s/k^2),   -1 / (k^2 (1 + s/k^2)^2)
// The derivatives take no logarithm; Value() takes one for all the
// full-confidence Cauchy terms together (the log of their product).
class FrameObjective {
 public:
  FrameObjective(int loss_kind, double loss_scale, const Pad& prior_mean,
                 const Eigen::Matrix3d& prior_information)
      : loss_kind_(loss_kind),
        k_(loss_scale),
        k2_(loss_scale * loss_scale),
        m_(prior_mean.p, prior_mean.a, prior_mean.d),
        info_(prior_information) {}

  // At most 18 PEPs (checked by the caller); confidence in (0, 1].
  void AddPep(const PadPepCoefficients& c, double observed, double confidence) {
    terms_[count_++] = Term{PepResidual(c, observed), confidence};
  }

  double Value(const Eigen::Vector3d& x) const {
    const Eigen::Vector3d dx = x - m_;
    double e = 0.5 * dx.dot(info_ * dx);
    double product = 1.0;  // of (1 + s_i / k^2) over full-confidence Cauchy terms
    for (int i = 0; i < count_; ++i) {
      const Term& t = terms_[i];
      double z, dz[3];
      t.r.Evaluate(x.data(), &z, dz);
      const double s = z * z;
      if (loss_kind_ == 2 && t.c == 1.0) {
        product *= 1.0 + s / k2_;
        if (product > 1e100) {
          e += 0.5 * k2_ * std::log(product);
          product = 1.0;
        }
        continue;
      }
      e += 0.5 * t.c * RobustRho(loss_kind_, k_, s);
    }
    return e + 0.5 * k2_ * std::log(product);
  }

  void Derivatives(const Eigen::Vector3d& x, Eigen::Vector3d* gradient,
                   Eigen::Matrix3d* hessian) const {
    *gradient = info_ * (x - m_);
    *hessian = info_;
    for (int i = 0; i < count_; ++i) {
      const Term& t = terms_[i];
      double z, dz[3];
      if (!t.r.Evaluate(x.data(), &z, dz)) continue;  // held by the clamp
      const double s = z * z;
      double r1, r2;
      RobustRhoDerivatives(loss_kind_, k_, s, &r1, &r2);
      const Eigen::Vector3d gz(dz[0], dz[1], dz[2]);
      *gradient += (t.c * r1 * z) * gz;
      *hessian += (t.c * (r1 + 2.0 * s * r2)) * gz * gz.transpose();
      const double curvature = t.c * r1 * z * t.r.inv_sd() * 2.0;
      for (int k = 0; k < 3; ++k) (*hessian)(k, k) += curvature * t.r.a()[k];
    }
  }

 private:
  struct Term {
    PepResidual r;
    double c = 0.0;
  };

  int loss_kind_;
  double k_;
  double k2_;
  Eigen::Vector3d m_;
  Eigen::Matrix3d info_;
  std::array<Term, 18> terms_{};
  int count_ = 0;
};

}  // namespace padface::inverse
