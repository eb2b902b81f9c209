#pragma once
// Pad: an emotional state in Mehrabian's Pleasure-Arousal-Dominance space.
//
// WHAT THIS REPRESENTS: three scalars, each nominally in [-1, 1]:
//   p  pleasure (+) vs displeasure (-)
//   a  arousal (+) vs non-arousal (-)
//   d  dominance (+) vs submissiveness (-)
// (Zhang et al., ACII 2007, section 1; Mehrabian 1996.)
// THREAD SAFETY: a plain value type.

#include <cmath>
#include <string>

#include "padface/core/status.h"

namespace padface {

struct Pad {
  double p = 0.0;
  double a = 0.0;
  double d = 0.0;

  double operator[](int i) const { return i == 0 ? p : (i == 1 ? a : d); }
  double& operator[](int i) { return i == 0 ? p : (i == 1 ? a : d); }
  bool IsFinite() const {
    return std::isfinite(p) && std::isfinite(a) && std::isfinite(d);
  }
  // Each component in [-1, 1] (and finite).
  bool InUnitBox() const {
    return IsFinite() && std::abs(p) <= 1.0 && std::abs(a) <= 1.0 &&
           std::abs(d) <= 1.0;
  }
};

inline double Distance(const Pad& x, const Pad& y) {
  return std::sqrt((x.p - y.p) * (x.p - y.p) + (x.a - y.a) * (x.a - y.a) +
                   (x.d - y.d) * (x.d - y.d));
}

// Parses "P,A,D" (three comma-separated finite numbers, spaces allowed).
Expected<Pad> ParsePad(const std::string& text);

// "0.55 0.24 0.28" with the given number of decimals.
std::string FormatPad(const Pad& pad, int decimals = 2);

}  // namespace padface
