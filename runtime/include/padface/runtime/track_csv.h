#pragma once
// The per-frame CSV of `padface track` (a subset of the per-frame schema,
// padface/core/frame_columns.h; `padface estimate --peps` reads it back):
// frame, timestamp, tracking state and confidence, head pose (degrees, mm),
// the 68 landmarks (pixels), the 18 PEPs and their confidences, the neutral
// mode. Empty cells where there is no face / no PEPs.
// THREAD SAFETY: pure functions.

#include <string>

#include "padface/tracking/face_analyzer.h"

namespace padface::runtime {

// The header line (ends with a newline).
std::string TrackCsvHeader();
// One row (ends with a newline).
std::string TrackCsvRow(const tracking::FrameAnalysis& analysis);

}  // namespace padface::runtime
