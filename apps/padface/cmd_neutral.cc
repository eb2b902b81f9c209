// padface neutral shapes / train: the learned stranger neutral
// (tracking/include/padface/tracking/stranger_model.h).
//   neutral shapes [--jaffe DIR] [--faces DIR] -o shapes.csv
//       every image's dlib landmarks (as a still) in the head frame, with its
//       person and whether it is neutral: the training cache.
//   neutral train shapes.csv -o model.json [--exclude SET:SUBJECT]...
//       the identity / expression shape model (models/stranger_neutral.json).
// padface calibrate --source FILE|FOLDER|/dev/videoN [--seconds S] -o me.neutral.json
//       the person's neutral from a recording or the camera (the learned
//       model over the calm frames), as a profile that --neutral accepts.
#include <fmt/core.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "output_options.h"
#include "number_options.h"
#include "padface/runtime/calibrate.h"
#include "padface/runtime/live_input.h"
#include "padface/core/io.h"
#include "padface/database/face_shapes.h"
#include "padface/tracking/stranger_model.h"

namespace padface::app {
using tracking::FormatShapeSamplesCsv;
using tracking::NeutralProfileJson;
using tracking::ParseShapeSamplesCsv;
using tracking::ShapeSample;
using tracking::StrangerTrainOptions;
using tracking::TrainStrangerNeutral;

namespace {

struct ShapesOptions {
  std::string jaffe, faces, output;
};

int RunShapes(const ShapesOptions& o) {
  if (o.jaffe.empty() && o.faces.empty()) {
    std::cerr << "padface neutral shapes: give --jaffe DIR and/or --faces DIR\n";
    return kExitUsage;
  }
  std::vector<std::string> left_out;
  auto shapes = database::CollectFaceShapes(o.jaffe, o.faces, &left_out, [](size_t done, size_t total) {
    if (done % 50 == 0 || done == total)
      std::cerr << fmt::format("padface neutral shapes: {}/{} images\n", done, total);
  });
  if (!shapes) {
    std::cerr << "padface neutral shapes: " << shapes.error().message << "\n";
    return kExitFailure;
  }
  for (const std::string& l : left_out) std::cerr << "  left out: " << l << "\n";
  const std::vector<ShapeSample>& samples = *shapes;
  const size_t missing = left_out.size();
  if (Status st = WriteFileAtomic(o.output, FormatShapeSamplesCsv(samples)); !st) {
    std::cerr << "padface neutral shapes: " << st.error().message << "\n";
    return kExitFailure;
  }
  fmt::print("{} shapes ({} images without a face left out) -> {}\n", samples.size(), missing,
             o.output);
  return kExitOk;
}

struct TrainOptions {
  std::string shapes, output;
  std::vector<std::string> exclude;  // SET:SUBJECT
  StrangerTrainOptions train;
};

int RunTrain(const TrainOptions& o) {
  auto text = ReadFile(o.shapes);
  if (!text) {
    std::cerr << "padface neutral train: " << text.error().message << "\n";
    return kExitFailure;
  }
  auto samples = ParseShapeSamplesCsv(*text, o.shapes);
  if (!samples) {
    std::cerr << "padface neutral train: " << samples.error().message << "\n";
    return kExitFailure;
  }
  size_t left_out = 0;
  auto kept = database::ExcludeSubjects(*samples, o.exclude, o.shapes, &left_out);
  if (!kept) {
    std::cerr << "padface neutral train: " << kept.error().message << "\n";
    return kExitUsage;
  }
  auto model = TrainStrangerNeutral(*kept, o.train);
  if (!model) {
    std::cerr << "padface neutral train: " << model.error().message << "\n";
    return kExitFailure;
  }
  if (Status st = WriteFileAtomic(o.output, ToJson(*model)); !st) {
    std::cerr << "padface neutral train: " << st.error().message << "\n";
    return kExitFailure;
  }
  fmt::print("{}\n", model->description);
  for (const std::string& s : model->sources) fmt::print("  {}\n", s);
  fmt::print("-> {}\n", o.output);
  return kExitOk;
}

std::atomic<bool> g_calibrate_stop{false};
void OnCalibrateSignal(int) { g_calibrate_stop = true; }

struct CalibrateOptions {
  std::string source, output;
  double seconds = 0;  // 0: the whole file (cameras: 5 s)
};

int RunCalibrate(const CalibrateOptions& o) {
  bool camera = false;
  auto source = runtime::OpenCameraOrFile(o.source, &camera);
  if (!source) {
    std::cerr << "padface calibrate: --source: " << source.error().message << "\n";
    return kExitFailure;
  }
  const double limit_s = o.seconds > 0 ? o.seconds : (camera ? 5.0 : 0.0);
  std::signal(SIGINT, OnCalibrateSignal);
  if (camera) std::cerr << "padface calibrate: keep a calm, neutral face toward the camera\n";
  auto run = runtime::CalibrateNeutral(**source, limit_s, [] { return g_calibrate_stop.load(); });
  if (!run) {
    std::cerr << "padface calibrate: " << run.error().message << "\n";
    return kExitFailure;
  }
  const auto& neutral = run->neutral;
  if (!neutral) {
    std::cerr << fmt::format(
        "padface calibrate: {}: no usable face in {} frames (a frontal, tracked face is needed)\n",
        o.source, run->frames);
    return kExitFailure;
  }
  if (Status st = WriteFileAtomic(o.output, NeutralProfileJson(*neutral, o.source)); !st) {
    std::cerr << "padface calibrate: " << st.error().message << "\n";
    return kExitFailure;
  }
  fmt::print("neutral from {} of {} frames ({} samples, {:.1f} s of calm face) of {} -> {}\n",
             run->used, run->frames, run->samples, run->calm_seconds, o.source, o.output);
  return kExitOk;
}

}  // namespace

void AddNeutralCommand(CLI::App& app, int* rc) {
  CLI::App* n = app.add_subcommand("neutral", "the learned stranger neutral (shape model)");
  n->require_subcommand(1);
  auto s = std::make_shared<ShapesOptions>();
  CLI::App* shapes = n->add_subcommand(
      "shapes", "head-frame landmarks of labelled face images: the training cache of 'train'");
  shapes->add_option("--jaffe", s->jaffe, "JAFFE folder (images/ and the ratings CSV)");
  shapes->add_option("--faces", s->faces, "faces/ folder (london/neutral, london/smiling, canada/neutral)");
  RefuseInputs(shapes->add_option("-o,--output", s->output, "shapes CSV"), shapes)->required();
  shapes->callback([s, rc] { *rc = RunShapes(*s); });

  auto t = std::make_shared<TrainOptions>();
  CLI::App* train = n->add_subcommand("train", "the identity / expression shape model from shapes");
  train->add_option("shapes", t->shapes, "shapes CSV from 'padface neutral shapes'")->required();
  RefuseInputs(train->add_option("-o,--output", t->output, "model JSON (schema padface.stranger_neutral)"), train)->required();
  train->add_option("--exclude", t->exclude, "leave a person out: SET:SUBJECT (repeatable)");
  train->add_option("--variance-kept", t->train.variance_kept, "share of variance in components")
      ->capture_default_str()
      ->check(FiniteIn(0.5, 1.0));
  train->add_flag("--category-mixture,!--no-category-mixture", t->train.category_mixture,
                  "also learn the expression prior as a mixture over the categories (the "
                  "neutral then read with the expression conditioned on its category; the default, "
                  "as models/stranger_neutral.json; --no-category-mixture: the single Gaussian)")
      ->capture_default_str();
  train->add_option("--mixture-strength", t->train.mixture_strength,
                    "with --category-mixture: how far the mixture is trusted (0: the single "
                    "Gaussian, 1: the full mixture)")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 1.0));
  train->add_flag("--mirror-average,!--no-mirror-average", t->train.mirror_average,
                  "read a still's neutral from the face and from its mirror image and average the "
                  "two; video frames are read once (the default, as models/stranger_neutral.json "
                  "since the sixth round)")
      ->capture_default_str();
  train->callback([t, rc] { *rc = RunTrain(*t); });
}

void AddCalibrateCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* sub = app.add_subcommand(
      "calibrate", "the person's neutral face from a recording or the camera -> a profile for --neutral");
  sub->add_option("--source", o->source, "video file, image folder or camera (/dev/videoN)")->required();
  RefuseInputs(sub->add_option("-o,--output", o->output, "profile JSON (e.g. me.neutral.json)"), sub)->required();
  sub->add_option("--seconds", o->seconds, "seconds to use (default: the whole file; camera: 5)")
      ->check(FiniteNonNegative());
  sub->callback([o, rc] { *rc = RunCalibrate(*o); });
}

}  // namespace padface::app
