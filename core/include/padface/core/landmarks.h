#pragma once
// Landmarks68: the 68 facial landmarks of the iBUG 300-W layout, 0-based as
// in dlib (reference section 2): 0-16 jaw (8 = chin bottom), 17-21 subject's
// right brow (outer..inner), 22-26 left brow (inner..outer), 27-30 nose
// bridge (30 = tip), 31-35 lower nose (33 = subnasale), 36-41 right eye,
// 42-47 left eye, 48-59 outer lip (48 right corner, 54 left corner), 60-67
// inner lip. "Right/left" are the subject's own.
//
// The coordinate frame is the producer's and must be named where the value
// crosses a boundary (e.g. `landmarks_px`: image pixels, x right, y down).
// THREAD SAFETY: a plain value type.

#include <array>

namespace padface {

struct Point2 {
  double x = 0.0;
  double y = 0.0;
};

inline constexpr int kLandmarkCount = 68;
using Landmarks68 = std::array<Point2, kLandmarkCount>;

}  // namespace padface
