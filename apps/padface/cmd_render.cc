// padface render: draws the avatar for a PAD, an emotion word, PEPs or FAPs,
// as a PNG, a labelled contact sheet (the paper's Figure 8) or a video of a
// PAD/PEP trajectory; or shows it in a window.
//
// Trajectory CSV (--trajectory FILE.csv -o out.mp4|out.avi), a header row and
// one row per key frame, times strictly increasing:
//   time,P,A,D               seconds; PAD each in [-1, 1] (-> PEPs by Eq. 3)
//   time,3.1,1.1L,1.1R,...   seconds; any subset of the 18 PEP codes, each in
//                            [-1, 1], the others 0
// Any file of the per-frame schema (padface/core/frame_columns.h) is read:
// `timestamp` stands for `time`, and a file with both P,A,D and PEP columns
// (`padface analyze` output) is drawn from its P,A,D; a column outside the
// schema is refused unless --ignore-extra-columns.
// Frames are rendered at --fps from the first to the last time, the PEPs
// linearly interpolated between key frames (in PEP space, also for PAD rows).
//
// Every face goes through the avatar's expression synthesis (AvatarFaps:
// the template file's resting face, secondary FAPs and gain; --gain
// overrides the gain), except --fap, which draws the FAPs given as they are.
// --peps-of IMAGE measures a photo (tracker, PEPs, PAD) and shows it beside
// the avatar driven by its measured PEPs (raw) and by its estimated PAD
// (clean).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <fmt/core.h>
#include <opencv2/imgproc.hpp>

#include "commands.h"
#include "model_options.h"
#include "pipeline_flags.h"
#include "padface/capture/frame_source.h"
#include "padface/core/csv.h"
#include "padface/core/frame_columns.h"
#include "padface/core/emotion_words.h"
#include "padface/core/io.h"
#include "padface/core/text.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/export.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"
#include "stop_signal.h"

namespace padface::app {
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
  bool parts = false;                // --parts: also STEM.photo.png, STEM.raw.png, STEM.clean.png
  ModelPaths models;
};

// The seven JAFFE expression categories at their PAD (DESIGN.md, paper
// Table 6 category means), in the order of the contact sheet.
struct CategoryPad {
  const char* code;
  const char* name;
  Pad pad;
};
constexpr CategoryPad kCategoryPads[] = {
    {"NEU", "neutral", {0.03, -0.04, -0.07}},  {"HAP", "happy", {0.63, 0.40, 0.29}},
    {"SAD", "sad", {-0.28, -0.12, -0.37}},     {"ANG", "angry", {-0.59, 0.08, 0.47}},
    {"DIS", "disgusted", {-0.59, -0.01, 0.40}}, {"FEA", "fearful", {-0.08, 0.18, -0.39}},
    {"SUR", "surprised", {0.41, 0.55, 0.19}},
};

Expected<Faps> ParseFapAssignments(const std::string& text) {
  Faps f;
  for (const std::string& part : SplitTrim(text, ',')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos) return Error{"expected N=V, got '" + part + "'"};
    auto n = ParseInt(Trim(part.substr(0, eq)));
    if (!n || *n < 1 || *n > kFapCount) return Error{"FAP number must be 1..68 in '" + part + "'"};
    auto v = ParseDouble(Trim(part.substr(eq + 1)));
    if (!v) return Error{"bad value in '" + part + "': " + v.error().message};
    f[static_cast<int>(*n)] = *v;
  }
  return f;
}

Expected<std::pair<int, int>> ParseSize(const std::string& s) {
  const auto x = s.find('x');
  if (x == std::string::npos) return Error{"--size must be WxH, got '" + s + "'"};
  auto w = ParseInt(s.substr(0, x)), h = ParseInt(s.substr(x + 1));
  if (!w || !h || *w < 64 || *h < 64 || *w > 4096 || *h > 4096)
    return Error{"--size must be WxH with each in 64..4096, got '" + s + "'"};
  return std::make_pair(static_cast<int>(*w), static_cast<int>(*h));
}

