#include "padface/core/text.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace padface {

std::string Trim(std::string_view text) {
  size_t b = 0, e = text.size();
  while (b < e && std::isspace(static_cast<unsigned char>(text[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(text[e - 1]))) --e;
  return std::string(text.substr(b, e - b));
}

std::vector<std::string> SplitTrim(std::string_view text, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    size_t pos = text.find(sep, start);
    if (pos == std::string_view::npos) {
      out.push_back(Trim(text.substr(start)));
      break;
    }
    out.push_back(Trim(text.substr(start, pos - start)));
    start = pos + 1;
  }
  return out;
}

std::string ToLower(std::string_view text) {
  std::string s(text);
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

Expected<double> ParseDouble(std::string_view text) {
  const std::string s = Trim(text);
  if (s.empty()) return Error{"expected a number, got an empty string"};
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return Error{"'" + s + "' is not a number"};
  if (!std::isfinite(v)) {
    return Error{"'" + s + "' is " +
                 (errno == ERANGE ? "too large (beyond the range of a double, about 1.8e308)"
                                  : "not a finite number")};
  }
  if (errno == ERANGE && v == 0.0 && s.find_first_of("123456789") != std::string::npos) {
    return Error{"'" + s + "' is too small in magnitude (below the range of a double, about "
                 "2.2e-308): write 0 if zero is meant"};
  }
  return v;
}

Expected<long> ParseInt(std::string_view text) {
  const std::string s = Trim(text);
  if (s.empty()) return Error{"expected an integer, got an empty string"};
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size()) return Error{"'" + s + "' is not an integer"};
  if (errno == ERANGE) return Error{"'" + s + "' is out of the range of integers"};
  return v;
}

std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

Status CheckNumberOption(const std::string& name, double value, double lo, double hi) {
  if (std::isfinite(value) && value >= lo && value <= hi) return Status::Ok();
  return Error{name + ": must be a finite number in [" + FormatNumber(lo) + ", " + FormatNumber(hi) +
               "], got " + FormatNumber(value)};
}

Status CheckJsonNesting(std::string_view text, int max_depth, const std::string& origin) {
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) {
        return Error{origin + ": JSON nested deeper than " + std::to_string(max_depth) +
                     " levels (at byte " + std::to_string(i) + "); not a padface file"};
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return Status::Ok();
}

}  // namespace padface
