#pragma once
// `padface calibrate` without its command line: the person's neutral face
// from a few seconds of calm face (a video, a camera, or a folder of images
// of one person), ready to save as a profile (tracking::NeutralProfileJson)
// and give as `--neutral me.neutral.json`.
// THREAD SAFETY: one call per source.

#include <functional>
#include <optional>

#include "padface/capture/frame_source.h"
#include "padface/core/status.h"
#include "padface/tracking/neutral.h"

namespace padface::runtime {

struct CalibrationRun {
  std::optional<tracking::NeutralFace> neutral;  // none: no usable (frontal, tracked) face
  int frames = 0;           // read
  int used = 0;             // with a face and PEPs
  int samples = 0;          // the neutral estimator's calm samples
  double calm_seconds = 0;  // of calm face
};

// Every frame of `source`, up to `limit_s` seconds after its first (all when
// <= 0), through a fresh analyzer whose adaptive neutral gathers the calm
// frames; the images of a folder are separate looks at the person (the
// track is forgotten between them). `stop` (may be empty) is asked before
// every frame and ends the run early (what was gathered counts). Fails with
// the source's error.
Expected<CalibrationRun> CalibrateNeutral(capture::FrameSource& source, double limit_s,
                                          const std::function<bool()>& stop = {});

}  // namespace padface::runtime
