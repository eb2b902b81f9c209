#include "padface/core/csv.h"

#include "padface/core/io.h"
#include "padface/core/text.h"

namespace padface {
namespace {

// Splits one logical line into fields; returns false on an unterminated quote.
bool SplitCsvLine(const std::string& line, std::vector<std::string>* out) {
  out->clear();
  std::string field;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out->push_back(Trim(field));
      field.clear();
    } else {
      field += c;
    }
  }
  out->push_back(Trim(field));
  return !quoted;
}

}  // namespace

Expected<CsvTable> CsvTable::Parse(const std::string& text, const std::string& origin) {
  CsvTable t;
  t.origin_ = origin;
  size_t start = 0, line_no = 0;
  std::vector<std::string> fields;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (Trim(line).empty() || line[0] == '#') {
      if (end == text.size()) break;
      continue;
    }
    if (!SplitCsvLine(line, &fields)) {
      return Error{origin + ":" + std::to_string(line_no) + ": unterminated quote"};
    }
    if (t.header_.empty()) {
      t.header_ = fields;
    } else {
      if (fields.size() != t.header_.size()) {
        return Error{origin + ":" + std::to_string(line_no) + ": expected " +
                     std::to_string(t.header_.size()) + " fields (as in the header), got " +
                     std::to_string(fields.size())};
      }
      t.rows_.push_back(fields);
      t.lines_.push_back(line_no);
    }
    if (end == text.size()) break;
  }
  if (t.header_.empty()) return Error{origin + ": empty CSV file (no header)"};
  return t;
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
  if (field.find_first_of(",\"\n") == std::string::npos) return field;
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace padface
