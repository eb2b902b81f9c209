#include "padface/core/pad.h"

#include <cstdio>
#include <sstream>
#include <vector>

#include "padface/core/text.h"

namespace padface {

Expected<Pad> ParsePad(const std::string& text) {
  const std::vector<std::string> parts = SplitTrim(text, ',');
  if (parts.size() != 3) {
    return Error{"expected P,A,D (three comma-separated numbers), got '" +
                 text + "'"};
  }
  Pad pad;
  for (int i = 0; i < 3; ++i) {
    auto v = ParseDouble(parts[i]);
    if (!v) {
      return Error{"in PAD '" + text + "': " + v.error().message};
    }
    pad[i] = *v;
  }
  return pad;
}

std::string FormatPad(const Pad& pad, int decimals) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "%.*f %.*f %.*f", decimals, pad.p + 0.0,
                decimals, pad.a + 0.0, decimals, pad.d + 0.0);
  return buf;
}

}  // namespace padface
