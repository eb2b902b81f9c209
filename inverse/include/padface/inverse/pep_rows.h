#pragma once
// Rows of observed PEPs from a CSV table: the input of `padface estimate`.
//
// FORMAT (one header row, then one row per frame; '#' lines are comments):
//   frame        optional; an integer frame number
//   timestamp    optional; seconds (any origin), strictly increasing
//   tracking_ok  optional; 1 or 0 (also true/false); 0 = face lost, PEPs ignored
//   state        optional (track / analyze output); without tracking_ok,
//                "lost" means tracking_ok 0
//   neutral_mode optional (track / analyze output): given, calibrating or
//                stranger, what the PEPs were measured against
//   1.1L ... 4.2 the PEP values, one column per PEP code (PepFromCode
//                spelling); at least one. Each in [-1, 1]; an empty cell, or a
//                PEP without a column, is a missing observation (confidence 0).
//   conf_1.1L .. optional confidence of that PEP, in [0, 1]; needs the PEP's
//                column. Without it a present value has confidence 1.
//   nshare_1.1L ..  optional (db build with --neutral-noise-full-covariance):
//   ncorr_1.1L_1.1R the correlated noise of the row's PEPs (peps.h,
//                PepNoiseCorrelation): each PEP's share in [0, 1), each pair's
//                correlation in [-1, 1] (either order; an empty cell is 0);
//                a row with no share has none; the row's shares and
//                correlations must form a covariance (positive definite).
//                Read only with allow_extra_columns (a database table's
//                columns); otherwise refused by name.
// Other columns of the per-frame schema (padface/core/frame_columns.h: P, A,
// D, state, ...) are read past, so `track` and `analyze` output is accepted;
// a column outside it is refused (a misspelt conf_ or timestamp would
// otherwise silently give confidence 1 or no times) unless
// allow_extra_columns (a database table's per-image columns).
//
// Errors name the file, the line and the column.
// THREAD SAFETY: pure functions.

#include <optional>
#include <string>
#include <vector>

#include "padface/core/csv.h"
#include "padface/core/peps.h"
#include "padface/core/status.h"

namespace padface::inverse {

struct PepRow {
  size_t line = 0;                    // line in the file
  std::optional<long> frame;          // when the table has a frame column
  std::optional<double> timestamp_s;  // when the table has a timestamp column
  bool tracking_ok = true;
  // The neutral_mode cell when the table has that column (any text; the
  // commands write given, calibrating or stranger), else empty.
  std::string neutral_mode;
  PepObservation observation;  // confidence 0 = missing
};

struct PepRows {
  bool has_frame = false;
  bool has_timestamp = false;
  bool has_neutral_mode = false;
  std::vector<PepId> pep_columns;  // PEPs with a column, in file order
  std::vector<PepRow> rows;
};

Expected<PepRows> ParsePepRows(const CsvTable& table, bool allow_extra_columns = false);

}  // namespace padface::inverse
