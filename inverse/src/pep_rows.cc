#include "padface/inverse/pep_rows.h"

#include <array>
#include <cctype>
#include <cmath>
#include <string>

#include "padface/core/frame_columns.h"
#include "padface/core/text.h"

namespace padface::inverse {

Expected<PepRows> ParsePepRows(const CsvTable& table, bool allow_extra_columns) {
  const std::vector<std::string>& header = table.header();
  const std::string& origin = table.origin();
  std::optional<size_t> frame_col, time_col, track_col, state_col, neutral_col;
  std::array<std::optional<size_t>, kPepCount> value_col, conf_col;
  PepRows out;
  for (size_t c = 0; c < header.size(); ++c) {
    const std::string& name = header[c];
    const std::string lower = ToLower(name);
    auto dup = [&](const std::string& what) {
      return Error{origin + ": header: column '" + name + "': duplicate " + what};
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
    } else if (lower.rfind("conf_", 0) == 0) {
      const std::optional<PepId> id = PepFromCode(name.substr(5));
      if (!id) {
        return Error{origin + ": header: column '" + name + "': no PEP code '" + name.substr(5) +
                     "' (expected conf_1.1L ... conf_4.2)"};
      }
      if (conf_col[Index(*id)]) return dup("confidence of PEP " + std::string(Info(*id).code));
      conf_col[Index(*id)] = c;
    } else if (const std::optional<PepId> id = PepFromCode(name)) {
      if (value_col[Index(*id)]) return dup("PEP " + std::string(Info(*id).code));
      value_col[Index(*id)] = c;
      out.pep_columns.push_back(*id);
    }  // any other name: CheckFrameColumns below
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
    out.rows.push_back(row);
  }
  return out;
}

}  // namespace padface::inverse
