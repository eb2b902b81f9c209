#include "padface/runtime/track_csv.h"

#include <fmt/core.h>

#include <cmath>

#include "padface/core/frame_columns.h"

namespace padface::runtime {
using tracking::FrameAnalysis;
using tracking::NeutralModeName;
using tracking::TrackStateName;

std::string TrackCsvHeader() {
  std::string h = "frame,timestamp,state,confidence,yaw_deg,pitch_deg,roll_deg,tx_mm,ty_mm,tz_mm";
  for (int i = 0; i < kLandmarkCount; ++i) h += fmt::format(",lm{}_x,lm{}_y", i, i);
  for (int i = 0; i < kPepCount; ++i) h += "," + PepColumn(i);
  for (int i = 0; i < kPepCount; ++i) h += "," + PepConfidenceColumn(i);
  h += ",neutral_mode\n";
  return h;
}

std::string TrackCsvRow(const FrameAnalysis& a) {
  std::string r = fmt::format("{},{:.6f},{},{:.4f}", a.track.frame_index, a.track.timestamp_s,
                              TrackStateName(a.track.state), a.track.confidence);
  if (a.pose) {
    constexpr double kDeg = 180.0 / M_PI;
    r += fmt::format(",{:.3f},{:.3f},{:.3f},{:.2f},{:.2f},{:.2f}", a.pose->yaw_rad * kDeg,
                     a.pose->pitch_rad * kDeg, a.pose->roll_rad * kDeg, a.pose->translation_mm[0],
                     a.pose->translation_mm[1], a.pose->translation_mm[2]);
  } else {
    r += ",,,,,,";
  }
  for (int i = 0; i < kLandmarkCount; ++i) {
    if (a.track.landmarks_px) {
      r += fmt::format(",{:.2f},{:.2f}", (*a.track.landmarks_px)[i].x, (*a.track.landmarks_px)[i].y);
    } else {
      r += ",,";
    }
  }
  for (int i = 0; i < kPepCount; ++i) {
    r += a.has_peps ? fmt::format(",{:.4f}", a.peps.value[PepAt(i)]) : std::string(",");
  }
  for (int i = 0; i < kPepCount; ++i) {
    r += fmt::format(",{:.3f}", a.has_peps ? a.peps.confidence[PepAt(i)] : 0.0);
  }
  r += fmt::format(",{}\n", NeutralModeName(a.neutral_mode));
  return r;
}

}  // namespace padface::runtime
