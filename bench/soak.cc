// Soak: a recording replayed in a loop through the full per-frame pipeline
// (decode, tracking, PEPs, the Ceres inverse with the temporal prior, the CSV
// row), the source reopened at each end, for a set time or frame count.
// Every report interval it prints the resident memory, open file
// descriptors and the mean / max per-frame time of the interval, so growth
// or drift shows. Run by scripts/soak.sh; a benchmark, not a test.
// Usage: padface_soak CLIP [--seconds S] [--frames N] [--every S]
#include <dirent.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "padface/runtime/frame_pipeline.h"
#include "model_options.h"
#include "padface/capture/recording.h"

namespace {

long RssKb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

int OpenFds() {
  DIR* d = opendir("/proc/self/fd");
  if (!d) return -1;
  int n = 0;
  while (readdir(d)) ++n;
  closedir(d);
  return n - 3;  // ".", "..", and the DIR's own descriptor
}

}  // namespace

int main(int argc, char** argv) {
  using namespace padface;
  using padface::capture::Frame;
  using padface::capture::OpenRecording;
  using Clock = std::chrono::steady_clock;
  if (argc < 2) return std::fprintf(stderr, "usage: padface_soak CLIP [--seconds S] [--frames N] [--every S]\n"), 2;
  const std::string clip = argv[1];
  double seconds = 3600, every = 60;
  long max_frames = -1;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seconds") seconds = std::atof(argv[i + 1]);
    else if (a == "--frames") max_frames = std::atol(argv[i + 1]);
    else if (a == "--every") every = std::atof(argv[i + 1]);
  }
  auto templates = app::LoadPepFap({});
  auto model = app::LoadPadPep({});
  if (!templates || !model) return std::fprintf(stderr, "models failed to load\n"), 1;
  auto pipeline = runtime::FramePipeline::Create({}, *templates, *model, false);
  if (!pipeline) return std::fprintf(stderr, "%s\n", pipeline.error().message.c_str()), 1;
  std::printf("%8s %8s %9s %5s %10s %10s %6s\n", "elapsed", "frames", "rss_mb", "fds", "mean_ms",
              "max_ms", "loops");
  const auto start = Clock::now();
  auto last_report = start;
  long frames = 0, loops = 0, interval_frames = 0;
  double interval_ms = 0, interval_max = 0, t_offset = 0, last_t = 0;
  int index_offset = 0, last_index = 0;
  std::string sink;
  for (;;) {
    auto source = OpenRecording(clip);
    if (!source) return std::fprintf(stderr, "%s\n", source.error().message.c_str()), 1;
    ++loops;
    for (;;) {
      const auto t0 = Clock::now();
      auto next = (*source)->Next();
      if (!next) return std::fprintf(stderr, "%s\n", next.error().message.c_str()), 1;
      if (!next->has_value()) break;
      Frame f = std::move(**next);
      f.timestamp_s += t_offset;  // time and frame indices go on across loops
      f.index += index_offset;
      last_t = f.timestamp_s;
      last_index = f.index;
      auto p = pipeline->Process(f);
      if (!p) return std::fprintf(stderr, "%s\n", p.error().message.c_str()), 1;
      sink = runtime::PadCsvRow(f, *p);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      ++frames;
      ++interval_frames;
      interval_ms += ms;
      interval_max = std::max(interval_max, ms);
      const auto now = Clock::now();
      const double el = std::chrono::duration<double>(now - start).count();
      const bool done = el >= seconds || (max_frames > 0 && frames >= max_frames);
      if (std::chrono::duration<double>(now - last_report).count() >= every || done) {
        std::printf("%7.0fs %8ld %9.1f %5d %10.2f %10.2f %6ld\n", el, frames, RssKb() / 1024.0,
                    OpenFds(), interval_ms / interval_frames, interval_max, loops);
        std::fflush(stdout);
        last_report = now;
        interval_frames = 0;
        interval_ms = interval_max = 0;
      }
      if (done) return 0;
    }
    t_offset = last_t + 0.04;
    index_offset = last_index + 1;
  }
}
