// padface record [--camera DEV | --source FILE] -o clip.mkv [--seconds S]:
// frames in FFV1/Matroska (lossless) with the sidecar clip.mkv.json
// (timestamps, source, format, camera, padface version) that replay reads.
// A file is recorded as fast as it decodes, with its own timestamps; a
// camera until --seconds or Ctrl-C.
#include <fmt/core.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "padface/runtime/live_input.h"
#include "number_options.h"
#include "padface/capture/recording_writer.h"
#include "padface/core/io.h"

namespace padface::app {

using runtime::LiveInput;
using runtime::OpenLiveInput;
using capture::Frame;
using capture::RecordingSidecarPath;
using capture::RecordingWriter;
namespace {

std::atomic<bool> g_stop{false};
void OnStop(int) { g_stop = true; }

struct RecordCmdOptions {
  LiveInput input;
  std::string output;
  double seconds = 0;
};

int RunRecord(const RecordCmdOptions& o) {
  if (o.input.camera.empty() == o.input.file.empty()) {
    std::cerr << "padface record: give one of --camera DEV or --source FILE\n";
    return kExitUsage;
  }
  {
    const std::vector<std::string> inputs = {o.input.file, RecordingSidecarPath(o.input.file)};
    for (const std::string& out : {o.output, RecordingSidecarPath(o.output)}) {
      if (Status st = CheckOutputNotInput(out, "-o", inputs); !st) {
        std::cerr << "padface record: " << st.error().message << "\n";
        return kExitUsage;
      }
    }
  }
  auto in = OpenLiveInput(o.input);
  if (!in) {
    std::cerr << "padface record: " << in.error().message << "\n";
    return kExitFailure;
  }
  std::error_code ec;
  const auto dir = std::filesystem::path(o.output).parent_path();
  if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  auto writer = RecordingWriter::Open(o.output, in->recording);
  if (!writer) {
    std::cerr << "padface record: " << writer.error().message << "\n";
    return kExitFailure;
  }
  std::signal(SIGINT, OnStop);
  std::signal(SIGTERM, OnStop);
  double first_t = -1;
  std::string error;
  while (!g_stop) {
    auto next = in->source->Next();
    if (!next) {
      error = next.error().message;
      break;
    }
    if (!next->has_value()) break;
    const Frame& f = **next;
    if (first_t < 0) first_t = f.timestamp_s;
    if (o.seconds > 0 && f.timestamp_s - first_t >= o.seconds) break;
    if (Status st = writer->Add(f.image_bgr, f.timestamp_s, f.index); !st) {
      error = st.error().message;
      break;
    }
  }
  const Status closed = writer->Close();
  if (!closed && error.empty()) error = closed.error().message;
  const auto size = std::filesystem::file_size(o.output, ec);
  fmt::print("recorded {} frames ({}x{}, {}) to {} ({:.1f} MB, FFV1/Matroska) + {}\n",
             writer->frame_count(), in->recording.width_px, in->recording.height_px,
             in->recording.pixel_format, o.output, ec ? 0.0 : size / 1e6, writer->sidecar_path());
  if (!error.empty()) {
    std::cerr << "padface record: " << error << " (the frames before it are kept)\n";
    return kExitFailure;
  }
  if (writer->frame_count() == 0) {
    std::cerr << "padface record: no frames recorded\n";
    return kExitFailure;
  }
  if (g_stop) std::cerr << "padface record: stopped; the recording is complete\n";
  return kExitOk;
}

}  // namespace

void AddRecordCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<RecordCmdOptions>();
  CLI::App* sub = app.add_subcommand(
      "record", "record a camera or a video file losslessly (FFV1 .mkv + .json sidecar)");
  auto* cam = sub->add_option("--camera", o->input.camera, "V4L2 device (/dev/video0, ...)");
  sub->add_option("--source", o->input.file, "a video file")->excludes(cam);
  sub->add_option("-o,--output", o->output, "the recording (.mkv)")->required();
  sub->add_option("--seconds", o->seconds, "stop after this many seconds of frames")
      ->check(FiniteNonNegative());
  sub->callback([o, rc] { *rc = RunRecord(*o); });
}

}  // namespace padface::app
