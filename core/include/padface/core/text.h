#pragma once
// Small text helpers shared by the parsers of every library.

#include <string>
#include <string_view>
#include <vector>

#include "padface/core/status.h"

namespace padface {

// Splits on `sep` and trims ASCII whitespace from each part. Empty input
// gives one empty part.
std::vector<std::string> SplitTrim(std::string_view text, char sep);
std::string Trim(std::string_view text);
std::string ToLower(std::string_view text);
// A finite double, the whole string consumed; fails with a message quoting it.
Expected<double> ParseDouble(std::string_view text);
// An integer, the whole string consumed.
Expected<long> ParseInt(std::string_view text);

}  // namespace padface
