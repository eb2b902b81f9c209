#pragma once
// k-means clustering (Lloyd's algorithm, k-means++ seeding, best of several
// seeded restarts) and the purity of a clustering against labels, for the
// paper's Table 4 (k = 7 on the PEP vectors of the pseudo database).
// THREAD SAFETY: pure functions.

#include <cstdint>
#include <string>
#include <vector>

#include "padface/core/status.h"

namespace padface::inverse {

struct KMeansOptions {
  int k = 7;                // clusters (paper: 7)
  int restarts = 20;        // best (lowest inertia) of this many seeded runs
  int max_iterations = 300;
  uint64_t seed = 2007;
};

struct KMeansResult {
  std::vector<int> assignment;                // per point, 0..k-1
  std::vector<std::vector<double>> centers;   // k x dims
  double inertia = 0;                         // sum of squared distances
};

// points: n x dims (all rows the same length, n >= k). Deterministic for a
// seed.
Expected<KMeansResult> KMeans(const std::vector<std::vector<double>>& points,
                              const KMeansOptions& options);

// Fraction of points whose cluster's majority label is their own label:
// (sum over clusters of the count of its most frequent label) / n.
double Purity(const std::vector<int>& assignment, const std::vector<std::string>& labels);

}  // namespace padface::inverse
