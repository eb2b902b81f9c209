// padface render: draws the avatar for a PAD, an emotion word, PEPs or FAPs,
// as a PNG, a labelled contact sheet (the paper's Figure 8 words, or the
// seven JAFFE categories) or a video of a PAD/PEP trajectory (the CSV format:
// runtime::LoadTrajectory in padface/runtime/avatar_renders.h; PAD (or PEPs)
// linearly interpolated between key frames, rendered at --fps); or shows it in a
// window. Every face goes through the avatar's expression synthesis
// (AvatarFaps: the template file's resting face, secondary FAPs and gain;
// --gain overrides the gain), except --fap, which draws the FAPs as given.
// --peps-of IMAGE measures a photo (tracker, PEPs, PAD) and shows it beside
// the avatar driven by its measured PEPs (raw) and by its estimated PAD
// (clean).
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "commands.h"
#include "model_options.h"
#include "padface/runtime/render_job.h"
#include "padface/synth/forward.h"
#include "pipeline_flags.h"
#include "stop_signal.h"

namespace padface::app {
using synth::ApplyGain;
namespace {

struct RenderCmdOptions {
  std::string pad, emotion, pep, fap;
  double yaw = 0, pitch = 0, roll = 0;
  double zoom = 1.0;
  std::string size = "640x480";
  std::string output;
  bool sheet = false;
  std::string trajectory;
  bool ignore_extra_columns = false;  // --trajectory: read past unknown columns
  double fps = 25.0;
  bool window = false;
  double seconds = 0.0;  // window: close after this long (0: when closed)
  bool landmarks = false;
  std::string gain;                  // --gain (empty: the template file's)
  bool categories = false;           // --categories: the 7 JAFFE category PADs
  std::string peps_of;               // --peps-of IMAGE
  std::vector<std::string> neutral;  // --neutral IMG... (with --peps-of)
  double at = -1.0;                  // --at SECONDS: the video frame for --peps-of (< 0: middle)
  std::string raw = "peps";          // --raw peps|faps (with --peps-of)
  double raw_gain = 1.0;             // --raw-gain G (with --peps-of --raw faps)
  bool lips_from_image = false;      // --lips-from-image (with --peps-of)
  bool parts = false;                // --parts: also STEM.photo.png, STEM.raw.png, STEM.clean.png
  ModelPaths models;
};

int Fail(const std::string& msg, int code = kExitFailure) {
  std::cerr << "padface render: " << msg << "\n";
  return code;
}

int RunRender(const RenderCmdOptions& o) {
  using runtime::RenderKind;
  runtime::RenderJob job;
  job.kind = o.categories          ? RenderKind::kCategorySheet
             : o.sheet             ? RenderKind::kWordSheet
             : !o.peps_of.empty()    ? RenderKind::kPepsOf
             : !o.trajectory.empty() ? RenderKind::kTrajectory
                                     : RenderKind::kExpression;
  job.expression = {o.pad, o.emotion, o.pep, o.fap};
  job.view = {o.size, o.yaw, o.pitch, o.roll, o.zoom};
  job.output = o.output;
  job.window = o.window;
  job.seconds = o.seconds;
  job.landmarks = o.landmarks;
  job.trajectory = o.trajectory;
  job.ignore_extra_columns = o.ignore_extra_columns;
  job.fps = o.fps;
  job.peps_of = {o.peps_of, o.at, o.neutral, o.parts, o.raw == "peps", o.raw_gain,
                 o.lips_from_image};
  if (o.raw != "faps" && o.raw != "peps")
    return Fail("--raw: expected faps or peps, got '" + o.raw + "'", kExitUsage);
  if (Status st = runtime::CheckRenderJob(job); !st) return Fail(st.error().message, kExitUsage);
  if (job.kind == RenderKind::kTrajectory) {
    InstallStopSignals();
    job.stop = [] { return StopRequested(); };
  }
  auto pad_pep = LoadPadPep(o.models);
  if (!pad_pep) return Fail(pad_pep.error().message);
  auto pep_fap = LoadPepFap(o.models);
  if (!pep_fap) return Fail(pep_fap.error().message);
  if (Status g = ApplyGain(o.gain, &*pep_fap); !g) return Fail(g.error().message, kExitUsage);
  bool usage_error = false;
  auto report = runtime::RunRenderJob(job, *pad_pep, *pep_fap, &usage_error);
  if (!report)
    return Fail(WithFlagNames(report.error().message), usage_error ? kExitUsage : kExitFailure);
  fmt::print("{}", *report);
  return kExitOk;
}

}  // namespace

void AddRenderCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<RenderCmdOptions>();
  CLI::App* sub = app.add_subcommand(
      "render", "draw the avatar: PAD / emotion word / PEPs / FAPs to PNG, a contact sheet, a video "
                "or a window");
  auto* pad = sub->add_option("--pad", o->pad, "P,A,D, each in [-1, 1]");
  auto* emo = sub->add_option("--emotion", o->emotion, "an emotion word (happy, rm:angry, ...)");
  auto* pep = sub->add_option("--pep", o->pep, "PEP values, e.g. 3.1=0.6,1.1L=0.5 (others 0)");
  auto* fap = sub->add_option("--fap", o->fap, "raw MPEG-4 FAPs in avatar FAPU, e.g. 3=400,33=200");
  auto* sheet = sub->add_flag("--sheet", o->sheet,
                              "contact sheet of the paper's emotion words (Figure 8), PAD under each");
  auto* traj = sub->add_option("--trajectory", o->trajectory,
                               "CSV with columns time,P,A,D or time,<PEP codes> (seconds; "
                               "linear interpolation; analyze output: its P,A,D) -> video "
                               "(-o x.mp4)");
  sub->add_flag("--ignore-extra-columns", o->ignore_extra_columns,
                "--trajectory: read past columns outside the per-frame schema");
  auto* cats = sub->add_flag("--categories", o->categories,
                             "contact sheet of the seven JAFFE categories at their PAD (Table 6)");
  auto* of = sub->add_option("--peps-of", o->peps_of,
                             "measure a photo and show it | the avatar raw (its PEPs) | clean (its PAD)");
  sub->add_option("--neutral", o->neutral, "with --peps-of: the person's neutral image(s)")
      ->needs(of);
  sub->add_option("--at", o->at, "with --peps-of VIDEO: the frame at this time, seconds "
                                 "(default: the middle)")
      ->needs(of);
  sub->add_option("--raw", o->raw,
                  "with --peps-of: the raw avatar from the measured PEPs (peps, default) or "
                  "from the landmarks' FAPs redrawn on the avatar (faps: faithful to the face)")
      ->needs(of);
  sub->add_flag("--lips-from-image", o->lips_from_image, std::string("with --peps-of: ") + kLipsFromImageHelp)
      ->needs(of);
  sub->add_option("--raw-gain", o->raw_gain,
                  "with --peps-of --raw faps: multiplies the face's displacements (default 1)")
      ->needs(of);
  sub->add_flag("--parts", o->parts, "with --peps-of: also write STEM.photo.png, STEM.raw.png and "
                                     "STEM.clean.png (640x480 renders) next to -o")
      ->needs(of);
  sub->add_option("--gain", o->gain,
                  "expressiveness gain: G and/or GROUP=G (brow, eye, gaze, mouth, jaw, or a PEP "
                  "without side, e.g. 1.3), on top of the template file's (default: its \"avatar\")");
  std::vector<CLI::Option*> inputs = {pad, emo, pep, fap, sheet, traj, cats, of};
  for (auto* a : inputs)
    for (auto* b : inputs)
      if (a != b) a->excludes(b);
  sub->add_option("--yaw", o->yaw, "pose yaw, degrees (> 0: toward the avatar's left)");
  sub->add_option("--pitch", o->pitch, "pose pitch, degrees (> 0: looks down)");
  sub->add_option("--roll", o->roll, "pose roll, degrees (> 0: tilts toward its right)");
  sub->add_option("--size", o->size, "image size WxH (default 640x480)");
  sub->add_option("--zoom", o->zoom, "zoom factor, 1 = the whole head (default), 2 = the face");
  sub->add_option("-o,--output", o->output, "output .png (or .mp4/.avi with --trajectory)");
  sub->add_option("--fps", o->fps, "video frame rate for --trajectory (default 25)");
  sub->add_flag("--window", o->window, "show in a GLFW window (needs a display) instead of a file");
  sub->add_option("--seconds", o->seconds, "with --window: close after this many seconds");
  sub->add_flag("--landmarks", o->landmarks,
                "draw the 68 projected landmarks on the PNG (with --peps-of --parts: the "
                "tracker's landmarks on STEM.photo.png)");
  AddModelOptions(sub, &o->models);
  sub->callback([o, rc, sub] {
    if (o->output.empty() && !o->window) {
      std::cerr << "padface render: give -o FILE (or --window)\n" << sub->help();
      *rc = kExitUsage;
      return;
    }
    *rc = RunRender(*o);
  });
}

}  // namespace padface::app
