#include "padface/runtime/render_job.h"

#include <fmt/core.h>

#include <tuple>
#include <vector>

#include "padface/core/io.h"
#include "padface/core/text.h"
#include "padface/synth/avatar.h"
#include "padface/synth/export.h"

namespace padface::runtime {
namespace {

Status CheckJob(const RenderJob& job) {
  if (job.window && job.kind != RenderKind::kExpression)
    return Error{"--window shows one expression (not --sheet/--categories/--peps-of/--trajectory)"};
  if (job.output.empty() && !job.window) return Error{"give -o FILE (or --window)"};
  for (const auto& [name, v, lo, hi] :
       {std::tuple{"--fps", job.fps, 1e-3, 240.0}, {"--seconds", job.seconds, 0.0, 1e6},
        {"--raw-gain", job.peps_of.raw_gain, 1e-3, 4.0}}) {
    if (Status st = CheckNumberOption(name, v, lo, hi); !st) return st;
  }
  std::vector<std::string> inputs = job.peps_of.neutral;
  inputs.push_back(job.trajectory);
  inputs.push_back(job.peps_of.photo);
  if (Status st = CheckOutputNotInput(job.output, "-o", inputs); !st) return st;
  if (job.kind != RenderKind::kPepsOf || !job.peps_of.parts) return Status::Ok();
  for (const std::string& part : PepsOfPartPaths(job.output)) {
    if (Status st = CheckOutputNotInput(part, "--parts", inputs); !st) return st;
  }
  return Status::Ok();
}

Expected<std::string> RenderExpression(const RenderJob& job, const PadPepModel& pad_pep,
                                       const PepFapTemplates& templates,
                                       const synth::Avatar& avatar,
                                       const synth::CameraOptions& cam, bool* usage_error) {
  auto expression = ExpressionOf(job.expression, pad_pep, templates, usage_error);
  if (!expression) return expression.error();
  const std::string& label = expression->label;
  if (job.window) {
    auto shown = ShowFapsInWindow(avatar, expression->faps, cam, "padface: " + label, job.seconds,
                                  !job.output.empty());
    if (!shown) return shown.error();
    if (!job.output.empty()) {
      if (Status s = synth::WritePng(job.output, shown->last); !s) return s.error();
    }
    return fmt::format("window closed after {} frames ({})\n", shown->frames, shown->description);
  }
  auto img = RenderFaps(avatar, expression->faps, cam, job.landmarks);
  if (!img) return img.error();
  if (Status s = synth::WritePng(job.output, *img); !s) return s.error();
  return fmt::format("wrote {} ({}x{}, {})\n", job.output, cam.width, cam.height, label);
}

}  // namespace


Status CheckRenderJob(const RenderJob& job) {
  if (auto camera = RenderCamera(job.view); !camera) return camera.error();
  return CheckJob(job);
}

Expected<std::string> RunRenderJob(const RenderJob& job, const PadPepModel& pad_pep,
                                   const PepFapTemplates& templates, bool* usage_error) {
  *usage_error = true;
  if (Status st = CheckRenderJob(job); !st) return st.error();
  auto camera = RenderCamera(job.view);
  const synth::CameraOptions& cam = *camera;
  *usage_error = false;
  auto avatar = synth::Avatar::Build();
  if (!avatar) return avatar.error();
  const bool compact = job.view.size == "640x480";

  switch (job.kind) {
    case RenderKind::kWordSheet:
    case RenderKind::kCategorySheet: {
      auto sheet = RenderExpressionSheet(
          job.kind == RenderKind::kCategorySheet ? SheetKind::kCategories : SheetKind::kWords,
          pad_pep, templates, *avatar, cam, compact);
      if (!sheet) return sheet.error();
      if (Status s = synth::WritePng(job.output, sheet->image); !s) return s.error();
      return fmt::format("wrote {} ({} expressions, {}x{})\n", job.output, sheet->cells,
                         sheet->image.cols, sheet->image.rows);
    }
    case RenderKind::kPepsOf: {
      auto r = RenderPepsOf(job.peps_of, pad_pep, templates, *avatar, cam, compact);
      if (!r) return r.error();
      return WritePepsOf(&*r, job.output, job.peps_of.parts, job.landmarks,
                         job.peps_of.raw_from_peps);
    }
    case RenderKind::kTrajectory: {
      auto tr = LoadTrajectory(job.trajectory, pad_pep, job.ignore_extra_columns);
      if (!tr) return tr.error();
      auto video = RenderTrajectoryVideo(*tr, templates, *avatar, cam, job.fps, job.output, job.stop);
      if (!video) return video.error();
      if (video->stopped && video->frames == 0)
        return Error{fmt::format("interrupted before the first frame: {} not written",
                                 job.output)};
      if (video->stopped)
        return Error{fmt::format("interrupted: {} written with the first {} of {} frames",
                                 job.output, video->frames, video->planned)};
      return fmt::format("wrote {} ({} frames at {} fps, {}x{})\n", job.output, video->planned,
                         job.fps, cam.width, cam.height);
    }
    case RenderKind::kExpression:
      break;
  }
  return RenderExpression(job, pad_pep, templates, *avatar, cam, usage_error);
}

}  // namespace padface::runtime
