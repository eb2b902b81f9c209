#pragma once
// One Euro filter (Casiez, Roussel, Vogel, CHI 2012): a low-pass filter whose
// cutoff rises with the signal's speed, so slow movements are smoothed and
// fast ones pass with little lag:
//   cutoff = min_cutoff_hz + beta * |dx/dt (low-passed at d_cutoff_hz)|
//   alpha  = 1 / (1 + 1 / (2 pi cutoff dt)),  x_hat = x_hat + alpha (x - x_hat)
// Time is an input (seconds); a repeated or decreasing timestamp returns the
// last output unchanged. Reset() forgets the state.
// THREAD SAFETY: one thread per filter.

#include <array>

#include "padface/core/peps.h"

namespace padface::tracking {

struct OneEuroOptions {
  double min_cutoff_hz = 1.5;  // cutoff at rest; lower = smoother
  double beta = 0.5;           // speed coefficient; higher = less lag on fast moves
  double d_cutoff_hz = 1.0;    // cutoff of the speed estimate
};

class OneEuroFilter {
 public:
  explicit OneEuroFilter(const OneEuroOptions& options = {});
  double Apply(double timestamp_s, double x);
  void Reset();

 private:
  OneEuroOptions o_;
  bool has_ = false;
  double t_ = 0, x_ = 0, dx_ = 0;
};

// One filter per PEP value; confidences pass through unfiltered.
class PepFilter {
 public:
  explicit PepFilter(const OneEuroOptions& options = {});
  PepObservation Apply(double timestamp_s, const PepObservation& in);
  void Reset();

 private:
  std::array<OneEuroFilter, kPepCount> f_;
};

}  // namespace padface::tracking
