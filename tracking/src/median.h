// Medians shared by the tracking stage's sources (internal).
#pragma once

#include <algorithm>
#include <vector>

#include "padface/core/landmarks.h"

namespace padface::tracking::internal {

// The median of v (mean of the two middle values for an even count);
// reorders v. v must not be empty.
inline double MedianInPlace(std::vector<double>& v) {
  const size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + n / 2, v.end());
  const double hi = v[n / 2];
  if (n % 2) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + n / 2);
  return 0.5 * (lo + hi);
}

inline double Median(std::vector<double> v) { return MedianInPlace(v); }

// The per-coordinate median of each landmark over shapes (not empty).
inline Landmarks68 MedianShape(const std::vector<Landmarks68>& shapes) {
  Landmarks68 median;
  std::vector<double> xs(shapes.size()), ys(shapes.size());
  for (int i = 0; i < kLandmarkCount; ++i) {
    for (size_t k = 0; k < shapes.size(); ++k) {
      xs[k] = shapes[k][i].x;
      ys[k] = shapes[k][i].y;
    }
    median[i] = {MedianInPlace(xs), MedianInPlace(ys)};
  }
  return median;
}

}  // namespace padface::tracking::internal
