// The live loop's figures with --source at 640x480: frames drawn per second
// and the latency from a frame's arrival (the capture thread hands it over,
// paced at the clip's real rate) to the avatar drawn for it in the window
// (median, p95), plus the frames dropped by newest-wins. Runs the real
// window loop; without a display it re-runs itself under xvfb-run. Also the
// no-display path (every frame, EGL, side-by-side video) for comparison. The
// window runs twice: as the machine is, and "under load" with one core kept
// busy by a child process this benchmark starts (a spinning loop), as on a
// user's laptop that is doing something else.
// Usage: padface_bench_live [CLIP] [SECONDS]   (default: the data root's
//        videos/clips/WolfgangLanger_Pexels.mp4, resized to 640x480; 10 s)
#include <fmt/core.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>
#include <vector>

#include "padface/runtime/live_loop.h"
#include "padface/core/model_files.h"

namespace fs = std::filesystem;
using namespace padface;
using namespace padface::runtime;

namespace {

// The clip resized to 640x480 (lossless FFV1, so decoding adds no artefacts).
std::string Make640x480(const std::string& clip, int max_frames) {
  const std::string out = (fs::temp_directory_path() / "padface_bench_live_640x480.mkv").string();
  cv::VideoCapture in(clip);
  if (!in.isOpened()) return "";
  const double fps = in.get(cv::CAP_PROP_FPS) > 0 ? in.get(cv::CAP_PROP_FPS) : 30.0;
  cv::VideoWriter w(out, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), fps,
                    cv::Size(640, 480));
  if (!w.isOpened()) return "";
  cv::Mat f, r;
  for (int i = 0; i < max_frames && in.read(f); ++i) {
    cv::resize(f, r, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
    w.write(r);
  }
  return out;
}

// A child process spinning on one core until the returned guard ends it.
class BusyCore {
 public:
  BusyCore() {
    pid_ = ::fork();
    if (pid_ == 0) {
      volatile unsigned long x = 0;
      for (;;) x = x + 1;
    }
  }
  ~BusyCore() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  BusyCore(const BusyCore&) = delete;
  BusyCore& operator=(const BusyCore&) = delete;

 private:
  pid_t pid_ = -1;
};

void Print(const char* what, const LiveStats& s) {
  fmt::print(
      "{}: {} frames drawn in {:.2f} s = {:.1f} fps; captured {}, processed {}, dropped {}\n", what,
      s.drawn, s.wall_s, s.fps, s.captured, s.processed, s.dropped);
  fmt::print("{}: latency frame arrival -> avatar drawn: median {:.1f} ms, p95 {:.1f} ms\n", what,
             s.latency_median_ms, s.latency_p95_ms);
}

}  // namespace

int main(int argc, char** argv) {
  if (!HaveDisplay() && !std::getenv("PADFACE_BENCH_LIVE_UNDER_XVFB")) {
    setenv("PADFACE_BENCH_LIVE_UNDER_XVFB", "1", 1);
    std::vector<char*> args = {const_cast<char*>("xvfb-run"), const_cast<char*>("-a"),
                               const_cast<char*>("-s"), const_cast<char*>("-screen 0 1280x720x24")};
    for (int i = 0; i < argc; ++i) args.push_back(argv[i]);
    args.push_back(nullptr);
    execvp("xvfb-run", args.data());
    fmt::print(stderr, "bench_live: no display and no xvfb-run\n");
    return 1;
  }
  const char* data = std::getenv("PADFACE_DATA");
  const std::string root = data && *data ? data : PADFACE_BENCH_DATA_ROOT;
  const std::string clip = argc > 1 ? argv[1] : root + "/videos/clips/WolfgangLanger_Pexels.mp4";
  const double seconds = argc > 2 ? std::atof(argv[2]) : 10.0;
  if (!fs::exists(clip)) {
    fmt::print("bench_live: {} not found (set PADFACE_DATA); skipped\n", clip);
    return 0;
  }
  const std::string src = Make640x480(clip, static_cast<int>(std::ceil(seconds * 31)));
  if (src.empty()) {
    fmt::print(stderr, "bench_live: cannot make the 640x480 clip from {}\n", clip);
    return 1;
  }
  fmt::print("bench_live: {} resized to 640x480 ({}), {} s, {} cores\n", clip, src, seconds,
             std::thread::hardware_concurrency());
  const PepFapTemplates templates = DefaultPepFapTemplates();
  const PadPepModel model = DefaultPadPepModel();
  LiveOptions o;
  o.input.file = src;
  o.seconds = seconds;
  // The window with its default light avatar mesh, then under load, then
  // with the full mesh.
  for (const int row : {0, 1, 2}) {
    const bool full = row == 2, loaded = row == 1;
    o.full_avatar = full;
    const char* what = full     ? "window, full avatar mesh (--full-avatar)"
                       : loaded ? "window under load (one core kept busy by another process)"
                                : "window (GLFW, 3 threads, paced)";
    std::optional<BusyCore> busy;
    if (loaded) busy.emplace();
    auto w = RunLive(o, templates, model);
    busy.reset();
    if (!w) {
      fmt::print(stderr, "bench_live: {}: {}\n", what, w.error().message);
      return 1;
    }
    Print(what, *w);
    fmt::print(
        "{}: per drawn frame: avatar {:.1f} ms (of which mesh deformation {:.1f} ms), panels + "
        "window {:.1f} ms (medians); avatar level of detail at the end {} ({}), {} unchanged "
        "avatars not redrawn\n",
        what, w->avatar_ms_median, w->deform_ms_median, w->present_ms_median, w->avatar_level,
        w->avatar_detail, w->avatar_redraws_skipped);
    if (row == 0) fmt::print("window: GL {}\n", w->gl);
    std::fflush(stdout);
  }
  o.full_avatar = false;
  o.headless = true;
  o.output = (fs::temp_directory_path() / "padface_bench_live.mp4").string();
  auto h = RunLive(o, templates, model);
  if (!h) {
    fmt::print(stderr, "bench_live: headless: {}\n", h.error().message);
    return 1;
  }
  Print("no display (EGL, every frame, sequential)", *h);
  return 0;
}
