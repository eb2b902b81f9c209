#pragma once
// MPEG-4 low-level Facial Animation Parameters (FAPs 1-68).
//
// WHAT THIS REPRESENTS: FapInfo is one row of the FAP table of ISO/IEC
// 14496-2 as reconstructed in shared/reference/mpeg4-pad-reference.md
// section 1.2 (names from visage|SDK, units/directions/FDPs from Greta and
// XFace). Faps holds one value per FAP, in that FAP's own unit (a multiple of
// the face's FAPU), indexed by FAP number 1..68.
//
// Coordinate frame of `direction`: the MPEG-4 neutral-face frame, right
// handed: +x toward the face's own left (image right in a frontal view),
// +y up (image -y), +z forward out of the face toward the viewer.
// For translation FAPs `direction` is the unit motion of the FDP for a
// positive value. For rotation FAPs it is the rotation axis: a positive value
// rotates by value * AU radians, right-handed, about that axis.
//
// THREAD SAFETY: the table is immutable; Faps is a plain value type.

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "padface/core/fapu.h"
#include "padface/core/status.h"

namespace padface {

inline constexpr int kFapCount = 68;

enum class FapMotion { kTranslation, kRotation, kOther };

struct FapInfo {
  int number = 0;             // 1..68
  std::string_view name;      // e.g. "raise_b_midlip"
  std::string_view meaning;   // short description
  FapuKind unit = FapuKind::kNone;
  bool bidirectional = true;  // false: only positive values are meaningful
  FapMotion motion = FapMotion::kOther;
  std::array<int, 3> direction = {0, 0, 0};  // see the frame note above
  int group = 0;              // FDP group, 1..10
  std::string_view fdp;       // feature point moved, e.g. "2.3"
  int mirror = 0;             // the other side's FAP, 0 if none / central
};

// Row of FAP `number`. Requires 1 <= number <= 68.
const FapInfo& FapTable(int number);
// Looks a FAP up by its MPEG-4 name ("open_jaw").
std::optional<int> FapFromName(std::string_view name);

// One value per FAP, zero by default.
class Faps {
 public:
  // Requires 1 <= n <= 68.
  double& operator[](int n);
  double operator[](int n) const;
  // Number of FAPs with a non-zero value.
  int NonZeroCount() const;

 private:
  std::array<double, kFapCount + 1> v_{};  // index 0 unused
};

// Parses "3=400,33=200" (FAP number = value, finite) into a Faps (others
// zero); fails naming the bad item.
Expected<Faps> ParseFapAssignments(const std::string& text);

}  // namespace padface
