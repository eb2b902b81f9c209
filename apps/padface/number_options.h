#pragma once
// Numeric option checks for the CLI (CLI11's Range lets NaN through, since
// every comparison with NaN is false, and prints DBL_MAX in full as the bound
// of PositiveNumber).

#include <cmath>
#include <string>

#include <CLI/CLI.hpp>

#include "padface/core/text.h"

namespace padface::app {

// A finite number in [lo, hi].
inline CLI::Validator FiniteIn(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        auto v = ParseDouble(s);
        if (!v) return v.error().message;
        if (*v < lo || *v > hi)
          return "must be in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "], got " + s;
        return {};
      },
      "in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "]");
}

// A finite number > 0.
inline CLI::Validator FinitePositive() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        auto v = ParseDouble(s);
        if (!v) return v.error().message;
        if (!(*v > 0)) return "must be a number > 0, got " + s;
        return {};
      },
      "> 0");
}

// A finite number >= 0.
inline CLI::Validator FiniteNonNegative() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        auto v = ParseDouble(s);
        if (!v) return v.error().message;
        if (!(*v >= 0)) return "must be a number >= 0, got " + s;
        return {};
      },
      ">= 0");
}

// Adds a finiteness check to every floating-point option of `app` and its
// subcommands (CLI11 names their type FLOAT): "nan", "inf" and "1e400" are
// refused with the option's name before any command runs.
inline void RequireFiniteFloats(CLI::App* app) {
  for (CLI::Option* opt : app->get_options()) {
    if (opt->get_type_name().find("FLOAT") == std::string::npos) continue;
    opt->check(CLI::Validator(
        [](std::string& s) -> std::string {
          auto v = ParseDouble(s);
          return v ? std::string() : v.error().message;
        },
        ""));
  }
  for (CLI::App* sub : app->get_subcommands([](CLI::App*) { return true; }))
    RequireFiniteFloats(sub);
}

}  // namespace padface::app
