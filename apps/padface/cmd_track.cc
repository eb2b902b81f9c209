// padface track INPUT [-o out.csv] [--overlay out.mp4] [--neutral IMAGE...]:
// video / image(s) -> per-frame tracking state, head pose, 68 landmarks and
// the 18 PEPs with confidences, as a CSV of the per-frame schema
// (padface/core/frame_columns.h; `padface estimate --peps` reads it back).
#include <unistd.h>

#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "commands.h"
#include "model_options.h"
#include "pipeline_flags.h"
#include "number_options.h"
#include "padface/capture/frame_source.h"
#include "padface/core/frame_columns.h"
#include "padface/core/io.h"
#include "padface/runtime/track_csv.h"
#include "padface/runtime/track_input.h"
#include "padface/tracking/face_analyzer.h"
#include "stop_signal.h"

namespace padface::app {
using tracking::AnalyzerOptions;
using tracking::FaceAnalyzer;
using tracking::NeutralEstimator;
using tracking::kDefaultShapeModelPath;
namespace {

using capture::OpenFrameSource;
using capture::SourceInfo;

struct TrackOptions {
  std::string input;
  std::string output;  // empty: stdout
  std::string overlay;
  std::vector<std::string> neutral;
  double calibrate_s = 0;  // > 0: the first seconds are the neutral
  std::string shape_model = kDefaultShapeModelPath;
  bool no_filter = false;
  bool no_pupils = false;
  bool lips_from_image = false;  // --lips-from-image
  bool progress = false;
  bool no_progress = false;
  ModelPaths models;
};

int RunTrack(const TrackOptions& o) {
  {
    std::vector<std::string> inputs = o.neutral;
    inputs.push_back(o.input);
    for (const auto& [path, option] : {std::pair{o.output, "-o"}, {o.overlay, "--overlay"}}) {
      if (Status st = CheckOutputNotInput(path, option, inputs); !st) {
        std::cerr << "padface track: " << st.error().message << "\n";
        return kExitUsage;
      }
    }
  }
  auto templates = LoadPepFap(o.models);
  if (!templates) {
    std::cerr << "padface track: " << templates.error().message << "\n";
    return kExitFailure;
  }
  auto source = OpenFrameSource(o.input);
  if (!source) {
    std::cerr << "padface track: " << source.error().message << "\n";
    return kExitFailure;
  }
  const SourceInfo info = (*source)->info();
  AnalyzerOptions ao;
  ao.tracker.shape_model_path = o.shape_model;
  ao.filter = !o.no_filter;
  ao.find_pupils = !o.no_pupils;
  ao.measure.lips_from_image = o.lips_from_image;
  auto analyzer = FaceAnalyzer::Create(ao, *templates, NeutralEstimator::DefaultStranger(ao.stranger));
  if (!analyzer) {
    std::cerr << "padface track: " << analyzer.error().message << "\n";
    return kExitFailure;
  }
  if (!o.neutral.empty()) {
    if (Status st = UseNeutralImages(*analyzer, o.neutral); !st) {
      std::cerr << "padface track: " << WithFlagNames(st.error().message) << "\n";
      return kExitFailure;
    }
  }

  // Rows go out as they are made (flushed), so an error midway keeps them.
  // -o FILE: written beside FILE and renamed over it at the end (also after
  // an error or an interrupt, with the rows made so far).
  std::ofstream file;
  std::ostream* out = &std::cout;
  std::optional<AtomicOutput> csv_out;
  if (!o.output.empty() && o.output != "-") {
    auto a = AtomicOutput::Begin(o.output);
    if (!a) {
      std::cerr << "padface track: " << a.error().message << "\n";
      return kExitFailure;
    }
    csv_out.emplace(std::move(*a));
    file.open(csv_out->write_path(), std::ios::out | std::ios::trunc);
    if (!file) {
      std::cerr << "padface track: " << o.output << ": cannot open for writing: "
                << std::strerror(errno) << "\n";
      return kExitFailure;
    }
    out = &file;
  }
  *out << runtime::TrackCsvHeader();
  InstallStopSignals();
  const bool show_progress = !o.no_progress && (o.progress || isatty(2)) && !info.is_still;
  runtime::TrackInputOptions to;
  to.csv = out;
  to.overlay = o.overlay;
  to.calibrate_s = o.calibrate_s;
  to.analyzer_options = ao;
  to.stop = [] { return StopRequested(); };
  to.on_calibration_failure = [](const std::string& why, bool at_end) {
    std::cerr << "padface track: calibration: " << why
              << (at_end ? "\n" : " (using the stranger default)\n");
  };
  if (show_progress && info.frame_count > 0) {
    to.on_frame = [&](int frames) {
      if (frames % 10 != 0) return;
      const double frac = std::min(1.0, static_cast<double>(frames) / info.frame_count);
      const int w = 40, filled = static_cast<int>(frac * w);
      std::fprintf(stderr, "\r[%s%s] %3d%% frame %d/%d", std::string(filled, '#').c_str(),
                   std::string(w - filled, '.').c_str(), static_cast<int>(frac * 100), frames,
                   info.frame_count);
      std::fflush(stderr);
    };
  }
  const runtime::TrackInputResult run = runtime::TrackInput(**source, *analyzer, to);
  const int frames = run.frames, with_face = run.with_face;
  const std::string error = run.error ? run.error->message : std::string();
  if (show_progress) std::fprintf(stderr, "\n");
  if (file.is_open()) file.close();
  if (csv_out && file.fail()) {
    std::cerr << "padface track: " << o.output << ": write failed: " << std::strerror(errno)
              << "\n";
    return kExitFailure;
  }
  if (csv_out) {
    if (Status st = csv_out->Commit(); !st) {
      std::cerr << "padface track: " << st.error().message << "\n";
      return kExitFailure;
    }
  }
  if (StopRequested()) {
    std::cerr << "padface track: interrupted after " << frames
              << " frames; the rows and video so far are written\n";
    return kExitFailure;
  }
  if (!error.empty()) {
    std::cerr << "padface track: " << error << " (" << frames << " rows written)\n";
    return kExitFailure;
  }
  if (with_face == 0) {
    std::cerr << "padface track: no face found in " << o.input << " (" << frames
              << " frames, all rows have state 'lost')\n";
    return kExitOk;
  }
  std::cerr << fmt::format("padface track: {} frames, face in {} ({:.1f}%)\n", frames, with_face,
                           100.0 * with_face / std::max(1, frames));
  return kExitOk;
}

}  // namespace

void AddTrackCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<TrackOptions>();
  CLI::App* sub = app.add_subcommand(
      "track", "track a face in a video, image or image folder: landmarks, head pose, 18 PEPs");
  sub->add_option("input", o->input, "video file, image, or folder of images")->required();
  sub->add_option("-o,--output", o->output, "CSV output, one row per frame (default: stdout)");
  sub->add_option("--overlay", o->overlay, "write a video with landmarks, head axes and PEP bars");
  sub->add_option("--neutral", o->neutral, "neutral image(s) of the subject (default: estimated)")
      ->expected(1, -1);
  sub->add_option("--calibrate", o->calibrate_s,
                  "the first SECONDS of the input show the subject's neutral face")
      ->check(FinitePositive());
  sub->add_option("--shape-model", o->shape_model, "dlib 68-point shape model")
      ->capture_default_str();
  sub->add_flag("--no-filter", o->no_filter, "no temporal (One Euro) filter on the PEPs");
  sub->add_flag("--no-pupils", o->no_pupils, "no pupil search (gaze PEPs get confidence 0)");
  sub->add_flag("--lips-from-image", o->lips_from_image, kLipsFromImageHelp);
  sub->add_flag("--progress", o->progress, "show a progress bar even when stderr is not a terminal");
  sub->add_flag("--no-progress", o->no_progress, "never show a progress bar");
  AddModelOptions(sub, &o->models);
  sub->callback([o, rc] { *rc = RunTrack(*o); });
}

}  // namespace padface::app
