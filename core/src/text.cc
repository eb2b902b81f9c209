#include "padface/core/text.h"

#include <cctype>
#include <cerrno>
#include <cmath>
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
  if (end != s.c_str() + s.size() || errno == ERANGE) {
    return Error{"'" + s + "' is not a number"};
  }
  if (!std::isfinite(v)) return Error{"'" + s + "' is not a finite number"};
  return v;
}

Expected<long> ParseInt(std::string_view text) {
  const std::string s = Trim(text);
  if (s.empty()) return Error{"expected an integer, got an empty string"};
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || errno == ERANGE) {
    return Error{"'" + s + "' is not an integer"};
  }
  return v;
}

}  // namespace padface
