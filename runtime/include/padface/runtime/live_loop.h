#pragma once
// `padface live` (and its benchmark) over the runtime's puppeteer engine
// (padface/runtime/puppeteer.h: capture / processing / render threads,
// newest frame wins, reconnect, typed requests). This file adds the two
// sinks that need GL, both LiveSinks of that engine (runtime/src/live_loop.cc):
//   - the window (GLFW): keys -> requests, avatar (Renderer, levels of
//     detail), panels (ComposeLiveWindow -> WindowImage), screenshot;
//     the engine runs realtime, a file paced as a camera would deliver it;
//   - without a display (or with headless): the side-by-side video (input |
//     landmarks and head axes | avatar) rendered with EGL; the engine runs
//     lockstep, every frame of the source in order.
// A camera that goes away leaves the window up with "camera disconnected,
// waiting" and is reopened every second.
// THREAD SAFETY: RunLive is called from the main thread (GLFW's rule).

#include <atomic>
#include <limits>
#include <string>
#include <vector>

#include "padface/runtime/live_session.h"
#include "padface/core/model_files.h"
#include "padface/inverse/estimator.h"
#include "padface/runtime/live_input.h"
#include "padface/runtime/puppeteer.h"

namespace padface::runtime {


struct LiveOptions {
  LiveInput input;
  LiveSessionOptions session;
  std::vector<std::string> neutral;  // --neutral images (else the stranger default)
  inverse::PriorKind prior = inverse::PriorKind::kCategories;  // --prior (categories: the category filter)
  inverse::CategoryFilterOptions categories;       // --category-hold, --category-tau
  // The category PEP offsets against the person's own neutral
  // (PipelineOptions::category_pep_offsets; --no-category-pep-offsets).
  bool category_pep_offsets = true;
  double seconds = 0;      // > 0: stop after this long (wall clock; headless: source time)
  bool loop = false;       // --source: start again at the end
  std::string screenshot;  // PNG of the last window frame, written on exit
  std::string record;      // first recording's path (empty: out/recordings/live-N.mkv)
  std::string output = "out/live.mp4";  // the no-display video
  bool headless = false;                // the no-display path even with a display
  double calibration_s = 2.0;           // n: neutral calibration window, seconds
  // The window's avatar mesh: the full head grid (AvatarOptions' 248 x 176,
  // 44k vertices), else a 128 x 90 grid (11k vertices) that llvmpipe draws
  // about 2.5x faster; the FDPs stay exact either way. While the draw is slow
  // (a busy machine) the window steps down to coarser grids and smaller
  // render sizes (levels of detail, live_loop.cc).
  bool full_avatar = false;
  const std::atomic<bool>* interrupted = nullptr;  // when set (SIGINT): stop as with q
  // More sinks beside the window / the video (e.g. --vmc's sender), not owned.
  std::vector<runtime::FrameSink*> extra_sinks;
};

struct LiveStats {
  bool windowed = false;
  std::string gl;        // the GL context's description
  std::string output;    // headless: the video written
  int captured = 0;      // frames read from the source
  int processed = 0;     // frames through the pipeline
  int drawn = 0;         // avatar frames drawn
  uint64_t dropped = 0;  // frames skipped (capture->processing and processing->render)
  int disconnects = 0;   // the camera went away while streaming
  int reconnects = 0;    // ... and was opened again
  double wall_s = 0;
  double fps = 0;  // drawn / wall_s
  double latency_median_ms = std::numeric_limits<double>::quiet_NaN();
  double latency_p95_ms = std::numeric_limits<double>::quiet_NaN();
  double avatar_ms_median = std::numeric_limits<double>::quiet_NaN();   // deform+draw+read
  double present_ms_median = std::numeric_limits<double>::quiet_NaN();  // compose+show+swap
  double deform_ms_median = std::numeric_limits<double>::quiet_NaN();   // of which deform (CPU)
  int avatar_redraws_skipped = 0;  // results whose avatar was unchanged (not drawn again)
  int avatar_level = 0;            // window: the avatar's level of detail at the end (0: finest)
  std::string avatar_detail;       // ... described: head grid and render size
  std::vector<std::string> recordings;  // files recorded (each with its .json sidecar)
  std::string screenshot;
};

// True when DISPLAY or WAYLAND_DISPLAY is set.
bool HaveDisplay();

// Runs the loop until q/Esc, --seconds, or the end of the source. Fails
// (before any window) when the input, the neutral images or the models are
// unusable; later failures (GL, recording) also end it with an error.
Expected<LiveStats> RunLive(const LiveOptions& options, const PepFapTemplates& templates,
                            const PadPepModel& model);

}  // namespace padface::runtime
