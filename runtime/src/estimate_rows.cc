#include "padface/runtime/estimate_rows.h"

#include <fmt/core.h>

#include "padface/core/csv.h"

namespace padface::runtime {

Expected<std::string> EstimateRowsCsv(const inverse::PepRows& rows, const std::string& path,
                                      const PadPepModel& model, const EstimateRowsOptions& o) {
  inverse::EstimatorOptions eo = o.estimator;
  if (o.category_pep_offsets) eo.use_category_pep_offsets = *o.category_pep_offsets;
  auto estimator = inverse::PadEstimator::Create(model, eo);
  if (!estimator) return estimator.error();
  auto filter = inverse::PadFilter::Create(*estimator, o.filter);
  if (!filter) return filter.error();
  const bool follow_rows = !o.category_pep_offsets && rows.has_neutral_mode;

  std::string out =
      "frame,timestamp,tracking_ok,P,A,D,sigma_P,sigma_A,sigma_D,residual,observed_peps,"
      "outlier_peps,nearest_word\n";
  for (size_t r = 0; r < rows.rows.size(); ++r) {
    const inverse::PepRow& row = rows.rows[r];
    const long frame = row.frame ? *row.frame : static_cast<long>(r);
    const double t = row.timestamp_s ? *row.timestamp_s : static_cast<double>(frame) / o.fps;
    if (follow_rows && row.neutral_mode != "calibrating") {
      const bool on = row.neutral_mode == "given";
      filter->UseCategoryPepOffsets(on);
      estimator->UseCategoryPepOffsets(on);
    }
    inverse::PadEstimate e;
    if (o.filter.temporal) {
      auto u = filter->Update(t, row.observation, row.tracking_ok);
      if (!u) return Error{fmt::format("{}:{}: {}", path, row.line, u.error().message)};
      e = *u;
    } else {
      e = row.tracking_ok ? estimator->Estimate(row.observation)
                          : estimator->Estimate(PepObservation{});
      e.tracking_ok = row.tracking_ok;
    }
    out += fmt::format("{},{:.6f},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{},{},{},{}\n",
                       frame, t, row.tracking_ok ? 1 : 0, e.pad.p, e.pad.a, e.pad.d, e.sigma.p,
                       e.sigma.a, e.sigma.d,
                       e.observed_peps > 0 ? fmt::format("{:.6f}", e.residual_rms) : std::string(),
                       e.observed_peps, e.outlier_peps, CsvField(std::string(e.nearest_word)));
  }
  return out;
}

}  // namespace padface::runtime
