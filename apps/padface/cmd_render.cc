// padface render: draws the avatar for a PAD, an emotion word, PEPs or FAPs,
// as a PNG, a labelled contact sheet (the paper's Figure 8 words, or the
// seven JAFFE categories) or a video of a PAD/PEP trajectory (the CSV format:
// runtime::LoadTrajectory in padface/runtime/avatar_renders.h; PEPs linearly
// interpolated between key frames, rendered at --fps); or shows it in a
// window. Every face goes through the avatar's expression synthesis
// (AvatarFaps: the template file's resting face, secondary FAPs and gain;
// --gain overrides the gain), except --fap, which draws the FAPs as given.
// --peps-of IMAGE measures a photo (tracker, PEPs, PAD) and shows it beside
// the avatar driven by its measured PEPs (raw) and by its estimated PAD
// (clean).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/core.h>

#include "commands.h"
#include "model_options.h"
#include "pipeline_flags.h"
#include "padface/runtime/avatar_renders.h"
#include "padface/core/csv.h"
#include "padface/core/frame_columns.h"
#include "padface/core/emotion_words.h"
#include "padface/core/io.h"
#include "padface/core/text.h"
#include "padface/synth/avatar.h"
#include "padface/synth/export.h"
#include "padface/synth/forward.h"
#include "stop_signal.h"

namespace padface::app {
using synth::ApplyGain;
using synth::Avatar;
using synth::AvatarFaps;
using synth::CameraOptions;
using synth::PadToPeps;
using synth::WritePng;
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
  bool parts = false;                // --parts: also STEM.photo.png, STEM.raw.png, STEM.clean.png
  ModelPaths models;
};

struct Models {
  PadPepModel pad_pep;
  PepFapTemplates pep_fap;
};

int Fail(const std::string& msg, int code = kExitFailure) {
  std::cerr << "padface render: " << msg << "\n";
  return code;
}

// --peps-of IMAGE [--neutral IMG...]: photo | avatar raw (measured PEPs) |
// avatar clean (PEPs of the estimated PAD), one PNG; prints both.
int RenderPepsOf(const RenderCmdOptions& o, const Models& models, const Avatar& avatar,
                 const CameraOptions& cam) {
  runtime::PepsOfOptions po;
  po.photo = o.peps_of;
  po.at = o.at;
  po.neutral = o.neutral;
  po.parts = o.parts;
  if (o.raw != "faps" && o.raw != "peps")
    return Fail("--raw: expected faps or peps, got '" + o.raw + "'", kExitUsage);
  if (Status st = CheckNumberOption("--raw-gain", o.raw_gain, 1e-3, 4.0); !st)
    return Fail(st.error().message, kExitUsage);
  po.raw_from_peps = o.raw == "peps";
  po.raw_gain = o.raw_gain;
  auto r = runtime::RenderPepsOf(po, models.pad_pep, models.pep_fap, avatar, cam,
                                 o.size == "640x480");
  if (!r) return Fail(WithFlagNames(r.error().message));
  auto text = runtime::WritePepsOf(&*r, o.output, o.parts, o.landmarks, po.raw_from_peps);
  if (!text) return Fail(text.error().message);
  fmt::print("{}", *text);
  return kExitOk;
}

int RunRender(const RenderCmdOptions& o) {
  auto camera = runtime::RenderCamera({o.size, o.yaw, o.pitch, o.roll, o.zoom});
  if (!camera) return Fail(camera.error().message, kExitUsage);
  const CameraOptions& cam = *camera;
  for (const auto& [name, v, lo, hi] :
       {std::tuple{"--fps", o.fps, 1e-3, 240.0}, {"--seconds", o.seconds, 0.0, 1e6}}) {
    if (Status st = CheckNumberOption(name, v, lo, hi); !st)
      return Fail(st.error().message, kExitUsage);
  }
  if (Status st = CheckOutputNotInput(o.output, "-o", {o.trajectory}); !st)
    return Fail(st.error().message, kExitUsage);
  auto pad_pep = LoadPadPep(o.models);
  if (!pad_pep) return Fail(pad_pep.error().message);
  auto pep_fap = LoadPepFap(o.models);
  if (!pep_fap) return Fail(pep_fap.error().message);
  Status g = ApplyGain(o.gain, &*pep_fap);
  if (!g) return Fail(g.error().message, kExitUsage);
  const Models models{*pad_pep, *pep_fap};

  auto avatar = Avatar::Build();
  if (!avatar) return Fail(avatar.error().message);

  if (o.sheet || o.categories) {
    auto sheet = runtime::RenderExpressionSheet(
        o.categories ? runtime::SheetKind::kCategories : runtime::SheetKind::kWords,
        models.pad_pep, models.pep_fap, *avatar, cam, o.size == "640x480");
    if (!sheet) return Fail(sheet.error().message);
    if (Status s = WritePng(o.output, sheet->image); !s) return Fail(s.error().message);
    fmt::print("wrote {} ({} expressions, {}x{})\n", o.output, sheet->cells, sheet->image.cols,
               sheet->image.rows);
    return kExitOk;
  }

  if (!o.peps_of.empty()) return RenderPepsOf(o, models, *avatar, cam);

  if (!o.trajectory.empty()) {
    auto tr = runtime::LoadTrajectory(o.trajectory, models.pad_pep, o.ignore_extra_columns);
    if (!tr) return Fail(tr.error().message);
    InstallStopSignals();
    auto video = runtime::RenderTrajectoryVideo(*tr, models.pep_fap, *avatar, cam, o.fps, o.output,
                                                [] { return StopRequested(); });
    if (!video) return Fail(video.error().message);
    if (video->stopped)
      return Fail(fmt::format("interrupted: {} written with the first {} of {} frames", o.output,
                              video->frames, video->planned));
    fmt::print("wrote {} ({} frames at {} fps, {}x{})\n", o.output, video->planned, o.fps,
               cam.width, cam.height);
    return kExitOk;
  }

  // One expression (no input: the avatar's resting neutral face).
  bool usage_error = false;
  auto expression = runtime::ExpressionOf({o.pad, o.emotion, o.pep, o.fap}, models.pad_pep,
                                          models.pep_fap, &usage_error);
  if (!expression) return Fail(expression.error().message, usage_error ? kExitUsage : kExitFailure);
  const Faps& faps = expression->faps;
  const std::string& label = expression->label;
  if (o.window) {
    auto shown = runtime::ShowFapsInWindow(*avatar, faps, cam, "padface: " + label, o.seconds,
                                           !o.output.empty());
    if (!shown) return Fail(shown.error().message);
    if (!o.output.empty()) {
      if (Status s = WritePng(o.output, shown->last); !s) return Fail(s.error().message);
    }
    fmt::print("window closed after {} frames ({})\n", shown->frames, shown->description);
    return kExitOk;
  }
  auto img = runtime::RenderFaps(*avatar, faps, cam, o.landmarks);
  if (!img) return Fail(img.error().message);
  if (Status s = WritePng(o.output, *img); !s) return Fail(s.error().message);
  fmt::print("wrote {} ({}x{}, {})\n", o.output, cam.width, cam.height, label);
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
    if (o->window && (o->sheet || o->categories || !o->peps_of.empty() || !o->trajectory.empty())) {
      std::cerr << "padface render: --window shows one expression (not --sheet/--categories/"
                   "--peps-of/--trajectory)\n";
      *rc = kExitUsage;
      return;
    }
    *rc = RunRender(*o);
  });
}

}  // namespace padface::app
