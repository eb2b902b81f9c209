#pragma once
// One `padface render` request without a command line: what to draw (one
// expression, a contact sheet, a measured photo beside the avatar, a
// trajectory video), the view, and where it goes (a PNG or video file, or a
// GLFW window). The front end loads the models (and applies its gain);
// RunRenderJob checks every value, draws and writes, and returns the report
// to print. In padface_runtime_render.
// THREAD SAFETY: one thread (one EGL context) per call.

#include <functional>
#include <string>

#include "padface/core/model_files.h"
#include "padface/core/status.h"
#include "padface/runtime/avatar_renders.h"

namespace padface::runtime {

enum class RenderKind {
  kExpression,     // `expression` (none given: the resting face) as a PNG or in a window
  kWordSheet,      // the paper's Figure 8 words, PAD under each
  kCategorySheet,  // the seven JAFFE categories at their PAD
  kPepsOf,         // `peps_of`: photo | raw | clean (WritePepsOf)
  kTrajectory,     // `trajectory` CSV -> video at `fps`
};

struct RenderJob {
  RenderKind kind = RenderKind::kExpression;
  ExpressionInput expression;
  ViewInput view;
  std::string output;      // the PNG or video; with `window`, optional (the last frame)
  bool window = false;     // kExpression only: show it in a window
  double seconds = 0.0;    // window: close after this long (0: when closed), 0..1e6
  bool landmarks = false;  // kExpression: the projected landmarks; kPepsOf with parts: dlib's
  std::string trajectory;
  bool ignore_extra_columns = false;  // kTrajectory: read past unknown columns
  double fps = 25.0;                  // kTrajectory, 1e-3..240
  PepsOfOptions peps_of;              // kPepsOf; raw_gain 1e-3..4
  std::function<bool()> stop;         // kTrajectory: asked before every frame (may be empty)
};

// The checks of `job` that need no model, file or GL (the view, the rates,
// the window, the outputs against the inputs): every error is a usage error
// naming the option. RunRenderJob makes them first; a front end may make them
// before loading its models.
Status CheckRenderJob(const RenderJob& job);

// Draws and writes `job`; returns the lines to print ("wrote ..."). Errors
// name the option or file; *usage_error is set when a value's form or range
// is wrong (a size, an angle, a rate, an output naming an input, a PAD),
// not when drawing or writing fails. An interrupted trajectory is an error
// saying how many frames the (playable) video holds.
Expected<std::string> RunRenderJob(const RenderJob& job, const PadPepModel& pad_pep,
                                   const PepFapTemplates& templates, bool* usage_error);

}  // namespace padface::runtime
