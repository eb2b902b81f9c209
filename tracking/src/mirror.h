// The iBUG-68 mirror pairs shared by the tracking stage's sources (internal):
// the tracker's mirrored refinement and the stranger model's mirror average.
#pragma once

#include <array>

#include "padface/core/landmarks.h"

namespace padface::tracking::internal {

// The index of each point's mirror image across the face's midline: the jaw,
// brows, nose wings, eyes and lips swap left and right; the midline points
// (chin, nose ridge and tip, lip centres) are their own mirror.
inline const std::array<int, kLandmarkCount>& MirroredLandmarkIndex() {
  static const std::array<int, kLandmarkCount> kMirror = [] {
    std::array<int, kLandmarkCount> m{};
    for (int i = 0; i < kLandmarkCount; ++i) m[i] = i;
    const int pairs[][2] = {{0, 16},  {1, 15},  {2, 14},  {3, 13},  {4, 12},  {5, 11},
                            {6, 10},  {7, 9},   {17, 26}, {18, 25}, {19, 24}, {20, 23},
                            {21, 22}, {31, 35}, {32, 34}, {36, 45}, {37, 44}, {38, 43},
                            {39, 42}, {40, 47}, {41, 46}, {48, 54}, {49, 53}, {50, 52},
                            {55, 59}, {56, 58}, {60, 64}, {61, 63}, {65, 67}};
    for (const auto& p : pairs) {
      m[p[0]] = p[1];
      m[p[1]] = p[0];
    }
    return m;
  }();
  return kMirror;
}

}  // namespace padface::tracking::internal
