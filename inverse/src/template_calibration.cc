#include "padface/inverse/template_calibration.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/core.h>

#include "padface/core/faps.h"
#include "padface/core/text.h"
#include "padface/inverse/pad_labels.h"

namespace padface::inverse {
namespace {

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

}  // namespace

Expected<CalibrationResult> CalibrateTemplates(const CsvTable& db, const PepFapTemplates& hand,
                                               const CalibrationOptions& o) {
  PADFACE_CHECK(o.quantile > 0 && o.quantile < 1, "quantile in (0, 1)");
  auto cexpr = db.Column("expression");
  if (!cexpr) return Error{db.origin() + ": missing column expression"};
  // FAP columns -> values per row (NaN where unparsable or empty).
  std::map<int, std::vector<double>> fap;
  for (int n = 1; n <= kFapCount; ++n) {
    auto c = db.Column("F" + std::to_string(n));
    if (!c) continue;
    std::vector<double> v(db.rows());
    for (size_t r = 0; r < db.rows(); ++r) {
      auto x = ParseDouble(db.At(r, *c));
      v[r] = x ? *x : std::nan("");
    }
    fap[n] = std::move(v);
  }
  std::vector<bool> expressive(db.rows());
  for (size_t r = 0; r < db.rows(); ++r) {
    auto c = CanonicalCategory(db.At(r, *cexpr));
    if (!c) return Error{db.origin() + ":" + std::to_string(db.LineOf(r)) + ": " + c.error().message};
    expressive[r] = *c != "NEU";
  }
  CalibrationResult out;
  out.templates = hand;
  out.templates.description =
      fmt::format("PEP-to-FAP templates calibrated by 'padface db calibrate' on {} ({} images): "
                  "fmax = {:.0f}th percentile of |key FAP| over expressive images, alpha by "
                  "least squares on the key FAP; hand values where noted per PEP",
                  db.origin(), db.rows(), o.quantile * 100);
  // Calibrate in PepId order (1.1 before 1.3). A left/right pair is
  // calibrated once on both sides' images pooled, with the right side's FAPs
  // read through their mirrors, so the result stays symmetric.
  for (const PepInfo& info : PepTable()) {
    const int i = Index(info.id);
    const bool sided = info.mirror != info.id;
    if (sided && info.code.back() == 'R') continue;  // done with its left twin
    PepFapTemplate& t = out.templates.by_pep[i];
    const std::string name = sided ? std::string(info.code.substr(0, info.code.size() - 1)) + "L/R"
                                   : std::string(info.code);
    const bool keep = std::find(o.keep_hand.begin(), o.keep_hand.end(), info.code) != o.keep_hand.end();
    // Sides: the FAP numbers as read for each side (right: mirrored).
    std::vector<std::map<int, int>> sides;  // left-side FAP -> column FAP
    std::map<int, int> left_side;
    for (int f : info.group) {
      if (f != 0) left_side[f] = f;
    }
    sides.push_back(left_side);
    // The mirrored reading: each FAP through its mirror (central ones as
    // they are). For a central PEP whose group holds left/right pairs
    // (3.1, 3.2, 3.4) it pools each pair, so the mouth stays symmetric too.
    std::map<int, int> mirrored;
    bool has_pairs = false;
    for (int f : info.group) {
      if (f == 0) continue;
      const int m = FapTable(f).mirror;
      mirrored[f] = m != 0 ? m : f;
      has_pairs = has_pairs || m != 0;
    }
    if (sided || has_pairs) sides.push_back(mirrored);
    const int key_mirror = FapTable(t.key_fap).mirror;
    bool observed = false;  // on either side (a missing side pools as NaN)
    for (const auto& side : sides) observed = observed || fap.count(side.at(t.key_fap));
    if (keep || !observed) {
      out.notes.push_back(fmt::format("{}: hand values kept ({})", name,
                                      keep ? "not exercised or not visible in 2D"
                                           : "key FAP F" + std::to_string(t.key_fap) + " not observed"));
      continue;
    }
    // Pooled rows: per left-side FAP of the group, the values of every side.
    std::map<int, std::vector<double>> values;
    std::vector<bool> pooled_expressive;
    for (const auto& side : sides) {
      for (const auto& [fl, fc] : side) {
        std::vector<double>& v = values[fl];
        const auto it = fap.find(fc);
        for (size_t r = 0; r < db.rows(); ++r) v.push_back(it == fap.end() ? std::nan("") : it->second[r]);
      }
      pooled_expressive.insert(pooled_expressive.end(), expressive.begin(), expressive.end());
    }
    const size_t n = pooled_expressive.size();
    const bool slant = info.id == PepId::k1_3L;
    if (slant) {
      // Project each brow FAP vector off the calibrated raise direction (1.1L).
      const PepFapTemplate& rt = out.templates.by_pep[Index(PepId::k1_1L)];
      std::map<int, double> dir{{rt.key_fap, 1.0}};
      for (const FapAlpha& a : rt.alphas) dir[a.fap] = a.alpha;
      double norm2 = 0;
      for (const auto& [f, v] : values) norm2 += dir.count(f) ? dir[f] * dir[f] : 0.0;
      for (size_t r = 0; r < n; ++r) {
        double dot = 0;
        for (const auto& [f, v] : values) dot += dir.count(f) && std::isfinite(v[r]) ? dir[f] * v[r] : 0.0;
        for (auto& [f, v] : values) v[r] -= norm2 > 0 && dir.count(f) ? dot / norm2 * dir[f] : 0.0;
      }
    }
    std::vector<double> key_abs;
    for (size_t r = 0; r < n; ++r) {
      if (pooled_expressive[r] && std::isfinite(values[t.key_fap][r])) {
        key_abs.push_back(std::abs(values[t.key_fap][r]));
      }
    }
    const double spread =
        key_abs.size() >= static_cast<size_t>(o.min_images) ? Quantile(key_abs, o.quantile) : 0.0;
    if (!(spread > 0)) {
      out.notes.push_back(fmt::format("{}: hand values kept (F{} has no usable spread)", name, t.key_fap));
      continue;
    }
    const double hand_fmax = t.fmax;
    t.fmax = std::copysign(spread, hand_fmax);
    std::string alphas;
    for (FapAlpha& a : t.alphas) {
      if (!sided && a.fap == key_mirror) {
        // The other corner of a central PEP moves as the key does.
        a.alpha = 1.0;
        alphas += fmt::format(" F{} 1.00 (symmetry)", a.fap);
        continue;
      }
      double sxy = 0, sxx = 0;
      for (size_t r = 0; r < n; ++r) {
        const double x = values[t.key_fap][r], y = values[a.fap][r];
        if (std::isfinite(x) && std::isfinite(y)) {
          sxy += x * y;
          sxx += x * x;
        }
      }
      if (sxx > 0 && sxy != 0) {
        a.alpha = std::clamp(sxy / sxx, -1.0, 1.0);
        alphas += fmt::format(" F{} {:.2f}", a.fap, a.alpha);
      } else {
        alphas += fmt::format(" F{} {:.2f} (hand: not observed)", a.fap, a.alpha);
      }
    }
    if (!sided) {
      // Pooled sums give a pair the same alpha up to rounding; make it exact.
      for (FapAlpha& a : t.alphas) {
        const int m = FapTable(a.fap).mirror;
        for (const FapAlpha& b : t.alphas) {
          if (m != 0 && b.fap == m && m < a.fap) a.alpha = b.alpha;
        }
      }
    }
    t.source = "calibrated";
    if (sided) {
      PepFapTemplate& m = out.templates.by_pep[Index(info.mirror)];
      m.fmax = t.fmax;
      m.source = t.source;
      m.alphas.clear();
      for (const FapAlpha& a : t.alphas) m.alphas.push_back({FapTable(a.fap).mirror, a.alpha});
      std::sort(m.alphas.begin(), m.alphas.end(),
                [](const FapAlpha& x, const FapAlpha& y) { return x.fap < y.fap; });
    }
    out.notes.push_back(fmt::format(
        "{}: fmax {:.1f} -> {:.1f} {} (from {} expressive {}{}); alpha:{}", name, hand_fmax,
        t.fmax, FapuName(FapTable(t.key_fap).unit), key_abs.size(),
        sides.size() > 1 ? "image sides" : "images", slant ? ", raise projected out" : "",
        alphas.empty() ? " none" : alphas));
  }
  return out;
}

}  // namespace padface::inverse
