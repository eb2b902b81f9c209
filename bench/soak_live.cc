// Live soak: the live loop (capture, processing and render threads, the
// window; scripts/soak.sh runs it under xvfb-run) on a fake V4L2 camera that streams in real time at
// 30 fps and is unplugged after every 30 s of frames, then found again by
// the loop's reconnect. Runs for --seconds (default 1800) and prints the
// loop's figures; scripts/soak.sh samples its memory and descriptors.
// Usage: padface_soak_live [--seconds S] [--unplug-every S] [-o VIDEO]
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "fake_v4l2_device.h"
#include "padface/runtime/live_loop.h"

int main(int argc, char** argv) {
  using namespace padface;
  double seconds = 1800, unplug_every = 30;
  std::string output = "/tmp/padface_soak_live.mp4";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seconds") seconds = std::atof(argv[i + 1]);
    else if (a == "--unplug-every") unplug_every = std::atof(argv[i + 1]);
    else if (a == "-o") output = argv[i + 1];
  }
  auto fake = std::make_shared<test::FakeV4l2Device>();
  test::FakeDeviceSpec spec;
  spec.formats = {{0x47504A4Du /* MJPG */, {{640, 480}}, {30.0}}};
  spec.unplug_after_frames = static_cast<int>(unplug_every * 30);
  spec.real_time = true;
  fake->Add("/dev/video0", spec);
  runtime::LiveOptions o;
  o.input.camera = "/dev/video0";
  o.input.io = fake;
  o.seconds = seconds;
  o.output = output;  // used only without a display
  auto stats = runtime::RunLive(o, DefaultPepFapTemplates(), DefaultPadPepModel());
  if (!stats) return std::fprintf(stderr, "padface_soak_live: %s\n", stats.error().message.c_str()), 1;
  std::printf(
      "live soak: %.0f s, %s, captured %d, processed %d, drawn %d (%.1f fps), dropped %llu, "
      "unplugged %d times, reconnected %d times, latency median %.0f ms p95 %.0f ms; fake "
      "device fds still open %d\n",
      stats->wall_s, stats->windowed ? "window" : "headless", stats->captured, stats->processed,
      stats->drawn, stats->fps, static_cast<unsigned long long>(stats->dropped),
      stats->disconnects, stats->reconnects, stats->latency_median_ms, stats->latency_p95_ms,
      fake->open_fds());
  return 0;
}
