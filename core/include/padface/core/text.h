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
// A number for messages: at most 6 significant digits ("1e+300", not 300
// digits; "nan", "inf" as such).
std::string FormatNumber(double v);
// A numeric option or field: ok when finite and in [lo, hi]; else "NAME: must
// be a finite number in [LO, HI], got V".
Status CheckNumberOption(const std::string& name, double value, double lo, double hi);
// Fails when JSON text nests arrays / objects deeper than `max_depth` (a
// hostile file would otherwise exhaust the stack of recursive code walking
// it), naming `origin` and the byte offset.
Status CheckJsonNesting(std::string_view text, int max_depth, const std::string& origin);
// The nesting every padface JSON file stays well within.
inline constexpr int kMaxJsonNesting = 64;

}  // namespace padface
