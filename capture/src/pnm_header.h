#pragma once
// The Netpbm header's separators, shared by the image codec's reader and the
// frame source's size peek: whitespace and '#' comments (to the end of the
// line) between the magic, the width, the height and the maxval.
#include <cctype>
#include <cstddef>
#include <string_view>

namespace padface::capture::internal {

// Moves *i past whitespace and comments in `b` (to b.size() at most).
inline void SkipPnmSpaceAndComments(std::string_view b, size_t* i) {
  for (;;) {
    while (*i < b.size() && std::isspace(static_cast<unsigned char>(b[*i]))) ++*i;
    if (*i < b.size() && b[*i] == '#') {
      while (*i < b.size() && b[*i] != '\n') ++*i;
      continue;
    }
    return;
  }
}

}  // namespace padface::capture::internal
