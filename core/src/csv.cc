#include "padface/core/csv.h"

#include "padface/core/io.h"
#include "padface/core/text.h"

namespace padface {

Expected<CsvTable> CsvTable::Parse(const std::string& text_in, const std::string& origin) {
  CsvTable t;
  t.origin_ = origin;
  std::string_view text(text_in);
  // A UTF-8 byte order mark (spreadsheet exports) is not part of the first name.
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  // One record at a time: fields split on commas, records on LF, CRLF or CR;
  // a quoted field may hold commas, quotes ("") and line breaks.
  size_t i = 0, line_no = 1;
  std::vector<std::string> fields;
  std::string field;
  while (i < text.size()) {
    const size_t record_line = line_no;
    if (text[i] == '#') {  // a comment line
      while (i < text.size() && text[i] != '\n' && text[i] != '\r') ++i;
      if (i < text.size() && text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      ++i;
      ++line_no;
      continue;
    }
    fields.clear();
    field.clear();
    bool quoted = false, was_quoted = false, record_end = false;
    size_t quote_line = 0;
    while (i < text.size() && !record_end) {
      const char c = text[i++];
      if (quoted) {
        if (c == '"') {
          if (i < text.size() && text[i] == '"') {
            field += '"';
            ++i;
          } else {
            quoted = false;
          }
        } else {
          if (c == '\n' || (c == '\r' && !(i < text.size() && text[i] == '\n'))) ++line_no;
          field += c;
        }
      } else if (c == '"') {
        if (!Trim(field).empty()) {
          return Error{origin + ":" + std::to_string(line_no) + ": column " +
                       std::to_string(fields.size() + 1) +
                       ": a quote inside an unquoted field (quote the whole field)"};
        }
        field.clear();
        quoted = was_quoted = true;
        quote_line = line_no;
      } else if (c == ',') {
        fields.push_back(was_quoted ? field : Trim(field));
        field.clear();
        was_quoted = false;
      } else if (c == '\n' || c == '\r') {
        if (c == '\r' && i < text.size() && text[i] == '\n') ++i;
        ++line_no;
        record_end = true;
      } else {
        field += c;
      }
    }
    if (quoted) {
      return Error{origin + ":" + std::to_string(quote_line) + ": column " +
                   std::to_string(fields.size() + 1) +
                   ": a quoted field is never closed (a missing '\"')"};
    }
    fields.push_back(was_quoted ? field : Trim(field));
    if (fields.size() == 1 && !was_quoted && fields[0].empty()) continue;  // a blank line
    if (t.header_.empty()) {
      t.header_ = fields;
      continue;
    }
    if (fields.size() != t.header_.size()) {
      return Error{origin + ":" + std::to_string(record_line) + ": expected " +
                   std::to_string(t.header_.size()) + " fields (as in the header), got " +
                   std::to_string(fields.size())};
    }
    t.rows_.push_back(fields);
    t.lines_.push_back(record_line);
  }
  if (t.header_.empty()) return Error{origin + ": empty CSV file (no header)"};
  return t;
}

std::string CsvTable::Where(size_t row, size_t col) const {
  return origin_ + ":" + std::to_string(lines_[row]) + ": column " + std::to_string(col + 1) +
         " '" + header_[col] + "'";
}

Expected<double> CsvTable::Number(size_t row, size_t col) const {
  auto v = ParseDouble(rows_[row][col]);
  if (!v) return Error{Where(row, col) + ": " + v.error().message};
  return *v;
}

Expected<CsvTable> CsvTable::Load(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return text.error();
  return Parse(*text, path);
}

std::optional<size_t> CsvTable::Column(const std::string& name) const {
  for (size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == name) return i;
  }
  return std::nullopt;
}

std::string CsvField(const std::string& field) {
  if (field.find_first_of(",\"\n\r") == std::string::npos && Trim(field) == field) return field;
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace padface