void DrawLandmarks(const Landmarks68& lm, cv::Mat* img) {
  for (int k = 0; k < kLandmarkCount; ++k)
    cv::circle(*img, cv::Point2d(lm[k].x, lm[k].y), 2, cv::Scalar(0, 255, 0), -1, cv::LINE_AA);
}

struct Models {
  PadPepModel pad_pep;
  PepFapTemplates pep_fap;
};

int Fail(const std::string& msg, int code = kExitFailure) {
  std::cerr << "padface render: " << msg << "\n";
  return code;
}

// A trajectory: times and per-sample PEPs, from CSV columns time + P,A,D or
// time + PEP codes.
struct Trajectory {
  std::vector<double> t;
  std::vector<Peps> peps;
  std::vector<std::string> labels;
};

Expected<Trajectory> LoadTrajectory(const std::string& path, const Models& m,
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
      peps = PadToPeps(m.pad_pep, pad);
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
  return tr;
}

// The longest video --trajectory renders (about 67 minutes at 25 fps).
constexpr double kMaxTrajectoryFrames = 100000;

// A photo scaled and padded (grey) into a w x h cell, centred on its face
// when landmarks are given.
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

// The image, or the frame of a video at `at` seconds (< 0: its middle).
Expected<cv::Mat> ReadPhoto(const std::string& path, double at) {
  auto src = OpenFrameSource(path);
  if (!src) return src.error();
  const SourceInfo info = (*src)->info();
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

// The output path with its extension replaced by `suffix` (".raw.png").
std::string WithSuffix(const std::string& path, const std::string& suffix) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? path.substr(0, dot) : path) + suffix;
}

