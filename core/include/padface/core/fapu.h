#pragma once
// Fapu: MPEG-4 Facial Animation Parameter Units of one face.
//
// WHAT THIS REPRESENTS: the five distance units of ISO/IEC 14496-2 measured
// on a face's neutral pose, each the reference distance divided by 1024, plus
// the angle unit AU = 1e-5 rad (reference section 1.1):
//   IRISD0 = 3.1.y - 3.3.y  (upper to lower lid; equals the iris diameter)
//   ES0    = 3.5.x - 3.6.x  (pupil to pupil)
//   ENS0   = 3.5.y - 9.15.y (eye line to nose base)
//   MNS0   = 9.15.y - 2.2.y (nose base to inner upper lip middle)
//   MW0    = 8.3.x - 8.4.x  (outer lip corners)
// Distances are in whatever length unit the caller measured (pixels of a
// head-frame image, model units of the avatar mesh); FAP values are unitless
// multiples of these units.
// THREAD SAFETY: a plain value type.

#include <string_view>

#include "padface/core/status.h"

namespace padface {

enum class FapuKind { kIrisd, kEs, kEns, kMns, kMw, kAu, kNone };

std::string_view FapuName(FapuKind kind);

struct Fapu {
  double irisd = 0.0;  // IRISD0 / 1024
  double es = 0.0;     // ES0 / 1024
  double ens = 0.0;    // ENS0 / 1024
  double mns = 0.0;    // MNS0 / 1024
  double mw = 0.0;     // MW0 / 1024
  double au = 1e-5;    // radians per angle unit

  // From the five neutral-face reference distances (not yet divided by 1024).
  // Fails when a distance is not finite and positive.
  static Expected<Fapu> FromReferenceDistances(double irisd0, double es0,
                                               double ens0, double mns0,
                                               double mw0);

  // The size of one unit of `kind`. Requires kind != kNone.
  double Unit(FapuKind kind) const;
};

}  // namespace padface
