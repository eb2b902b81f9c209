#include "padface/inverse/template_calibration.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/core.h>

#include "padface/core/faps.h"
#include "padface/core/text.h"
#include "padface/inverse/pad_labels.h"

namespace padface {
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
  // Calibrate in PepId order: 1.1 before 1.3 on each side.
  for (const PepInfo& info : PepTable()) {
    const int i = Index(info.id);
    PepFapTemplate& t = out.templates.by_pep[i];
    const bool keep = std::find(o.keep_hand.begin(), o.keep_hand.end(), info.code) != o.keep_hand.end();
    if (keep || !fap.count(t.key_fap)) {
      t.source = "hand";
      out.notes.push_back(fmt::format("{}: hand values kept ({})", info.code,
                                      keep ? "not exercised or not visible in 2D"
                                           : "key FAP F" + std::to_string(t.key_fap) + " not observed"));
      continue;
    }
    // Per row, the group's observed FAP vector; for 1.3, minus its projection
    // on the same side's calibrated 1.1 direction.
    std::vector<int> group;
    for (int f : info.group) {
      if (f != 0 && fap.count(f)) group.push_back(f);
    }
    std::map<int, std::vector<double>> values;
    for (int f : group) values[f] = fap[f];
    const bool slant = info.id == PepId::k1_3L || info.id == PepId::k1_3R;
    if (slant) {
      const PepId raise = info.id == PepId::k1_3L ? PepId::k1_1L : PepId::k1_1R;
      const PepFapTemplate& rt = out.templates.by_pep[Index(raise)];
      std::map<int, double> dir{{rt.key_fap, 1.0}};
      for (const FapAlpha& a : rt.alphas) dir[a.fap] = a.alpha;
      double norm2 = 0;
      for (int f : group) norm2 += dir.count(f) ? dir[f] * dir[f] : 0.0;
      for (size_t r = 0; r < db.rows(); ++r) {
        double dot = 0;
        for (int f : group) dot += dir.count(f) ? dir[f] * fap[f][r] : 0.0;
        for (int f : group) values[f][r] -= norm2 > 0 && dir.count(f) ? dot / norm2 * dir[f] : 0.0;
      }
    }
    std::vector<double> key_abs;
    for (size_t r = 0; r < db.rows(); ++r) {
      if (expressive[r] && std::isfinite(values[t.key_fap][r])) key_abs.push_back(std::abs(values[t.key_fap][r]));
    }
    const double spread = key_abs.size() >= static_cast<size_t>(o.min_images) ? Quantile(key_abs, o.quantile) : 0.0;
    if (!(spread > 0)) {
      t.source = "hand";
      out.notes.push_back(fmt::format("{}: hand values kept (F{} has no usable spread)", info.code, t.key_fap));
      continue;
    }
    const double hand_fmax = t.fmax;
    t.fmax = std::copysign(spread, hand_fmax);
    std::string alphas;
    for (FapAlpha& a : t.alphas) {
      if (!values.count(a.fap)) {
        alphas += fmt::format(" F{} {:.2f} (hand)", a.fap, a.alpha);
        continue;
      }
      double sxy = 0, sxx = 0;
      for (size_t r = 0; r < db.rows(); ++r) {
        const double x = values[t.key_fap][r], y = values[a.fap][r];
        if (std::isfinite(x) && std::isfinite(y)) {
          sxy += x * y;
          sxx += x * x;
        }
      }
      if (sxx > 0) a.alpha = std::clamp(sxy / sxx, -1.0, 1.0);
      alphas += fmt::format(" F{} {:.2f}", a.fap, a.alpha);
    }
    t.source = "calibrated";
    out.notes.push_back(fmt::format("{}: fmax {:.1f} -> {:.1f} {} (from {} expressive images{}); alpha:{}",
                                    info.code, hand_fmax, t.fmax, FapuName(FapTable(t.key_fap).unit),
                                    key_abs.size(), slant ? ", raise projected out" : "",
                                    alphas.empty() ? " none" : alphas));
  }
  return out;
}

}  // namespace padface
