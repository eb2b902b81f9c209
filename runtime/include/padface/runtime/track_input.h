#pragma once
// One input of `padface track` without its command line: every frame of a
// source through a FaceAnalyzer (tracking, head pose, pupils, neutral, the
// 18 PEPs; no PAD), a CSV row per frame (track_csv.h) to a stream as it is
// made, optionally the overlay video (landmarks, head axes, PEP bars) and a
// calibration window (the first seconds are the neutral face). In
// padface_runtime_render (the overlay draws with OpenCV and encodes).
// THREAD SAFETY: one call per source, analyzer and stream.

#include <functional>
#include <optional>
#include <ostream>
#include <string>

#include "padface/capture/frame_source.h"
#include "padface/core/status.h"
#include "padface/tracking/face_analyzer.h"

namespace padface::runtime {

struct TrackInputOptions {
  std::ostream* csv = nullptr;  // the rows (not the header); flushed every 25 rows
  std::string overlay;          // the overlay video's path; empty: none
  double calibrate_s = 0;       // > 0: the frames before this time are the neutral
  // How the overlay draws the head axes (the analyzer's options).
  tracking::AnalyzerOptions analyzer_options;
  std::function<bool()> stop;   // asked before every frame (may be empty)
  std::function<void(int frames)> on_frame;  // after every frame (e.g. progress)
  // A calibration that could not make a neutral; the message says why.
  // `at_end`: the input ended inside the calibration window (no frame is
  // analysed after it); else the run goes on with the stranger neutral.
  std::function<void(const std::string& why, bool at_end)> on_calibration_failure;
};

struct TrackInputResult {
  int frames = 0;
  int with_face = 0;
  bool stopped = false;        // `stop` ended it
  std::optional<Error> error;  // the source's or the overlay's (named "--overlay: ...")
};

// Every frame of `source` (whose info() says still or video) through
// `analyzer`; the overlay is closed whatever happened (the frames so far
// stay playable). The stream's write errors are the caller's to check.
TrackInputResult TrackInput(capture::FrameSource& source, tracking::FaceAnalyzer& analyzer,
                            const TrackInputOptions& options);

}  // namespace padface::runtime
