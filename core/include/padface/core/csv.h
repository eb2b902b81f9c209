#pragma once
// A small CSV table: a header row naming the columns, then data rows.
// Fields may be double-quoted ("a,b" and "" for a quote). Used for every
// tabular file padface reads (PAD/PEP rows, image lists, ratings).

#include <optional>
#include <string>
#include <vector>

#include "padface/core/status.h"

namespace padface {

class CsvTable {
 public:
  // Parses text; `origin` names the file in messages. Fails on a row whose
  // field count differs from the header's, naming the line.
  static Expected<CsvTable> Parse(const std::string& text, const std::string& origin);
  static Expected<CsvTable> Load(const std::string& path);

  const std::vector<std::string>& header() const { return header_; }
  size_t rows() const { return rows_.size(); }
  std::optional<size_t> Column(const std::string& name) const;
  const std::string& At(size_t row, size_t col) const { return rows_[row][col]; }
  // Line number in the file of data row `row` (for messages).
  size_t LineOf(size_t row) const { return lines_[row]; }
  const std::string& origin() const { return origin_; }

 private:
  std::string origin_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<size_t> lines_;
};

// Quotes a field if it holds a comma, quote or newline.
std::string CsvField(const std::string& field);

}  // namespace padface
