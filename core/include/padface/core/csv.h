#pragma once
// A small CSV table: a header row naming the columns, then data rows.
// Fields may be double-quoted ("a,b", "" for a quote, line breaks inside).
// Records end in LF, CRLF or CR; a leading UTF-8 byte order mark is skipped;
// blank lines and lines starting with '#' are skipped. Used for every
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
  // "FILE:LINE: column N 'NAME'", for messages about one cell.
  std::string Where(size_t row, size_t col) const;
  // The cell as a finite number; fails naming file, line and column.
  Expected<double> Number(size_t row, size_t col) const;
  const std::string& origin() const { return origin_; }

 private:
  std::string origin_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<size_t> lines_;
};

// Quotes a field if it holds a comma, quote, line break or edge whitespace.
std::string CsvField(const std::string& field);

}  // namespace padface
