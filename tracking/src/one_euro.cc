#include "padface/tracking/one_euro.h"

#include <cmath>

namespace padface::tracking {
namespace {
double Alpha(double cutoff_hz, double dt) {
  const double tau = 1.0 / (2.0 * M_PI * cutoff_hz);
  return 1.0 / (1.0 + tau / dt);
}
}  // namespace

OneEuroFilter::OneEuroFilter(const OneEuroOptions& o) : o_(o) {
  PADFACE_CHECK(o.min_cutoff_hz > 0 && o.d_cutoff_hz > 0 && o.beta >= 0,
                "One Euro cutoffs must be positive and beta non-negative");
}

double OneEuroFilter::Apply(double t, double x) {
  if (!has_) {
    has_ = true;
    t_ = t;
    x_ = x;
    dx_ = 0;
    return x;
  }
  const double dt = t - t_;
  if (!(dt > 0)) return x_;
  const double dx = (x - x_) / dt;
  dx_ += Alpha(o_.d_cutoff_hz, dt) * (dx - dx_);
  const double cutoff = o_.min_cutoff_hz + o_.beta * std::abs(dx_);
  x_ += Alpha(cutoff, dt) * (x - x_);
  t_ = t;
  return x_;
}

void OneEuroFilter::Reset() { has_ = false; }

PepFilter::PepFilter(const OneEuroOptions& o) {
  for (auto& f : f_) f = OneEuroFilter(o);
}

PepObservation PepFilter::Apply(double t, const PepObservation& in) {
  PepObservation out = in;
  for (int i = 0; i < kPepCount; ++i) {
    out.value[PepAt(i)] = f_[i].Apply(t, in.value[PepAt(i)]);
  }
  return out;
}

void PepFilter::Reset() {
  for (auto& f : f_) f.Reset();
}

}  // namespace padface::tracking