// --peps-of IMAGE [--neutral IMG...]: photo | avatar raw (measured PEPs) |
// avatar clean (PEPs of the estimated PAD), one PNG; prints both.
int RenderPepsOf(const RenderCmdOptions& o, const Models& models, const Avatar& avatar,
                 const CameraOptions& cam) {
  auto photo = ReadPhoto(o.peps_of, o.at);
  if (!photo) return Fail("--peps-of: " + photo.error().message);
  PipelineOptions po;
  po.neutral_images = o.neutral;
  po.temporal = false;
  auto pipeline = FramePipeline::Create(po, models.pep_fap, models.pad_pep, /*is_still=*/true);
  if (!pipeline) return Fail(WithFlagNames(pipeline.error().message));
  Frame frame;
  frame.image_bgr = *photo;
  auto r = pipeline->Process(frame);
  if (!r) return Fail(o.peps_of + ": " + r.error().message);
  if (!r->ok || !r->analysis.has_peps)
    return Fail(o.peps_of + ": no face with PEPs found (dlib found no usable face)");
  const Peps raw = r->analysis.peps.value;
  const Pad pad = r->estimate.pad;
  const Peps clean = PadToPeps(models.pad_pep, pad);
  for (double v : raw.values())
    if (!std::isfinite(v)) return Fail(o.peps_of + ": measured PEPs are not finite");

  RenderOptions ro;
  ro.background_top = ro.background_bottom = Eigen::Vector3f(0.80f, 0.83f, 0.87f);
  auto hr = HeadlessRenderer::Create(avatar, ro);
  if (!hr) return Fail(hr.error().message);
  CameraOptions cell_cam = cam;
  if (o.size == "640x480") {
    cell_cam.width = 300;
    cell_cam.height = 330;
  }
  cell_cam.view_height_mm = 270;
  cell_cam.look_at_mm = Eigen::Vector3d(0, -10, 40);
  const Camera camera(cell_cam);
  auto raw_img = hr->Render(AvatarFapsOfMeasured(models.pep_fap, raw), camera);
  if (!raw_img) return Fail(raw_img.error().message);
  auto clean_img = hr->Render(AvatarFaps(models.pep_fap, clean), camera);
  if (!clean_img) return Fail(clean_img.error().message);
  const auto word = NearestWords(pad, Vocabulary::kPaper, 1);
  std::vector<SheetCell> cells;
  std::string name = o.peps_of.substr(o.peps_of.find_last_of('/') + 1);
  cells.push_back({PhotoCell(*photo, r->analysis.track.landmarks_px, cell_cam.width, cell_cam.height),
                   name, o.neutral.empty() ? "stranger neutral" : "neutral given"});
  cells.push_back({*raw_img, "raw (measured PEPs)",
                   fmt::format("3.1 {:+.2f} 3.2 {:+.2f} 1.1 {:+.2f}", raw[PepId::k3_1], raw[PepId::k3_2],
                               (raw[PepId::k1_1L] + raw[PepId::k1_1R]) / 2)});
  cells.push_back({*clean_img, "clean (PAD)",
                   fmt::format("P {:+.2f} A {:+.2f} D {:+.2f} {}", pad.p, pad.a, pad.d,
                               word.empty() ? "" : std::string(word[0].word.name))});
  auto sheet = ComposeSheet(cells, 3, "padface render --peps-of: photo | raw | clean");
  if (!sheet) return Fail(sheet.error().message);
  Status s = WritePng(o.output, *sheet);
  if (!s) return Fail(s.error().message);
  if (o.parts) {  // full-size images, e.g. for an independent classifier
    const Camera full(cam);
    auto raw_full = hr->Render(AvatarFapsOfMeasured(models.pep_fap, raw), full);
    if (!raw_full) return Fail(raw_full.error().message);
    auto clean_full = hr->Render(AvatarFaps(models.pep_fap, clean), full);
    if (!clean_full) return Fail(clean_full.error().message);
    for (const auto& [suffix, img] : {std::pair<std::string, const cv::Mat*>{".photo.png", &*photo},
                                      {".raw.png", &*raw_full}, {".clean.png", &*clean_full}}) {
      s = WritePng(WithSuffix(o.output, suffix), *img);
      if (!s) return Fail(s.error().message);
    }
  }
  std::string peps_text;
  for (int i = 0; i < kPepCount; ++i)
    peps_text += fmt::format("{}{}={:+.2f}", i ? "," : "", Info(PepAt(i)).code, raw.values()[i]);
  fmt::print("wrote {}\nmeasured PEPs {}\nestimated PAD {:+.2f},{:+.2f},{:+.2f} (nearest word {})\n",
             o.output, peps_text, pad.p, pad.a, pad.d, word.empty() ? "-" : std::string(word[0].word.name));
  return kExitOk;
}

