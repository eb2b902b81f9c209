#pragma once
// The per-frame schema: every column a per-frame CSV of padface may hold,
// defined once, with its unit and meaning. Every writer (`track`, `analyze`,
// `replay`, `estimate`, the regression goldens) writes a subset of these
// names, and every reader (`estimate --peps`, `render --trajectory`) checks
// the header against them: an unknown or misspelt column is refused (naming
// the file, the column and the nearest known name) unless the caller allows
// extra columns. The README's per-frame column table is this table.
//
// Families (one entry stands for many columns): "<PEP>" is each of the 18
// PEP codes (1.1L ... 4.2), "conf_<PEP>" its confidence, "lm<i>_x" and
// "lm<i>_y" landmark i of dlib's 68 (0 ... 67).
// THREAD SAFETY: immutable table; pure functions.

#include <string>
#include <string_view>
#include <vector>

#include "padface/core/csv.h"
#include "padface/core/status.h"

namespace padface {

struct FrameColumn {
  std::string_view name;     // the column (or family) name
  std::string_view unit;     // "s", "deg", "mm", "px", "[-1, 1]", "[0, 1]", "-"
  std::string_view meaning;  // one line
};

// Every per-frame column, in the order writers use.
const std::vector<FrameColumn>& FrameColumns();

// The table entry `name` belongs to (a family for PEP, conf_ and landmark
// columns); nullptr when it is not a per-frame column.
const FrameColumn* FindFrameColumn(std::string_view name);

// The writers' column names (PEP codes in PepTable() order).
std::string PepColumn(int pep_index);            // "1.1L"
std::string PepConfidenceColumn(int pep_index);  // "conf_1.1L"

// Checks every header name of `table` is a per-frame column (exact
// spelling) and none repeats. Fails on the first unknown one with
// "FILE: header: column N 'NAME' is not a per-frame column (did you mean
// 'X'?)"; with allow_extra an unknown column passes (a repeat does not).
Status CheckFrameColumns(const CsvTable& table, bool allow_extra);

// The per-frame column table as Markdown (name | unit | meaning), for the
// README.
std::string FrameColumnsMarkdown();

}  // namespace padface
