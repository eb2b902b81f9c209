// VMC output over loopback, sustained: a recording played through the full
// pipeline again and again (paced at its own time stamps) into a VmcSink for
// --seconds (default 60), received on 127.0.0.1 by a liblo server thread that
// counts the bundles and each frame's /VMC/Ext/Blend/Apply. Prints bytes per
// frame, the frame rate sent and received, and the receive gaps.
//   padface_bench_vmc [--seconds S] [--names vrm0|vrm1|arkit] [--clip FILE]
#include <lo/lo.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/core/model_files.h"
#include "padface/runtime/frame_sink.h"
#include "padface/runtime/vmc.h"

using namespace padface;
using padface::capture::Frame;
using padface::capture::OpenFrameSource;
using Clock = std::chrono::steady_clock;

namespace {

struct Received {
  std::mutex mutex;
  std::vector<Clock::time_point> applies;
  std::atomic<long> messages{0};
};

int OnMessage(const char* path, const char*, lo_arg**, int, lo_message, void* user) {
  auto* r = static_cast<Received*>(user);
  ++r->messages;
  if (std::strcmp(path, "/VMC/Ext/Blend/Apply") == 0) {
    std::lock_guard<std::mutex> lock(r->mutex);
    r->applies.push_back(Clock::now());
  }
  return 0;
}

// Stops the run after the given wall time.
struct Deadline : runtime::FrameSink {
  Clock::time_point end;
  std::atomic<bool>* stop;
  Status Write(const Frame&, const runtime::PipelineFrame&) override {
    if (Clock::now() >= end) *stop = true;
    return Status::Ok();
  }
};

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60;
  std::string names = "vrm0", clip = PADFACE_BENCH_SOURCE_ROOT "/recordings/avatar_pad_track.mp4";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seconds") seconds = std::atof(argv[i + 1]);
    else if (a == "--names") names = argv[i + 1];
    else if (a == "--clip") clip = argv[i + 1];
  }
  if (!(seconds > 0 && seconds < 86400)) {
    std::fprintf(stderr, "padface_bench_vmc: --seconds must be in (0, 86400)\n");
    return 2;
  }
  runtime::VmcOptions o;
  auto set = runtime::ParseVmcNameSet(names);
  if (!set) {
    std::fprintf(stderr, "padface_bench_vmc: --names: %s\n", set.error().message.c_str());
    return 2;
  }
  o.names = *set;

  Received received;
  lo_server_thread server = lo_server_thread_new_with_proto(nullptr, LO_UDP, nullptr);
  if (!server) {
    std::fprintf(stderr, "padface_bench_vmc: cannot open a UDP receiver\n");
    return 1;
  }
  lo_server_thread_add_method(server, nullptr, nullptr, OnMessage, &received);
  lo_server_thread_start(server);
  o.port = lo_server_thread_get_port(server);
  std::atomic<bool> stop{false};
  Deadline deadline;
  deadline.end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(seconds));
  deadline.stop = &stop;
  const auto start = Clock::now();
  int passes = 0;
  runtime::VmcStats total;
  while (!stop) {
    auto source = OpenFrameSource(clip);
    if (!source) {
      std::fprintf(stderr, "padface_bench_vmc: %s\n", source.error().message.c_str());
      return 1;
    }
    auto pipeline = runtime::FramePipeline::Create({}, DefaultPepFapTemplates(), DefaultPadPepModel(), false);
    if (!pipeline) return 1;
    // A new sink per pass (its pacing restarts with the clip); the deadline
    // sink stops the last pass midway.
    auto sink = runtime::VmcSink::Open(o, runtime::DefaultVmcMapping(), nullptr);
    if (!sink) {
      std::fprintf(stderr, "padface_bench_vmc: %s\n", sink.error().message.c_str());
      return 1;
    }
    runtime::RunOptions ro;
    ro.stop = &stop;
    const runtime::RunStats run = runtime::RunPipeline(**source, *pipeline, {sink->get(), &deadline}, ro);
    if (run.error || run.frames == 0) {
      std::fprintf(stderr, "padface_bench_vmc: %s\n", run.error ? run.error->message.c_str() : "no frames");
      return 1;
    }
    const runtime::VmcStats& s = (*sink)->stats();
    total.frames += s.frames;
    total.bundles += s.bundles;
    total.bytes += s.bytes;
    total.max_bundle_bytes = std::max(total.max_bundle_bytes, s.max_bundle_bytes);
    ++passes;
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last datagrams
  lo_server_thread_stop(server);
  std::vector<Clock::time_point> t;
  {
    std::lock_guard<std::mutex> lock(received.mutex);
    t = received.applies;
  }
  double max_gap = 0;
  for (size_t i = 1; i < t.size(); ++i)
    max_gap = std::max(max_gap, std::chrono::duration<double>(t[i] - t[i - 1]).count());
  std::printf("VMC over loopback (%s), %.0f s: %s played %d times through the full pipeline\n",
              names.c_str(), wall, clip.c_str(), passes);
  std::printf("  sent: %ld frames (%.1f fps), %ld bundles, %.0f bytes per frame, largest bundle %zu bytes\n",
              total.frames, total.frames / wall, total.bundles,
              total.frames ? double(total.bytes) / total.frames : 0.0, total.max_bundle_bytes);
  std::printf("  received: %zu frames (%.1f fps, %.1f%% of sent), %ld messages, longest gap %.0f ms\n",
              t.size(), t.size() / wall, total.frames ? 100.0 * t.size() / total.frames : 0.0,
              received.messages.load(), max_gap * 1000);
  lo_server_thread_free(server);
  return 0;
}
