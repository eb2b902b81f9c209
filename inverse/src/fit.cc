#include "padface/inverse/fit.h"

#include <cmath>
#include <limits>
#include <algorithm>
#include <map>
#include <random>

#include <Eigen/Dense>

#include "padface/core/csv.h"
#include "padface/core/pad_pep_equation.h"
#include "padface/core/text.h"

namespace padface::inverse {

Expected<PadPepCoefficients> FitPep(const std::vector<Pad>& pads,
                                    const std::vector<double>& pep,
                                    ModelOrder order, double quadratic_ridge) {
  PADFACE_CHECK(pads.size() == pep.size(), "FitPep: pads and pep differ in size");
  PADFACE_CHECK(quadratic_ridge >= 0.0, "FitPep: quadratic_ridge must be >= 0");
  if (order == ModelOrder::kQuadratic && std::isinf(quadratic_ridge)) {
    return FitPep(pads, pep, ModelOrder::kLinear);
  }
  const bool ridge = order == ModelOrder::kQuadratic && quadratic_ridge > 0.0;
  const int cols = order == ModelOrder::kQuadratic ? 7 : 4;
  const int n = static_cast<int>(pads.size());
  if (n < cols) {
    return Error{"fitting needs at least " + std::to_string(cols) + " rows, got " +
                 std::to_string(n)};
  }
  // Design matrix: [P^2 A^2 D^2] (quadratic only), [P A D], 1; with a ridge,
  // three more rows sqrt(ridge N) e_k (k: the quadratic columns) against 0.
  Eigen::MatrixXd x(n + (ridge ? 3 : 0), cols);
  Eigen::VectorXd y(n + (ridge ? 3 : 0));
  if (ridge) {
    x.bottomRows(3).setZero();
    y.tail(3).setZero();
    for (int k = 0; k < 3; ++k) x(n + k, k) = std::sqrt(quadratic_ridge * n);
  }
  for (int r = 0; r < n; ++r) {
    const std::array<double, 6> u = Eq3Regressors(pads[r]);
    int c = 0;
    for (int k = order == ModelOrder::kQuadratic ? 0 : 3; k < 6; ++k) x(r, c++) = u[k];
    x(r, c) = 1.0;
    y(r) = pep[r];
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x);
  if (qr.rank() < cols) {
    return Error{"the PAD values do not determine the " + std::to_string(cols) +
                 " coefficients (rank " + std::to_string(qr.rank()) +
                 "): they need more variety in P, A and D"};
  }
  const Eigen::VectorXd beta = qr.solve(y);
  PadPepCoefficients out;
  int c = 0;
  if (order == ModelOrder::kQuadratic) {
    for (int k = 0; k < 3; ++k) out.a[k] = beta(c++);
  }
  for (int k = 0; k < 3; ++k) out.b[k] = beta(c++);
  out.d = beta(c);
  out.residual_sd = std::sqrt((x.topRows(n) * beta - y.head(n)).squaredNorm() / n);
  return out;
}

Expected<PadPepModel> FitPadPepModel(const std::vector<PadPepSample>& samples,
                                     ModelOrder order, double min_residual_sd,
                                     double quadratic_ridge) {
  PADFACE_CHECK(min_residual_sd > 0, "min_residual_sd must be positive");
  std::vector<Pad> pads;
  for (const PadPepSample& s : samples) pads.push_back(s.pad);
  PadPepModel model;
  model.order = static_cast<int>(order);
  for (int i = 0; i < kPepCount; ++i) {
    std::vector<double> y;
    for (const PadPepSample& s : samples) y.push_back(s.peps[PepAt(i)]);
    auto c = FitPep(pads, y, order, quadratic_ridge);
    if (!c) return Error{"PEP " + std::string(Info(PepAt(i)).code) + ": " + c.error().message};
    c->residual_sd = std::max(c->residual_sd, min_residual_sd);
    model.by_pep[i] = *c;
  }
  return model;
}

double PearsonCorrelation(const std::vector<double>& x, const std::vector<double>& y) {
  PADFACE_CHECK(x.size() == y.size() && x.size() >= 2, "Pearson needs equal sizes >= 2");
  const double n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (sxx <= 0 || syy <= 0) return std::numeric_limits<double>::quiet_NaN();
  return sxy / std::sqrt(sxx * syy);
}

void SeededShuffle(std::vector<size_t>* v, uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (size_t i = v->size(); i > 1; --i) {
    const size_t j = static_cast<size_t>(rng() % i);
    std::swap((*v)[i - 1], (*v)[j]);
  }
}

Expected<std::vector<std::vector<size_t>>> GroupedKFold(
    const std::vector<std::string>& groups, int k, uint64_t seed) {
  PADFACE_CHECK(k >= 2, "GroupedKFold needs k >= 2");
  std::map<std::string, std::vector<size_t>> by_group;
  for (size_t i = 0; i < groups.size(); ++i) by_group[groups[i]].push_back(i);
  std::vector<std::vector<size_t>> folds(k);
  uint64_t salt = 0;
  for (auto& [name, rows] : by_group) {
    if (static_cast<int>(rows.size()) < k) {
      return Error{"group '" + name + "' has " + std::to_string(rows.size()) +
                   " rows, fewer than the " + std::to_string(k) +
                   " folds that must each cover it"};
    }
    SeededShuffle(&rows, seed + 0x9E3779B97F4A7C15ull * ++salt);
    const size_t offset = static_cast<size_t>(
        std::mt19937_64(seed ^ (salt * 0xBF58476D1CE4E5B9ull))() % static_cast<uint64_t>(k));
    for (size_t j = 0; j < rows.size(); ++j) folds[(j + offset) % k].push_back(rows[j]);
  }
  for (auto& f : folds) std::sort(f.begin(), f.end());
  return folds;
}

Expected<std::vector<PadPepSample>> ReadPadPepSamples(const std::string& path) {
  auto table = CsvTable::Load(path);
  if (!table) return table.error();
  return SamplesFromTable(*table);
}

Expected<std::vector<PadPepSample>> SamplesFromTable(const CsvTable& t) {
  const CsvTable* table = &t;
  const std::string& path = t.origin();
  auto col = [&](const char* a, const char* b = nullptr) {
    auto c = table->Column(a);
    if (!c && b) c = table->Column(b);
    return c;
  };
  const auto cp = col("P"), ca = col("A"), cd = col("D");
  if (!cp || !ca || !cd) return Error{path + ": needs columns P, A and D"};
  std::array<size_t, kPepCount> pep_cols{};
  for (int i = 0; i < kPepCount; ++i) {
    auto c = table->Column(std::string(Info(PepAt(i)).code));
    if (!c) return Error{path + ": missing PEP column " + std::string(Info(PepAt(i)).code)};
    pep_cols[i] = *c;
  }
  const auto cname = col("name", "image"), csub = col("subject"),
             clabel = col("expression", "label");
  std::vector<PadPepSample> out;
  for (size_t r = 0; r < table->rows(); ++r) {
    PadPepSample s;
    const std::string where = path + ":" + std::to_string(table->LineOf(r));
    const size_t pad_cols[3] = {*cp, *ca, *cd};
    for (int k = 0; k < 3; ++k) {
      auto v = ParseDouble(table->At(r, pad_cols[k]));
      if (!v) return Error{where + ": " + table->header()[pad_cols[k]] + ": " + v.error().message};
      s.pad[k] = *v;
    }
    // An absurd PAD (1e300) would only surface later as "rank 0" in the fit.
    if (!s.pad.InUnitBox())
      return Error{where + ": P, A, D must lie in [-1, 1], got " + table->At(r, *cp) + ", " +
                   table->At(r, *ca) + ", " + table->At(r, *cd)};
    for (int i = 0; i < kPepCount; ++i) {
      auto v = ParseDouble(table->At(r, pep_cols[i]));
      if (!v) return Error{where + ": PEP " + std::string(Info(PepAt(i)).code) + ": " + v.error().message};
      s.peps[PepAt(i)] = *v;
    }
    if (cname) s.name = table->At(r, *cname);
    if (csub) s.subject = table->At(r, *csub);
    if (clabel) s.label = table->At(r, *clabel);
    out.push_back(std::move(s));
  }
  if (out.empty()) return Error{path + ": no data rows"};
  return out;
}

}  // namespace padface::inverse
