#include "padface/inverse/kmeans.h"

#include <limits>
#include <map>
#include <random>

namespace padface::inverse {
namespace {

double Dist2(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return s;
}

KMeansResult RunOnce(const std::vector<std::vector<double>>& pts, const KMeansOptions& o,
                     uint64_t seed) {
  std::mt19937_64 rng(seed);
  const size_t n = pts.size();
  auto uniform01 = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  // k-means++ seeding: each next centre with probability ~ D(x)^2.
  KMeansResult r;
  r.centers.push_back(pts[rng() % n]);
  std::vector<double> d2(n);
  while (static_cast<int>(r.centers.size()) < o.k) {
    double total = 0;
    for (size_t i = 0; i < n; ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (const auto& c : r.centers) best = std::min(best, Dist2(pts[i], c));
      d2[i] = best;
      total += best;
    }
    size_t pick = rng() % n;
    if (total > 0) {
      double u = uniform01() * total;
      for (size_t i = 0; i < n; ++i) {
        u -= d2[i];
        if (u <= 0) {
          pick = i;
          break;
        }
      }
    }
    r.centers.push_back(pts[pick]);
  }
  r.assignment.assign(n, -1);
  for (int it = 0; it < o.max_iterations; ++it) {
    bool changed = false;
    for (size_t i = 0; i < n; ++i) {
      int best_c = 0;
      double best = std::numeric_limits<double>::infinity();
      for (int c = 0; c < o.k; ++c) {
        const double d = Dist2(pts[i], r.centers[c]);
        if (d < best) {
          best = d;
          best_c = c;
        }
      }
      if (r.assignment[i] != best_c) {
        r.assignment[i] = best_c;
        changed = true;
      }
    }
    // Update; an empty cluster takes the point farthest from its centre.
    const size_t dims = pts[0].size();
    std::vector<std::vector<double>> sum(o.k, std::vector<double>(dims, 0.0));
    std::vector<int> count(o.k, 0);
    for (size_t i = 0; i < n; ++i) {
      count[r.assignment[i]]++;
      for (size_t d = 0; d < dims; ++d) sum[r.assignment[i]][d] += pts[i][d];
    }
    for (int c = 0; c < o.k; ++c) {
      if (count[c] == 0) {
        size_t far = 0;
        double fd = -1;
        for (size_t i = 0; i < n; ++i) {
          const double d = Dist2(pts[i], r.centers[r.assignment[i]]);
          if (d > fd) {
            fd = d;
            far = i;
          }
        }
        r.centers[c] = pts[far];
        r.assignment[far] = c;
        changed = true;
      } else {
        for (size_t d = 0; d < dims; ++d) r.centers[c][d] = sum[c][d] / count[c];
      }
    }
    if (!changed) break;
  }
  r.inertia = 0;
  for (size_t i = 0; i < n; ++i) r.inertia += Dist2(pts[i], r.centers[r.assignment[i]]);
  return r;
}

}  // namespace

Expected<KMeansResult> KMeans(const std::vector<std::vector<double>>& points,
                              const KMeansOptions& options) {
  if (options.k < 1) return Error{"k-means needs k >= 1"};
  if (static_cast<int>(points.size()) < options.k) {
    return Error{"k-means needs at least k = " + std::to_string(options.k) + " points, got " +
                 std::to_string(points.size())};
  }
  for (const auto& p : points) {
    if (p.size() != points[0].size() || p.empty()) {
      return Error{"k-means needs points of one non-zero dimension"};
    }
  }
  KMeansResult best;
  best.inertia = std::numeric_limits<double>::infinity();
  for (int r = 0; r < std::max(1, options.restarts); ++r) {
    KMeansResult run = RunOnce(points, options, options.seed + 7919ull * r);
    if (run.inertia < best.inertia) best = std::move(run);
  }
  return best;
}

double Purity(const std::vector<int>& assignment, const std::vector<std::string>& labels) {
  PADFACE_CHECK(assignment.size() == labels.size() && !labels.empty(), "purity sizes");
  std::map<int, std::map<std::string, int>> table;
  for (size_t i = 0; i < labels.size(); ++i) table[assignment[i]][labels[i]]++;
  int majority = 0;
  for (const auto& [c, counts] : table) {
    int m = 0;
    for (const auto& [l, n] : counts) m = std::max(m, n);
    majority += m;
  }
  return static_cast<double>(majority) / labels.size();
}

}  // namespace padface::inverse
