#include "padface/runtime/avatar_renders.h"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <tuple>
#include <opencv2/imgproc.hpp>

#include "padface/capture/frame_source.h"
#include "padface/core/csv.h"
#include "padface/core/emotion_words.h"
#include "padface/core/faps.h"
#include "padface/core/frame_columns.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"
#include "padface/core/text.h"
#include "padface/runtime/faithful_retarget.h"
#include "padface/runtime/frame_pipeline.h"
#include "padface/synth/export.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"

namespace padface::runtime {
using synth::Avatar;
using synth::AvatarFaps;
using synth::AvatarFapsOfMeasured;
using synth::Camera;
using synth::CameraOptions;
using synth::ComposeSheet;
using synth::GlfwWindow;
using synth::HeadlessRenderer;
using synth::PadToPeps;
using synth::ProjectLandmarks;
using synth::RenderOptions;
using synth::Renderer;
using synth::SheetCell;
using synth::VideoExporter;
using synth::WindowOptions;

using capture::Frame;
using capture::OpenFrameSource;
using capture::SourceInfo;

Expected<Trajectory> LoadTrajectory(const std::string& path, const PadPepModel& pad_pep,
                                    bool ignore_extra_columns) {
  auto csv = CsvTable::Load(path);
  if (!csv) return csv.error();
  if (Status s = CheckFrameColumns(*csv, ignore_extra_columns); !s)
    return Error{s.error().message + " (--ignore-extra-columns reads past it)"};
  const auto tcol = csv->Column("time") ? csv->Column("time") : csv->Column("timestamp");
  if (!tcol) return Error{path + ": needs a 'time' (or 'timestamp') column (seconds)"};
  const auto pc = csv->Column("P"), ac = csv->Column("A"), dc = csv->Column("D");
  const bool pad_mode = pc && ac && dc;
  std::vector<std::pair<PepId, size_t>> pep_cols;
  for (size_t c = 0; c < csv->header().size(); ++c) {
    const std::string& name = csv->header()[c];
    if (auto id = PepFromCode(name)) pep_cols.push_back({*id, c});
  }
  if (!pad_mode && pep_cols.empty())
    return Error{path + ": needs columns P,A,D or PEP codes (1.1L, 3.1, ...)"};
  if (pad_mode) pep_cols.clear();  // analyze output: the estimated PAD drives the avatar
  Trajectory tr;
  tr.path = path;
  for (size_t r = 0; r < csv->rows(); ++r) {
    const std::string where = path + ":" + std::to_string(csv->LineOf(r));
    auto t = ParseDouble(csv->At(r, *tcol));
    if (!t) return Error{where + ": time: " + t.error().message};
    if (!tr.t.empty() && *t <= tr.t.back()) return Error{where + ": time must increase"};
    Peps peps;
    if (pad_mode) {
      Pad pad;
      const size_t cols[3] = {*pc, *ac, *dc};
      for (int i = 0; i < 3; ++i) {
        auto v = ParseDouble(csv->At(r, cols[i]));
        if (!v) return Error{where + ": " + v.error().message};
        pad[i] = *v;
      }
      if (!pad.InUnitBox()) return Error{where + ": PAD must lie in [-1, 1]^3"};
      peps = PadToPeps(pad_pep, pad);
      tr.pads.push_back(pad);
      tr.labels.push_back("PAD " + FormatPad(pad));
    } else {
      for (const auto& [id, c] : pep_cols) {
        auto v = ParseDouble(csv->At(r, c));
        if (!v) return Error{where + ": " + v.error().message};
        if (std::abs(*v) > 1.0) return Error{where + ": PEP values must lie in [-1, 1]"};
        peps[id] = *v;
      }
      tr.labels.push_back("");
    }
    tr.t.push_back(*t);
    tr.peps.push_back(peps);
  }
  if (tr.t.empty()) return Error{path + ": no rows"};
  if (pad_mode) tr.pad_pep = pad_pep;
  return tr;
}

Peps TrajectoryPepsAt(const Trajectory& tr, double t, size_t* segment) {
  size_t& seg = *segment;
  while (seg + 1 < tr.t.size() && tr.t[seg + 1] < t) ++seg;
  if (seg + 1 >= tr.t.size()) return tr.peps[seg];
  const double a = std::clamp((t - tr.t[seg]) / (tr.t[seg + 1] - tr.t[seg]), 0.0, 1.0);
  if (!tr.pads.empty()) {
    Pad pad;
    for (int i = 0; i < 3; ++i) pad[i] = (1 - a) * tr.pads[seg][i] + a * tr.pads[seg + 1][i];
    return PadToPeps(tr.pad_pep, pad);
  }
  Peps peps = tr.peps[seg];
  for (int i = 0; i < kPepCount; ++i)
    peps.values()[i] = (1 - a) * tr.peps[seg].values()[i] + a * tr.peps[seg + 1].values()[i];
  return peps;
}

Expected<TrajectoryVideo> RenderTrajectoryVideo(const Trajectory& tr,
                                                const PepFapTemplates& templates,
                                                const Avatar& avatar, const CameraOptions& cam,
                                                double fps, const std::string& output,
                                                const std::function<bool()>& stop) {
  const double t0 = tr.t.front(), t1 = tr.t.back();
  const double frames = std::floor((t1 - t0) * fps) + 1;
  if (!(frames <= kMaxTrajectoryFrames))
    return Error{fmt::format("{}: the trajectory spans {:.6g} s: {:.6g} frames at {:g} fps, more "
                             "than the limit of {:g} frames",
                             tr.path, t1 - t0, frames, fps, kMaxTrajectoryFrames)};
  TrajectoryVideo out;
  out.planned = std::max(1, static_cast<int>(frames));
  if (stop && stop()) {  // before anything is written: no file at all
    out.stopped = true;
    return out;
  }
  auto hr = HeadlessRenderer::Create(avatar);
  if (!hr) return hr.error();
  auto video = VideoExporter::Open(output, cam.width, cam.height, fps);
  if (!video) return video.error();
  const Camera camera(cam);
  size_t seg = 0;
  for (; out.frames < out.planned; ++out.frames) {
    if (stop && stop()) {
      out.stopped = true;
      break;
    }
    const double t = t0 + out.frames / fps;
    const Peps peps = TrajectoryPepsAt(tr, t, &seg);
    auto img = hr->Render(AvatarFaps(templates, peps), camera);
    if (!img) return img.error();
    cv::putText(*img, fmt::format("t {:.2f} s", t), cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX,
                0.6, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
    if (Status s = video->Add(*img); !s) return s.error();
  }
  if (Status s = video->Close(); !s) return s.error();
  return out;
}

const std::vector<CategoryPad>& JaffeCategoryPads() {
  static const std::vector<CategoryPad> kPads = {
      {"NEU", "neutral", {0.03, -0.04, -0.07}},  {"HAP", "happy", {0.63, 0.40, 0.29}},
      {"SAD", "sad", {-0.28, -0.12, -0.37}},     {"ANG", "angry", {-0.59, 0.08, 0.47}},
      {"DIS", "disgusted", {-0.59, -0.01, 0.40}}, {"FEA", "fearful", {-0.08, 0.18, -0.39}},
      {"SUR", "surprised", {0.41, 0.55, 0.19}},
  };
  return kPads;
}

CameraOptions SheetCellCamera(const CameraOptions& camera, bool compact) {
  CameraOptions cell = camera;
  if (compact) {
    cell.width = 300;
    cell.height = 330;
  }
  cell.view_height_mm = 270;
  cell.look_at_mm = Eigen::Vector3d(0, -10, 40);
  return cell;
}

namespace {
RenderOptions FlatBackground() {  // a calmer, smaller sheet
  RenderOptions ro;
  ro.background_top = ro.background_bottom = Eigen::Vector3f(0.80f, 0.83f, 0.87f);
  return ro;
}
}  // namespace

Expected<ExpressionSheet> RenderExpressionSheet(SheetKind kind, const PadPepModel& pad_pep,
                                                const PepFapTemplates& templates,
                                                const Avatar& avatar, const CameraOptions& cam,
                                                bool compact) {
  auto hr = HeadlessRenderer::Create(avatar, FlatBackground());
  if (!hr) return hr.error();
  std::vector<SheetCell> cells;
  const Camera camera(SheetCellCamera(cam, compact));
  auto add_cell = [&](const Pad* pad, const std::string& title) -> Status {
    const Peps peps = pad ? PadToPeps(pad_pep, *pad) : Peps{};
    auto img = hr->Render(AvatarFaps(templates, peps), camera);
    if (!img) return img.error();
    const Pad shown = pad ? *pad : Pad{0, 0, 0};
    cells.push_back(
        {*img, title, fmt::format("P {:.2f} A {:.2f} D {:.2f}", shown.p, shown.a, shown.d)});
    return Status::Ok();
  };
  std::string heading;
  int columns = 5;
  if (kind == SheetKind::kCategories) {
    for (const CategoryPad& c : JaffeCategoryPads()) {
      if (Status s = add_cell(&c.pad, std::string(c.name) + " (" + c.code + ")"); !s)
        return s.error();
    }
    heading = "padface: the seven JAFFE categories at their PAD (paper Table 6)";
    columns = 4;
  } else {
    std::vector<EmotionWord> words;
    // The paper's six basic emotions first (Figure 8 order), then the others.
    for (auto n : {"Happy", "Surprise", "Sad", "Scared", "Angry", "Disgusting"})
      if (auto w = FindWord(n)) words.push_back(*w);
    for (const EmotionWord& w : Words(Vocabulary::kPaper)) {
      bool have = false;
      for (const auto& x : words) have = have || x.name == w.name;
      if (!have) words.push_back(w);
    }
    if (Status s = add_cell(nullptr, "Neutral"); !s) return s.error();
    for (const EmotionWord& w : words) {
      if (Status s = add_cell(&w.pad, std::string(w.name)); !s) return s.error();
    }
    heading = "padface: PAD-driven expressions (paper Fig. 8 words; PAD under each)";
  }
  auto sheet = ComposeSheet(cells, columns, heading);
  if (!sheet) return sheet.error();
  return ExpressionSheet{std::move(*sheet), static_cast<int>(cells.size())};
}

cv::Mat PhotoCell(const cv::Mat& photo, const std::optional<Landmarks68>& lm, int w, int h) {
  cv::Rect2d roi(0, 0, photo.cols, photo.rows);
  if (lm) {
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (const Point2& p : *lm) {
      x0 = std::min(x0, p.x); y0 = std::min(y0, p.y);
      x1 = std::max(x1, p.x); y1 = std::max(y1, p.y);
    }
    const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2 - 0.12 * (y1 - y0);
    const double half_h = 0.95 * std::max(y1 - y0, (x1 - x0) * h / w);
    const double half_w = half_h * w / h;
    roi = cv::Rect2d(cx - half_w, cy - half_h, 2 * half_w, 2 * half_h) &
          cv::Rect2d(0, 0, photo.cols, photo.rows);
  }
  const cv::Mat crop = photo(cv::Rect(roi));
  const double scale = std::min(static_cast<double>(w) / crop.cols, static_cast<double>(h) / crop.rows);
  cv::Mat scaled;
  cv::resize(crop, scaled, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::Mat cell(h, w, CV_8UC3, cv::Scalar(205, 210, 214));
  scaled.copyTo(cell(cv::Rect((w - scaled.cols) / 2, (h - scaled.rows) / 2, scaled.cols, scaled.rows)));
  return cell;
}

Expected<cv::Mat> ReadStillOrFrame(const std::string& path, double at) {
  auto src = OpenFrameSource(path);
  if (!src) return src.error();
  const SourceInfo info = (*src)->info();
  if (info.kind == capture::SourceKind::kImageSequence)
    return Error{path + " is a folder of images: name one image (or a video and --at)"};
  if (info.is_still && at >= 0) return Error{"--at is for a video, " + path + " is an image"};
  double want = at;
  if (want < 0 && !info.is_still) {
    want = (info.fps > 0 && info.frame_count > 0) ? 0.5 * info.frame_count / info.fps : 0.0;
  }
  std::optional<Frame> best;
  while (true) {
    auto f = (*src)->Next();
    if (!f) return f.error();
    if (!*f) break;
    const bool first = !best;
    best = std::move(**f);
    if (info.is_still || (!first && best->timestamp_s >= want) || (first && want <= 0)) break;
  }
  if (!best) return Error{path + ": no frame"};
  if (!info.is_still && best->timestamp_s + 1.0 < want)
    return Error{path + ": --at " + fmt::format("{:g}", want) + " s is past the end (" +
                 fmt::format("{:.2f}", best->timestamp_s) + " s)"};
  return best->image_bgr;
}

Expected<PepsOf> RenderPepsOf(const PepsOfOptions& o, const PadPepModel& pad_pep,
                              const PepFapTemplates& templates, const Avatar& avatar,
                              const CameraOptions& cam, bool compact) {
  auto photo = ReadStillOrFrame(o.photo, o.at);
  if (!photo) return Error{"--peps-of: " + photo.error().message};
  PipelineOptions po;
  po.neutral_images = o.neutral;
  po.temporal = false;
  po.analyzer.measure.lips_from_image = o.lips_from_image;
  auto pipeline = FramePipeline::Create(po, templates, pad_pep, /*is_still=*/true);
  if (!pipeline) return pipeline.error();
  Frame frame;
  frame.image_bgr = *photo;
  auto r = pipeline->Process(frame);
  if (!r) return Error{o.photo + ": " + r.error().message};
  if (!r->ok || !r->analysis.has_peps)
    return Error{o.photo + ": no face with PEPs found (dlib found no usable face)"};
  PepsOf out;
  out.raw = r->analysis.peps.value;
  out.observed = r->analysis.observed_faps;
  if (r->analysis.track.landmarks_px) out.landmarks_px = *r->analysis.track.landmarks_px;
  out.pad = r->estimate.pad;
  const Peps clean = PadToPeps(pad_pep, out.pad);
  for (double v : out.raw.values())
    if (!std::isfinite(v)) return Error{o.photo + ": measured PEPs are not finite"};

  auto hr = HeadlessRenderer::Create(avatar, FlatBackground());
  if (!hr) return hr.error();
  const CameraOptions cell_cam = SheetCellCamera(cam, compact);
  const Camera camera(cell_cam);
  if (o.raw_from_peps) {
    out.raw_faps = AvatarFapsOfMeasured(templates, out.raw);
  } else {
    FaithfulRetargetOptions fo;
    fo.gain = o.raw_gain;
    fo.relinearize = 2;  // one still: the exact solve (faithful_retarget.h)
    auto retarget = FaithfulRetargeter::Create(avatar, templates, fo);
    if (!retarget) return retarget.error();
    const FaithfulFaps ff = retarget->Retarget(out.observed, out.raw);
    out.raw_faps = ff.faps;
    out.raw_residual_hf = ff.residual_hf;
    out.raw_target_hf = ff.target_hf;
  }
  auto raw_img = hr->Render(out.raw_faps, camera);
  if (!raw_img) return raw_img.error();
  auto clean_img = hr->Render(AvatarFaps(templates, clean), camera);
  if (!clean_img) return clean_img.error();
  const auto word = NearestWords(out.pad, Vocabulary::kPaper, 1);
  out.word = word.empty() ? "" : std::string(word[0].word.name);
  const Peps& raw = out.raw;
  const Pad& pad = out.pad;
  std::vector<SheetCell> cells;
  const std::string name = o.photo.substr(o.photo.find_last_of('/') + 1);
  cells.push_back(
      {PhotoCell(*photo, r->analysis.track.landmarks_px, cell_cam.width, cell_cam.height), name,
       o.neutral.empty() ? "stranger neutral" : "neutral given"});
  cells.push_back({*raw_img, o.raw_from_peps ? "raw (measured PEPs)" : "raw (landmark FAPs)",
                   fmt::format("3.1 {:+.2f} 3.2 {:+.2f} 1.1 {:+.2f}", raw[PepId::k3_1],
                               raw[PepId::k3_2], (raw[PepId::k1_1L] + raw[PepId::k1_1R]) / 2)});
  cells.push_back({*clean_img, "clean (PAD)",
                   fmt::format("P {:+.2f} A {:+.2f} D {:+.2f} {}", pad.p, pad.a, pad.d, out.word)});
  auto sheet = ComposeSheet(cells, 3, "padface render --peps-of: photo | raw | clean");
  if (!sheet) return sheet.error();
  out.sheet = std::move(*sheet);
  if (o.parts) {  // full-size images, e.g. for an independent classifier
    const Camera full(cam);
    auto raw_full = hr->Render(out.raw_faps, full);
    if (!raw_full) return raw_full.error();
    auto clean_full = hr->Render(AvatarFaps(templates, clean), full);
    if (!clean_full) return clean_full.error();
    out.photo = *photo;
    out.raw_full = std::move(*raw_full);
    out.clean_full = std::move(*clean_full);
  }
  return out;
}

Expected<cv::Mat> RenderFaps(const Avatar& avatar, const Faps& faps, const CameraOptions& camera,
                             bool landmarks) {
  auto hr = HeadlessRenderer::Create(avatar);
  if (!hr) return hr.error();
  synth::AvatarFrame frame = avatar.NeutralFrame();
  avatar.Deform(faps, &frame);
  const Camera cam(camera);
  auto img = hr->Render(frame, cam);
  if (!img) return img.error();
  if (landmarks) DrawLandmarkDots(ProjectLandmarks(avatar, frame, cam), 2, &*img);
  return *img;
}

Expected<WindowShow> ShowFapsInWindow(const Avatar& avatar, const Faps& faps,
                                      const CameraOptions& camera, const std::string& title,
                                      double seconds, bool keep_last) {
  WindowOptions wo;
  wo.width = camera.width;
  wo.height = camera.height;
  wo.title = title;
  auto win = GlfwWindow::Create(wo);
  if (!win) return win.error();
  auto r = Renderer::Create(avatar);
  if (!r) return r.error();
  synth::AvatarFrame frame = avatar.NeutralFrame();
  avatar.Deform(faps, &frame);
  const Camera cam(camera);
  const auto start = std::chrono::steady_clock::now();
  WindowShow out;
  while (!(*win)->ShouldClose()) {
    if (Status s = r->Draw(frame, cam); !s) return s.error();
    r->BlitToDefault((*win)->framebuffer_width(), (*win)->framebuffer_height());
    (*win)->SwapBuffers();
    (*win)->PollEvents();
    ++out.frames;
    const int key = (*win)->TakeKey();
    if (key == 256 /* GLFW_KEY_ESCAPE */ || key == 'Q') break;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (seconds > 0 && el >= seconds) break;
  }
  if (keep_last) {
    auto img = r->ReadImage();
    if (!img) return img.error();
    out.last = *img;
  }
  out.description = (*win)->Describe();
  return out;
}

namespace {
// `path` with its extension (if any, after the last '/') replaced by `suffix`.
std::string WithSuffix(const std::string& path, const std::string& suffix) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? path.substr(0, dot) : path) + suffix;
}
}  // namespace

std::vector<std::string> PepsOfPartPaths(const std::string& output) {
  return {WithSuffix(output, ".photo.png"), WithSuffix(output, ".raw.png"),
          WithSuffix(output, ".clean.png")};
}

Expected<std::string> WritePepsOf(PepsOf* r, const std::string& output, bool parts,
                                  bool landmarks, bool raw_from_peps) {
  if (Status s = synth::WritePng(output, r->sheet); !s) return s.error();
  if (parts) {
    if (landmarks) DrawLandmarkDots(r->landmarks_px, 2, &r->photo);
    const std::vector<std::string> paths = PepsOfPartPaths(output);
    const cv::Mat* images[] = {&r->photo, &r->raw_full, &r->clean_full};
    for (size_t i = 0; i < paths.size(); ++i) {
      if (Status s = synth::WritePng(paths[i], *images[i]); !s) return s.error();
    }
  }
  std::string peps_text;
  for (int i = 0; i < kPepCount; ++i)
    peps_text += fmt::format("{}{}={:+.2f}", i ? "," : "", Info(PepAt(i)).code, r->raw.values()[i]);
  const Pad& pad = r->pad;
  std::string text = fmt::format(
      "wrote {}\nmeasured PEPs {}\nestimated PAD {:+.2f},{:+.2f},{:+.2f} (nearest word {})\n", output,
      peps_text, pad.p, pad.a, pad.d, r->word.empty() ? "-" : r->word);
  if (!raw_from_peps)
    text += fmt::format(
        "raw avatar: landmark FAPs, misfit {:.4f} of a displacement of {:.4f} (RMS, eye distances)\n",
        r->raw_residual_hf, r->raw_target_hf);
  return text;
}

void DrawLandmarkDots(const Landmarks68& landmarks_px, int radius, cv::Mat* image) {
  for (const Point2& p : landmarks_px)
    cv::circle(*image, cv::Point2d(p.x, p.y), radius, cv::Scalar(0, 255, 0), -1, cv::LINE_AA);
}

Expected<Expression> ExpressionOf(const ExpressionInput& in, const PadPepModel& pad_pep,
                                  const PepFapTemplates& templates, bool* usage_error) {
  *usage_error = true;
  Expression e{AvatarFaps(templates, Peps{}), "neutral"};
  if (!in.pad.empty() || !in.emotion.empty()) {
    Pad pad;
    if (!in.pad.empty()) {
      auto p = ParsePad(in.pad);
      if (!p) return Error{"--pad: " + p.error().message};
      pad = *p;
    } else {
      auto w = FindWord(in.emotion);
      if (!w) {
        *usage_error = false;
        return Error{"--emotion: " + w.error().message};
      }
      pad = w->pad;
    }
    if (!pad.InUnitBox())
      return Error{"--pad: PAD must lie in [-1, 1]^3, got " + FormatPad(pad)};
    e = {AvatarFaps(templates, PadToPeps(pad_pep, pad)), "PAD " + FormatPad(pad)};
  } else if (!in.pep.empty()) {
    auto p = ParsePepAssignments(in.pep);
    if (!p) return Error{"--pep: " + p.error().message};
    for (double v : p->values())
      if (std::abs(v) > 1.0) return Error{"--pep: values must lie in [-1, 1]"};
    e = {AvatarFaps(templates, *p), "PEP " + in.pep};
  } else if (!in.fap.empty()) {
    auto f = ParseFapAssignments(in.fap);
    if (!f) return Error{"--fap: " + f.error().message};
    e = {*f, "FAP " + in.fap};
  }
  *usage_error = false;
  return e;
}

Expected<CameraOptions> RenderCamera(const ViewInput& view) {
  const std::string& s = view.size;
  const auto x = s.find('x');
  if (x == std::string::npos) return Error{"--size must be WxH, got '" + s + "'"};
  auto w = ParseInt(s.substr(0, x)), h = ParseInt(s.substr(x + 1));
  if (!w || !h || *w < 64 || *h < 64 || *w > 4096 || *h > 4096)
    return Error{"--size must be WxH with each in 64..4096, got '" + s + "'"};
  for (const auto& [name, v, lo, hi] :
       {std::tuple{"--yaw", view.yaw, -90.0, 90.0}, {"--pitch", view.pitch, -90.0, 90.0},
        {"--roll", view.roll, -180.0, 180.0}}) {
    if (Status st = CheckNumberOption(name, v, lo, hi); !st) return st.error();
  }
  if (!(view.zoom >= 0.5 && view.zoom <= 8.0)) return Error{"--zoom must be in [0.5, 8]"};
  CameraOptions cam;
  cam.width = static_cast<int>(*w);
  cam.height = static_cast<int>(*h);
  cam.yaw_deg = view.yaw;
  cam.pitch_deg = view.pitch;
  cam.roll_deg = view.roll;
  cam.view_height_mm /= view.zoom;
  if (view.zoom > 1.0) cam.look_at_mm = Eigen::Vector3d(0, -25, 60);  // centre on the face
  return cam;
}

}  // namespace padface::runtime
