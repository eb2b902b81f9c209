#pragma once
// PAD for rows of observed PEPs (`padface estimate`, or any front end with
// a table of PEPs): the inverse of the PAD -> PEP model, one PAD row per
// PEP row, as the per-frame schema's CSV.
// THREAD SAFETY: pure; each call builds its own estimator and filter.

#include <optional>
#include <string>

#include "padface/core/model_files.h"
#include "padface/core/status.h"
#include "padface/inverse/estimator.h"
#include "padface/inverse/pep_rows.h"

namespace padface::runtime {

struct EstimateRowsOptions {
  inverse::EstimatorOptions estimator;  // its use_category_pep_offsets: see below
  // temporal: the rows are one clip in time order and the temporal prior
  // links them (timestamps must increase); otherwise each row alone.
  inverse::PadFilterOptions filter;
  double fps = 30.0;  // timestamps for rows without one: frame / fps
  // The category PEP offsets: unset, they follow each row's neutral_mode
  // (given: on; stranger: off; calibrating: as the row before; a table
  // without the column: the estimator option's setting); set, forced on or
  // off for every row.
  std::optional<bool> category_pep_offsets;
};

// The output CSV, a header and one row per input row:
//   frame,timestamp,tracking_ok,P,A,D,sigma_P,sigma_A,sigma_D,residual,
//   observed_peps,outlier_peps,nearest_word
// frame: the row's, else its index from 0; timestamp: the row's, else
// frame / fps; residual empty where no PEP was observed. Errors (the
// estimator's or the filter's) name `path` and the row's line.
Expected<std::string> EstimateRowsCsv(const inverse::PepRows& rows, const std::string& path,
                                      const PadPepModel& model, const EstimateRowsOptions& options);

}  // namespace padface::runtime
