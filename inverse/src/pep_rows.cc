#include "padface/inverse/pep_rows.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <array>
#include <memory>
#include <cctype>
#include <cmath>
#include <string>
#include <vector>

#include "padface/core/frame_columns.h"
#include "padface/core/text.h"

namespace padface::inverse {

Expected<PepRows> ParsePepRows(const CsvTable& table, bool allow_extra_columns) {
  const std::vector<std::string>& header = table.header();
  const std::string& origin = table.origin();
  std::optional<size_t> frame_col, time_col, track_col, state_col, neutral_col;
  std::array<std::optional<size_t>, kPepCount> value_col, conf_col, share_col;
  std::array<std::optional<size_t>, kPepCount * kPepCount> corr_col;  // i < j
  PepRows out;
  for (size_t c = 0; c < header.size(); ++c) {
    const std::string& name = header[c];
    const std::string lower = ToLower(name);
    auto dup = [&](const std::string& what) {
      return Error{origin + ": header: column '" + name + "': duplicate " + what};
    };
    // A per-PEP column "<prefix><PEP code>" (conf_, nshare_): its slot in
    // `cols`, or the error naming the column.
    auto per_pep = [&](const std::string& prefix, const std::string& what,
                       std::array<std::optional<size_t>, kPepCount>* cols) -> std::optional<Error> {
      const std::string code = name.substr(prefix.size());
      const std::optional<PepId> id = PepFromCode(code);
      if (!id) {
        return Error{origin + ": header: column '" + name + "': no PEP code '" + code + "' (expected " +
                     prefix + "1.1L ... " + prefix + "4.2)"};
      }
      if ((*cols)[Index(*id)]) return dup(what + " of PEP " + std::string(Info(*id).code));
      (*cols)[Index(*id)] = c;
      return std::nullopt;
    };
    if (lower == "frame") {
      if (frame_col) return dup("frame column");
      frame_col = c;
    } else if (lower == "timestamp") {
      if (time_col) return dup("timestamp column");
      time_col = c;
    } else if (lower == "state") {
      state_col = c;
    } else if (lower == "neutral_mode") {
      if (neutral_col) return dup("neutral_mode column");
      neutral_col = c;
      out.has_neutral_mode = true;
    } else if (lower == "tracking_ok") {
      if (track_col) return dup("tracking_ok column");
      track_col = c;
    } else if (lower.rfind("nshare_", 0) == 0) {
      if (auto e = per_pep("nshare_", "neutral share", &share_col)) return *e;
    } else if (lower.rfind("ncorr_", 0) == 0) {
      const std::string rest = name.substr(6);
      const size_t cut = rest.find('_');
      const std::optional<PepId> a =
          cut == std::string::npos ? std::nullopt : PepFromCode(rest.substr(0, cut));
      const std::optional<PepId> b =
          cut == std::string::npos ? std::nullopt : PepFromCode(rest.substr(cut + 1));
      if (!a || !b || *a == *b) {
        return Error{origin + ": header: column '" + name +
                     "': expected ncorr_CODE_CODE of two different PEPs (e.g. ncorr_1.1L_1.1R)"};
      }
      const int i = std::min(Index(*a), Index(*b)), j = std::max(Index(*a), Index(*b));
      if (corr_col[i * kPepCount + j]) return dup("correlation of that pair");
      corr_col[i * kPepCount + j] = c;
    } else if (lower.rfind("conf_", 0) == 0) {
      if (auto e = per_pep("conf_", "confidence", &conf_col)) return *e;
    } else if (const std::optional<PepId> id = PepFromCode(name)) {
      if (value_col[Index(*id)]) return dup("PEP " + std::string(Info(*id).code));
      value_col[Index(*id)] = c;
      out.pep_columns.push_back(*id);
    }  // any other name: CheckFrameColumns below
  }
  // The correlated-noise columns are a database table's (db build
  // --neutral-noise-full-covariance), read with its other extra columns.
  if (!allow_extra_columns) {
    for (size_t c = 0; c < header.size(); ++c) {
      const std::string lower = ToLower(header[c]);
      if (lower.rfind("nshare_", 0) == 0 || lower.rfind("ncorr_", 0) == 0) {
        return Error{origin + ": header: column '" + header[c] +
                     "': a correlated-noise column of `db build --neutral-noise-full-covariance`; "
                     "read with the database's extra columns (`db evaluate`, or `estimate "
                     "--ignore-extra-columns`, which then uses it)"};
      }
    }
  }
  // After the PEP-specific messages above: any other unknown or misspelt name.
  if (Status s = CheckFrameColumns(table, allow_extra_columns); !s) return s.error();
  if (out.pep_columns.empty()) {
    return Error{origin + ": header: no PEP column (expected some of 1.1L, 1.1R, ..., 4.2)"};
  }
  for (int i = 0; i < kPepCount; ++i) {
    if (conf_col[i] && !value_col[i]) {
      return Error{origin + ": header: column '" + header[*conf_col[i]] +
                   "': confidence of a PEP without a value column"};
    }
  }
  out.has_frame = frame_col.has_value();
  out.has_timestamp = time_col.has_value();
  out.rows.reserve(table.rows());
  for (size_t r = 0; r < table.rows(); ++r) {
    const std::string where = origin + ":" + std::to_string(table.LineOf(r)) + ": column '";
    auto fail = [&](size_t col, const std::string& what) {
      return Error{where + header[col] + "': " + what};
    };
    PepRow row;
    row.line = table.LineOf(r);
    if (frame_col) {
      auto v = ParseInt(table.At(r, *frame_col));
      if (!v)
        return fail(*frame_col, "frame must be an integer, got '" + table.At(r, *frame_col) + "'");
      row.frame = *v;
    }
    if (time_col) {
      auto v = ParseDouble(table.At(r, *time_col));
      if (!v)
        return fail(*time_col, "timestamp must be a number of seconds: " + v.error().message);
      row.timestamp_s = *v;
    }
    if (neutral_col) row.neutral_mode = ToLower(table.At(r, *neutral_col));
    if (!track_col && state_col) {
      row.tracking_ok = table.At(r, *state_col) != "lost";  // track / analyze output
    }
    if (track_col) {
      const std::string t = ToLower(table.At(r, *track_col));
      if (t == "1" || t == "true") {
        row.tracking_ok = true;
      } else if (t == "0" || t == "false") {
        row.tracking_ok = false;
      } else {
        return fail(*track_col,
                    "tracking_ok must be 1 or 0, got '" + table.At(r, *track_col) + "'");
      }
    }
    for (int i = 0; i < kPepCount; ++i) {
      if (!value_col[i]) continue;
      const std::string& cell = table.At(r, *value_col[i]);
      if (cell.empty()) continue;  // missing
      auto v = ParseDouble(cell);
      if (!v) return fail(*value_col[i], "PEP value must be a number: " + v.error().message);
      if (!(std::abs(*v) <= 1.0)) {
        return fail(*value_col[i], "PEP value must be in [-1, 1], got " + cell);
      }
      double conf = 1.0;
      if (conf_col[i]) {
        const std::string& cc = table.At(r, *conf_col[i]);
        auto c = ParseDouble(cc);
        if (!c) return fail(*conf_col[i], "confidence must be a number: " + c.error().message);
        if (!(*c >= 0.0 && *c <= 1.0)) {
          return fail(*conf_col[i], "confidence must be in [0, 1], got " + cc);
        }
        conf = *c;
      }
      row.observation.value[PepAt(i)] = *v;
      row.observation.confidence[PepAt(i)] = conf;
    }
    // The correlated noise (PepNoiseCorrelation), where the row has a share.
    if (std::any_of(share_col.begin(), share_col.end(), [&](const auto& col) {
          return col && !table.At(r, *col).empty();
        })) {
      auto n = std::make_shared<PepNoiseCorrelation>();
      for (int i = 0; i < kPepCount; ++i) n->correlation[i * kPepCount + i] = 1.0;
      for (int i = 0; i < kPepCount; ++i) {
        if (!share_col[i] || table.At(r, *share_col[i]).empty()) continue;
        auto v = ParseDouble(table.At(r, *share_col[i]));
        if (!v || !(*v >= 0.0 && *v < 1.0)) {
          return fail(*share_col[i], "neutral share must be a number in [0, 1), got '" +
                                         table.At(r, *share_col[i]) + "'");
        }
        n->share[PepAt(i)] = *v;
      }
      for (int i = 0; i < kPepCount; ++i) {
        for (int j = i + 1; j < kPepCount; ++j) {
          const auto& col = corr_col[i * kPepCount + j];
          if (!col || table.At(r, *col).empty()) continue;
          auto v = ParseDouble(table.At(r, *col));
          if (!v || !(std::abs(*v) <= 1.0)) {
            return fail(*col, "correlation must be a number in [-1, 1], got '" +
                                  table.At(r, *col) + "'");
          }
          n->correlation[i * kPepCount + j] = n->correlation[j * kPepCount + i] = *v;
        }
      }
      // A covariance: the PEPs' noise in z units, 1 - s_i on the diagonal
      // plus sqrt(s_i s_j) R_ij, must be positive definite (each cell in
      // range is not enough: three PEPs' correlations 1, 1, -1 are
      // impossible together).
      std::vector<int> shared;
      for (int i = 0; i < kPepCount; ++i) {
        if (n->share[PepAt(i)] > 0.0) shared.push_back(i);
      }
      const int m = static_cast<int>(shared.size());
      Eigen::MatrixXd c(m, m);
      for (int a = 0; a < m; ++a) {
        for (int b = 0; b < m; ++b) {
          const double sa = n->share[PepAt(shared[a])], sb = n->share[PepAt(shared[b])];
          c(a, b) = a == b ? 1.0
                           : std::sqrt(sa * sb) * n->correlation[shared[a] * kPepCount + shared[b]];
        }
      }
      if (m > 0 && Eigen::LLT<Eigen::MatrixXd>(c).info() != Eigen::Success) {
        return fail(*share_col[shared[0]],
                    "the row's nshare_ / ncorr_ columns do not form a covariance (not positive "
                    "definite: some correlations are impossible together)");
      }
      row.observation.correlated_noise = std::move(n);
    }
    out.rows.push_back(row);
  }
  return out;
}

}  // namespace padface::inverse