int RunRender(const RenderCmdOptions& o) {
  auto size = ParseSize(o.size);
  if (!size) return Fail(size.error().message, kExitUsage);
  for (const auto& [name, v, lo, hi] :
       {std::tuple{"--yaw", o.yaw, -90.0, 90.0}, {"--pitch", o.pitch, -90.0, 90.0},
        {"--roll", o.roll, -180.0, 180.0}, {"--fps", o.fps, 1e-3, 240.0},
        {"--seconds", o.seconds, 0.0, 1e6}}) {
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
  CameraOptions cam;
  cam.width = size->first;
  cam.height = size->second;
  cam.yaw_deg = o.yaw;
  cam.pitch_deg = o.pitch;
  cam.roll_deg = o.roll;
  if (!(o.zoom >= 0.5 && o.zoom <= 8.0)) return Fail("--zoom must be in [0.5, 8]", kExitUsage);
  cam.view_height_mm /= o.zoom;
  if (o.zoom > 1.0) cam.look_at_mm = Eigen::Vector3d(0, -25, 60);  // centre on the face

  if (o.sheet || o.categories) {
    RenderOptions ro;  // a flat background: a calmer, smaller sheet
    ro.background_top = ro.background_bottom = Eigen::Vector3f(0.80f, 0.83f, 0.87f);
    auto hr = HeadlessRenderer::Create(*avatar, ro);
    if (!hr) return Fail(hr.error().message);
    std::vector<SheetCell> cells;
    CameraOptions cell_cam = cam;
    if (o.size == "640x480") {  // the default: a compact cell
      cell_cam.width = 300;
      cell_cam.height = 330;
    }
    cell_cam.view_height_mm = 270;
    cell_cam.look_at_mm = Eigen::Vector3d(0, -10, 40);
    const Camera camera(cell_cam);
    auto add_cell = [&](const Pad* pad, const std::string& title) -> Status {
      const Peps peps = pad ? PadToPeps(models.pad_pep, *pad) : Peps{};
      auto img = hr->Render(AvatarFaps(models.pep_fap, peps), camera);
      if (!img) return img.error();
      const Pad shown = pad ? *pad : Pad{0, 0, 0};
      cells.push_back({*img, title, fmt::format("P {:.2f} A {:.2f} D {:.2f}", shown.p, shown.a, shown.d)});
      return Status::Ok();
    };
    std::string heading;
    int columns = 5;
    if (o.categories) {
      for (const CategoryPad& c : kCategoryPads) {
        Status s = add_cell(&c.pad, std::string(c.name) + " (" + c.code + ")");
        if (!s) return Fail(s.error().message);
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
      Status s = add_cell(nullptr, "Neutral");
      if (!s) return Fail(s.error().message);
      for (const EmotionWord& w : words) {
        s = add_cell(&w.pad, std::string(w.name));
        if (!s) return Fail(s.error().message);
      }
      heading = "padface: PAD-driven expressions (paper Fig. 8 words; PAD under each)";
    }
    auto sheet = ComposeSheet(cells, columns, heading);
    if (!sheet) return Fail(sheet.error().message);
    Status s = WritePng(o.output, *sheet);
    if (!s) return Fail(s.error().message);
    fmt::print("wrote {} ({} expressions, {}x{})\n", o.output, cells.size(), sheet->cols, sheet->rows);
    return kExitOk;
  }

  if (!o.peps_of.empty()) return RenderPepsOf(o, models, *avatar, cam);

  if (!o.trajectory.empty()) {
    auto tr = LoadTrajectory(o.trajectory, models, o.ignore_extra_columns);
    if (!tr) return Fail(tr.error().message);
    auto hr = HeadlessRenderer::Create(*avatar);
    if (!hr) return Fail(hr.error().message);
    auto video = VideoExporter::Open(o.output, cam.width, cam.height, o.fps);
    if (!video) return Fail(video.error().message);
    const Camera camera(cam);
    const double t0 = tr->t.front(), t1 = tr->t.back();
    const double frames = std::floor((t1 - t0) * o.fps) + 1;
    if (!(frames <= kMaxTrajectoryFrames))
      return Fail(fmt::format("{}: the trajectory spans {:.6g} s: {:.6g} frames at {:g} fps, more "
                              "than the limit of {:g} frames",
                              o.trajectory, t1 - t0, frames, o.fps, kMaxTrajectoryFrames));
    const int n = std::max(1, static_cast<int>(frames));
    size_t seg = 0;
    InstallStopSignals();
    int f = 0;
    for (; f < n && !StopRequested(); ++f) {
      const double t = t0 + f / o.fps;
      while (seg + 1 < tr->t.size() && tr->t[seg + 1] < t) ++seg;
      Peps peps = tr->peps[seg];
      if (seg + 1 < tr->t.size()) {
        const double a = std::clamp((t - tr->t[seg]) / (tr->t[seg + 1] - tr->t[seg]), 0.0, 1.0);
        for (int i = 0; i < kPepCount; ++i)
          peps.values()[i] = (1 - a) * tr->peps[seg].values()[i] + a * tr->peps[seg + 1].values()[i];
      }
      auto img = hr->Render(AvatarFaps(models.pep_fap, peps), camera);
      if (!img) return Fail(img.error().message);
      cv::putText(*img, fmt::format("t {:.2f} s", t), cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX,
                  0.6, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
      Status s = video->Add(*img);
      if (!s) return Fail(s.error().message);
    }
    Status s = video->Close();
    if (!s) return Fail(s.error().message);
    if (StopRequested())
      return Fail(fmt::format("interrupted: {} written with the first {} of {} frames", o.output,
                              f, n));
    fmt::print("wrote {} ({} frames at {} fps, {}x{})\n", o.output, n, o.fps, cam.width, cam.height);
    return kExitOk;
  }

  // One expression (no input: the avatar's resting neutral face).
  Faps faps = AvatarFaps(models.pep_fap, Peps{});
  std::string label = "neutral";
  if (!o.pad.empty() || !o.emotion.empty()) {
    Pad pad;
    if (!o.pad.empty()) {
      auto p = ParsePad(o.pad);
      if (!p) return Fail("--pad: " + p.error().message, kExitUsage);
      pad = *p;
    } else {
      auto w = FindWord(o.emotion);
      if (!w) return Fail("--emotion: " + w.error().message);
      pad = w->pad;
    }
    if (!pad.InUnitBox()) return Fail("PAD must lie in [-1, 1]^3", kExitUsage);
    faps = AvatarFaps(models.pep_fap, PadToPeps(models.pad_pep, pad));
    label = "PAD " + FormatPad(pad);
  } else if (!o.pep.empty()) {
    auto p = ParsePepAssignments(o.pep);
    if (!p) return Fail("--pep: " + p.error().message, kExitUsage);
    for (double v : p->values())
      if (std::abs(v) > 1.0) return Fail("--pep: values must lie in [-1, 1]", kExitUsage);
    faps = AvatarFaps(models.pep_fap, *p);
    label = "PEP " + o.pep;
  } else if (!o.fap.empty()) {
    auto f = ParseFapAssignments(o.fap);
    if (!f) return Fail("--fap: " + f.error().message, kExitUsage);
    faps = *f;
    label = "FAP " + o.fap;
  }
  const Camera camera(cam);
  if (o.window) {
    WindowOptions wo;
    wo.width = cam.width;
    wo.height = cam.height;
    wo.title = "padface: " + label;
    auto win = GlfwWindow::Create(wo);
    if (!win) return Fail(win.error().message);
    auto r = Renderer::Create(*avatar);
    if (!r) return Fail(r.error().message);
    AvatarFrame frame = avatar->NeutralFrame();
    avatar->Deform(faps, &frame);
    const auto start = std::chrono::steady_clock::now();
    int frames = 0;
    while (!(*win)->ShouldClose()) {
      Status s = r->Draw(frame, camera);
      if (!s) return Fail(s.error().message);
      r->BlitToDefault((*win)->framebuffer_width(), (*win)->framebuffer_height());
      (*win)->SwapBuffers();
      (*win)->PollEvents();
      ++frames;
      const int key = (*win)->TakeKey();
      if (key == 256 /* GLFW_KEY_ESCAPE */ || key == 'Q') break;
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (o.seconds > 0 && el >= o.seconds) break;
    }
    if (!o.output.empty()) {
      auto img = r->ReadImage();
      if (!img) return Fail(img.error().message);
      Status s = WritePng(o.output, *img);
      if (!s) return Fail(s.error().message);
    }
    fmt::print("window closed after {} frames ({})\n", frames, (*win)->Describe());
    return kExitOk;
  }
  auto hr = HeadlessRenderer::Create(*avatar);
  if (!hr) return Fail(hr.error().message);
  AvatarFrame frame = avatar->NeutralFrame();
  avatar->Deform(faps, &frame);
  auto img = hr->Render(frame, camera);
  if (!img) return Fail(img.error().message);
  if (o.landmarks) DrawLandmarks(ProjectLandmarks(*avatar, frame, camera), &*img);
  Status s = WritePng(o.output, *img);
  if (!s) return Fail(s.error().message);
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
  sub->add_flag("--landmarks", o->landmarks, "draw the 68 projected landmarks on the PNG");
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
