#pragma once
// Eq. 3 of the paper, the quadratic PAD -> PEP model, written once: the value
// of one PEP i at x = [P, A, D] from its coefficients (PadPepCoefficients of
// the model file),
//   f_i(x) = a_i . [P^2, A^2, D^2] + b_i . [P, A, D] + d_i
//          = d_i + sum_k (a_ik x_k + b_ik) x_k            (the evaluation order)
// Header-only templates, for double and for ceres::Jet (the inverse's
// residuals): the forward model (synth's PredictPep / PadToPeps), the
// inverse's residuals (clamped, as the forward's PEPs are), the estimator's
// grid (one term per dimension, summed over the grid's axes) and the fit
// (its design row) all use these, so that they cannot disagree.
//
// THREAD SAFETY: pure functions.

#include <array>

#include "padface/core/model_files.h"
#include "padface/core/pad.h"

namespace padface {

// The term of one dimension k: a_ik x_k^2 + b_ik x_k, as (a x + b) x.
template <typename T>
T Eq3Term(double a, double b, const T& x) {
  return (a * x + b) * x;
}

// d(Eq3Term)/dx = 2 a x + b.
inline double Eq3TermSlope(double a, double b, double x) { return 2.0 * a * x + b; }

// f_i(x), unclamped. X: anything indexable by 0..2 (Pad, const T*, arrays).
template <typename T, typename X>
T Eq3(const PadPepCoefficients& c, const X& x) {
  T f = T(c.d);
  for (int k = 0; k < 3; ++k) f += Eq3Term(c.a[k], c.b[k], x[k]);
  return f;
}

// f_i(x) clamped to [-1, 1], the range of a PEP (a NaN stays NaN).
template <typename T, typename X>
T Eq3Clamped(const PadPepCoefficients& c, const X& x) {
  T f = Eq3<T>(c, x);
  if (f > 1.0) f = T(1.0);
  if (f < -1.0) f = T(-1.0);
  return f;
}

// The regressors of Eq. 3 at a PAD (the fit's design row, without the
// constant): [P^2, A^2, D^2, P, A, D]; f_i = [a_i, b_i] . Eq3Regressors + d_i.
inline std::array<double, 6> Eq3Regressors(const Pad& x) {
  return {x[0] * x[0], x[1] * x[1], x[2] * x[2], x[0], x[1], x[2]};
}

}  // namespace padface
