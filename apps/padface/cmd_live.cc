// padface live [--camera DEV | --source FILE] [--mode clean|raw|blend] [--mirror]
//              [--neutral IMG...] [--seconds S] [--screenshot PNG] [--record clip.mkv]
//              [--loop] [--headless] [-o out.mp4]
// The webcam puppeteer: a window with the camera view (landmarks, head
// axes), the 18 PEPs, PAD with sigmas and the nearest word, fps, and the
// avatar mirroring the user. Without a display it writes the side-by-side
// video instead (input | landmarks | avatar) and says where it went.
#include <fmt/core.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <iostream>
#include <memory>

#include "commands.h"
#include "vmc_flags.h"
#include "pipeline_flags.h"
#include "padface/synth/forward.h"
#include "padface/runtime/live_loop.h"
#include "model_options.h"
#include "number_options.h"
#include "padface/capture/recording.h"
#include "padface/core/io.h"

namespace padface::app {
using synth::ApplyGain;
using runtime::LiveMode;
using runtime::LiveOptions;
using runtime::LiveStats;
using runtime::ParseLiveMode;
using runtime::RunLive;
using capture::RecordingSidecarPath;
namespace {

std::atomic<bool> g_interrupted{false};
void OnSignal(int) { g_interrupted = true; }

struct LiveCmdOptions {
  LiveOptions live;
  std::string mode = "clean";
  std::string gain;  // --gain (empty: the template file's)
  VmcFlags vmc;      // --vmc: each frame to a VTuber app as it comes
  ModelPaths models;
};

int RunLiveCommand(LiveCmdOptions& c) {
  LiveOptions& o = c.live;
  if (o.input.camera.empty() == o.input.file.empty()) {
    std::cerr << "padface live: give one of --camera DEV or --source FILE\n";
    return kExitUsage;
  }
  {
    const std::vector<std::string> inputs = {o.input.file, RecordingSidecarPath(o.input.file)};
    for (const auto& [out, option] : {std::pair{o.output, "-o"}, {o.record, "--record"},
                                      {o.screenshot, "--screenshot"}}) {
      if (Status st = CheckOutputNotInput(out, option, inputs); !st) {
        std::cerr << "padface live: " << st.error().message << "\n";
        return kExitUsage;
      }
    }
  }
  auto mode = ParseLiveMode(c.mode);
  if (!mode) {
    std::cerr << "padface live: --mode must be clean, raw or blend (got '" << c.mode << "')\n";
    return kExitUsage;
  }
  o.session.mode = *mode;
  o.session.record = !o.record.empty();
  auto templates = LoadPepFap(c.models);
  auto model = LoadPadPep(c.models);
  if (!templates || !model) {
    std::cerr << "padface live: " << (templates ? model.error() : templates.error()).message
              << "\n";
    return kExitFailure;
  }
  if (Status g = ApplyGain(c.gain, &*templates); !g) {
    std::cerr << "padface live: " << g.error().message << "\n";
    return kExitUsage;
  }
  // Frames come in real time (a camera, or a file paced by the engine).
  auto vmc = MakeVmcSink(c.vmc, /*paced=*/false, *model);
  if (!vmc) {
    std::cerr << "padface live: " << vmc.error().message << "\n";
    return kExitUsage;
  }
  // Its shapes follow the live mode (m key), as the window's avatar does.
  std::unique_ptr<runtime::VmcLiveSink> vmc_live;
  if (*vmc) {
    vmc_live = std::make_unique<runtime::VmcLiveSink>(std::move(*vmc), *model);
    o.extra_sinks.push_back(vmc_live.get());
  }
  // Ctrl-C ends like q: recordings closed, screenshot and figures written.
  o.interrupted = &g_interrupted;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  auto stats = RunLive(o, *templates, *model);
  if (!stats) {
    std::cerr << "padface live: " << WithFlagNames(stats.error().message) << "\n";
    return kExitFailure;
  }
  const LiveStats& s = *stats;
  if (s.windowed) {
    fmt::print(
        "live: {} frames drawn in {:.1f} s ({:.1f} fps), captured {}, processed {}, "
        "dropped {}\n",
        s.drawn, s.wall_s, s.fps, s.captured, s.processed, s.dropped);
  } else {
    fmt::print(
        "live: no display: wrote the side-by-side video (input | landmarks | avatar) to "
        "{} ({} frames, {:.1f} fps)\n",
        s.output, s.drawn, s.fps);
  }
  if (std::isfinite(s.latency_median_ms))
    fmt::print("live: latency frame arrival -> avatar drawn: median {:.1f} ms, p95 {:.1f} ms\n",
               s.latency_median_ms, s.latency_p95_ms);
  if (s.disconnects > 0)
    fmt::print("live: the camera went away {} time(s), came back {} time(s)\n", s.disconnects,
               s.reconnects);
  if (std::isfinite(s.avatar_ms_median))
    fmt::print("live: per drawn frame: avatar {:.1f} ms, panels + window {:.1f} ms (medians)\n",
               s.avatar_ms_median, s.present_ms_median);
  for (const std::string& r : s.recordings) fmt::print("live: recorded {} (+ {}.json)\n", r, r);
  if (!s.screenshot.empty()) fmt::print("live: screenshot {}\n", s.screenshot);
  fmt::print("live: GL {}\n", s.gl);
  return kExitOk;
}

}  // namespace

void AddLiveCommand(CLI::App& app, int* rc) {
  auto c = std::make_shared<LiveCmdOptions>();
  LiveOptions& o = c->live;
  CLI::App* sub = app.add_subcommand(
      "live",
      "the webcam puppeteer: camera view, PEPs, PAD and the avatar in a window (keys: n "
      "neutral calibration, m mode, f mirror, r record on/off, q or Esc quit)");
  auto* cam =
      sub->add_option("--camera", o.input.camera, "V4L2 device (/dev/video0, /dev/v4l/by-id/...)");
  sub->add_option("--source", o.input.file, "a video file played at its real frame rate")
      ->excludes(cam);
  sub->add_option("--mode", c->mode,
                  "avatar expression: clean (from the estimated PAD), raw (measured PEPs), "
                  "blend")
      ->capture_default_str();
  sub->add_flag("--mirror", o.session.mirror, "the avatar as the user's mirror image");
  sub->add_option("--gain", c->gain, "avatar expressiveness gain (as padface render --gain)");
  sub->add_option("--neutral", o.neutral, "neutral image(s) of the person");
  AddPriorFlag(sub, &o.prior, " (categories: the category filter)");
  AddCategoryFilterFlags(sub, &o.categories, "--prior categories");
  sub->add_flag_callback(
      "--no-category-pep-offsets", [c] { c->live.category_pep_offsets = false; },
      "--prior categories: never use the model's category PEP offsets (default: used against "
      "the person's own neutral: --neutral or the n-key calibration)");
  sub->add_option("--seconds", o.seconds, "stop after this many seconds")
      ->check(FiniteNonNegative());
  sub->add_option("--screenshot", o.screenshot, "write the last window frame as PNG on exit");
  sub->add_option("--record", o.record,
                  "record from the start to this .mkv (FFV1 + .json sidecar); r toggles");
  sub->add_flag("--loop", o.loop, "with --source: play the file again at its end");
  sub->add_flag("--full-avatar", o.full_avatar,
                "window: the full 44k-vertex avatar mesh (default: an 11k-vertex grid, faster "
                "on software GL)");
  sub->add_flag("--headless", o.headless, "write the side-by-side video even with a display");
  sub->add_option("-o,--output", o.output, "the side-by-side video without a display")
      ->capture_default_str();
  sub->add_option("--calibration-seconds", o.calibration_s, "n key: neutral calibration window")
      ->capture_default_str()
      ->check(FinitePositive());
  AddVmcFlags(sub, &c->vmc);
  AddModelOptions(sub, &c->models);
  sub->callback([c, rc] { *rc = RunLiveCommand(*c); });
}

}  // namespace padface::app
