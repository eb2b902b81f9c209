#include "padface/runtime/live_loop.h"

#include <fmt/core.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <thread>

#include "padface/runtime/frame_pipeline.h"
#include "padface/runtime/frame_views.h"
#include "padface/capture/recording_writer.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/export.h"
#include "padface/synth/forward.h"
#include "padface/synth/gl_context.h"
#include "padface/synth/renderer.h"
#include "padface/synth/window_image.h"

namespace padface::runtime {
using tracking::FrameAnalysis;
using inverse::PadEstimate;
using synth::Avatar;
using synth::AvatarFrame;
using synth::AvatarOptions;
using synth::Camera;
using synth::CameraOptions;
using synth::GlfwWindow;
using synth::HeadlessRenderer;
using synth::RenderOptions;
using synth::Renderer;
using synth::VideoExporter;
using synth::WindowImage;
using synth::WindowOptions;
using synth::WritePng;
namespace {

using capture::Frame;

using Clock = runtime::LiveClock;

// The window's avatar: levels of detail, each a head grid, a render size
// (scaled up to the panel) and MSAA samples. llvmpipe's draw + readback time grows with the
// vertices and the pixels (about 76 ms at 640x480 with 4x MSAA on the 2-core
// machine, several times that when another process keeps a core busy). The
// level starts at 0 and steps down while the recent draws exceed
// kAvatarBudgetMs, back up when they take less than a third of it.
// Level 0's grid is the lighter 128 x 90 one (11k vertices), or AvatarOptions'
// full one with LiveOptions::full_avatar; the coarsest is Avatar's minimum.
struct AvatarDetail {
  int columns, rows;  // head grid (0: AvatarOptions' full grid)
  cv::Size size;      // render size
  int samples;        // MSAA samples (1: off)
};
constexpr int kAvatarLevels = 3;
const AvatarDetail kAvatarDetail[kAvatarLevels] = {
    {128, 90, {400, 300}, 2}, {96, 80, {320, 240}, 2}, {96, 80, {240, 180}, 1}};
const AvatarDetail kFullAvatarDetail[kAvatarLevels] = {
    {0, 0, {400, 300}, 2}, {128, 90, {320, 240}, 2}, {96, 80, {240, 180}, 1}};
constexpr double kAvatarBudgetMs = 30;

// One level of detail's avatar, renderer and frame, built when first used
// (the GL context must be current).
struct AvatarLevel {
  std::unique_ptr<Avatar> avatar;
  std::optional<Renderer> renderer;
  AvatarFrame frame;
};
Status BuildAvatarLevel(const AvatarDetail& d, AvatarLevel* level) {
  AvatarOptions ao;
  if (d.columns > 0) {
    ao.columns = d.columns;
    ao.rows = d.rows;
  }
  auto avatar = Avatar::Build(ao);
  if (!avatar) return avatar.error();
  level->avatar = std::make_unique<Avatar>(std::move(*avatar));
  RenderOptions ro;
  ro.samples = d.samples;
  auto renderer = Renderer::Create(*level->avatar, ro);
  if (!renderer) return renderer.error();
  level->renderer.emplace(std::move(*renderer));
  level->frame = level->avatar->NeutralFrame();
  return Status::Ok();
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// The avatar camera of the live view (the face, as analyze --resynth).
CameraOptions AvatarCamera(int width, int height, const AvatarPose& pose) {
  CameraOptions co;
  co.width = width;
  co.height = height;
  co.view_height_mm /= 1.25;  // head and neck
  co.look_at_mm = Eigen::Vector3d(0, -12, 55);
  co.yaw_deg = std::clamp(pose.yaw_deg, -60.0, 60.0);
  co.pitch_deg = std::clamp(pose.pitch_deg, -45.0, 45.0);
  co.roll_deg = std::clamp(pose.roll_deg, -45.0, 45.0);
  return co;
}

AvatarPose PoseOf(const PuppetState& session, const FrameAnalysis& a) {
  if (!a.pose || !a.track.landmarks_px) return {};
  return session.PoseFor(a.pose->yaw_rad, a.pose->pitch_rad, a.pose->roll_rad);
}

std::optional<Peps> MeasuredPeps(const FrameAnalysis& a) {
  if (!a.has_peps) return std::nullopt;
  return a.peps.value;
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Chooses the avatar's render size (an index into kAvatarRenderSizes) from
// the draw times of the current level: down one level when the median of the
// last 5 exceeds the budget, up one when it is under a third of it (the
// larger size then costs ~1.8x more pixels, still within budget).
class AvatarLevelOfDetail {
 public:
  int level() const { return level_; }
  void Add(double ms) {
    recent_.push_back(ms);
    if (recent_.size() < 5) return;
    const double m = Median(recent_);
    recent_.clear();
    if (m > kAvatarBudgetMs && level_ + 1 < kAvatarLevels) ++level_;
    else if (m < kAvatarBudgetMs / 3 && level_ > 0) --level_;
  }

 private:
  int level_ = 0;
  std::vector<double> recent_;
};

// The avatar drawn from these FAPs and pose looks the same.
bool SameAvatar(const Faps& a, const AvatarPose& pa, const Faps& b, const AvatarPose& pb) {
  for (int n = 1; n <= kFapCount; ++n) {
    if (a[n] != b[n]) return false;
  }
  return pa.yaw_deg == pb.yaw_deg && pa.pitch_deg == pb.pitch_deg && pa.roll_deg == pb.roll_deg;
}

Expected<FramePipeline> MakePipeline(const LiveOptions& o, const PepFapTemplates& templates,
                                     const PadPepModel& model) {
  PipelineOptions po;
  po.neutral_images = o.neutral;
  po.prior = o.prior;
  po.categories = o.categories;
  po.category_pep_offsets = o.category_pep_offsets;
  return FramePipeline::Create(po, templates, model, /*is_still=*/false);
}

// ---- no display: every frame into the side-by-side video ----------------

class SideBySideVideoSink : public LiveSink {
 public:
  static Expected<std::unique_ptr<SideBySideVideoSink>> Create(std::string output, double fps,
                                                                const PepFapTemplates& templates,
                                                                const PadPepModel& model) {
    auto built = Avatar::Build();
    if (!built) return built.error();
    // The renderer draws this avatar: it lives as long as the sink.
    auto avatar = std::make_unique<Avatar>(std::move(*built));
    auto hr = HeadlessRenderer::Create(*avatar);
    if (!hr) return Error{"headless rendering: " + hr.error().message};
    const std::filesystem::path out_dir = std::filesystem::path(output).parent_path();
    std::error_code ec;
    if (!out_dir.empty()) std::filesystem::create_directories(out_dir, ec);
    return std::unique_ptr<SideBySideVideoSink>(new SideBySideVideoSink(
        std::move(output), fps, std::move(avatar), std::move(*hr), templates, model));
  }
  std::string gl() const { return renderer_.context().Describe(); }

  Status Show(const LiveState& state, const LiveFrame* lf) override {
    if (!lf) return Status::Ok();
    const Frame& f = lf->frame;
    const FrameAnalysis& a = lf->result.analysis;
    const PuppetState& puppet = *state.puppet;
    const Faps faps =
        puppet.AvatarFapsFor(templates_, model_, lf->result.estimate.pad, MeasuredPeps(a));
    const Camera camera(AvatarCamera(kSideBySidePx, kSideBySidePx, PoseOf(puppet, a)));
    auto img = renderer_.Render(faps, camera);
    if (!img) return img.error();
    const PadEstimate& e = lf->result.estimate;
    cv::Mat frame =
        SideBySideFrame(f.image_bgr, a.track.landmarks_px, *img,
                        fmt::format("P{:+.2f} A{:+.2f} D{:+.2f} sd {:.2f} {:.2f} {:.2f}", e.pad.p,
                                    e.pad.a, e.pad.d, e.sigma.p, e.sigma.a, e.sigma.d),
                        a.pose);
    cv::putText(frame,
                fmt::format("{} ({})", e.tracking_ok ? std::string(e.nearest_word) : "no face",
                            LiveModeName(puppet.mode())),
                cv::Point(frame.cols - kSideBySidePx + 8, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
    if (!video_) {
      auto v = VideoExporter::Open(output_, frame.cols, frame.rows, fps_);
      if (!v) return v.error();
      video_.emplace(std::move(*v));
    }
    return video_->Add(frame);
  }
  Status Finish(bool) override {
    if (!video_) return Status::Ok();
    Status st = video_->Close();
    video_.reset();
    return st;
  }

 private:
  SideBySideVideoSink(std::string output, double fps, std::unique_ptr<Avatar> avatar,
                      HeadlessRenderer renderer, const PepFapTemplates& templates,
                      const PadPepModel& model)
      : output_(std::move(output)),
        fps_(fps),
        avatar_(std::move(avatar)),
        renderer_(std::move(renderer)),
        templates_(templates),
        model_(model) {}
  std::string output_;
  double fps_;
  std::unique_ptr<Avatar> avatar_;
  HeadlessRenderer renderer_;
  const PepFapTemplates& templates_;
  const PadPepModel& model_;
  std::optional<VideoExporter> video_;
};

// ---- the window -------------------------------------------------------------

class WindowSink : public LiveSink {
 public:
  static Expected<std::unique_ptr<WindowSink>> Create(const LiveOptions& o,
                                                      std::unique_ptr<GlfwWindow> win,
                                                      const PepFapTemplates& templates,
                                                      const PadPepModel& model) {
    std::unique_ptr<WindowSink> s(new WindowSink(o, std::move(win), templates, model));
    if (Status st = BuildAvatarLevel(s->detail_[0], &s->levels_[0]); !st) return st.error();
    auto blit = WindowImage::Create();
    if (!blit) return blit.error();
    s->blit_.emplace(std::move(*blit));
    return s;
  }

  // Keys and the close button as requests.
  void Poll(RequestQueue& requests) override {
    win_->PollEvents();
    for (int key = win_->TakeKey(); key != 0; key = win_->TakeKey())
      if (auto r = RequestFor(ActionForKey(key))) requests.Push(*r);
    if (win_->ShouldClose()) requests.Push(LiveRequest::Stop());
  }

  Status Show(const LiveState& state, const LiveFrame* frame) override {
    Status st = Draw(state, frame);
    if (!st) failed_ = true;
    return st;
  }

  // The screenshot: the last window frame, drawn again and read back.
  Status Finish(bool) override {
    if (o_.screenshot.empty() || composite_.empty() || failed_) return Status::Ok();
    if (Status st = blit_->Show(composite_, win_->framebuffer_width(), win_->framebuffer_height());
        !st)
      return st;
    auto shot = levels_[0].renderer->ReadDefault(win_->framebuffer_width(),
                                                 win_->framebuffer_height());
    if (!shot) return shot.error();
    if (Status st = WritePng(o_.screenshot, *shot); !st) return st;
    screenshot_ = o_.screenshot;
    return Status::Ok();
  }

  // The window's own figures into *s.
  void Report(LiveStats* s) const {
    s->windowed = true;
    s->gl = win_->Describe();
    s->avatar_redraws_skipped = redraws_skipped_;
    s->avatar_ms_median = Median(avatar_ms_);
    s->avatar_level = lod_.level();
    const AvatarDetail& d = detail_[lod_.level()];
    s->avatar_detail = fmt::format(
        "{}, rendered at {}x{}, MSAA {}",
        d.columns > 0 ? fmt::format("{}x{} head grid", d.columns, d.rows)
                      : std::string("full head grid"),
        d.size.width, d.size.height, d.samples);
    s->deform_ms_median = Median(deform_ms_);
    s->present_ms_median = Median(present_ms_);
    s->screenshot = screenshot_;
  }

 private:
  WindowSink(const LiveOptions& o, std::unique_ptr<GlfwWindow> win,
             const PepFapTemplates& templates, const PadPepModel& model)
      : o_(o),
        win_(std::move(win)),
        templates_(templates),
        model_(model),
        detail_(o.full_avatar ? kFullAvatarDetail : kAvatarDetail),
        last_present_(Clock::now()) {}

  Status Draw(const LiveState& state, const LiveFrame* r) {
    const PuppetState& session = *state.puppet;
    const auto now = Clock::now();
    const bool periodic = Seconds(now - last_present_) > 0.25 || state.status != status_shown_;
    if (!r && !periodic) return Status::Ok();
    const auto t_avatar = Clock::now();
    if (r) {
      last_ = *r;
      const FrameAnalysis& a = last_->result.analysis;
      const Faps faps =
          session.AvatarFapsFor(templates_, model_, last_->result.estimate.pad, MeasuredPeps(a));
      const AvatarPose pose = PoseOf(session, a);
      const int k = lod_.level();
      const cv::Size size = detail_[k].size;
      if (!drawn_inputs_ || !SameAvatar(drawn_inputs_->first, drawn_inputs_->second, faps, pose) ||
          avatar_img_.size() != size) {
        AvatarLevel& level = levels_[k];
        if (!level.avatar) {
          if (Status st = BuildAvatarLevel(detail_[k], &level); !st) return st;
        }
        level.avatar->Deform(faps, &level.frame);
        deform_ms_.push_back(1e3 * Seconds(Clock::now() - t_avatar));
        const Camera camera(AvatarCamera(size.width, size.height, pose));
        if (Status st = level.renderer->Draw(level.frame, camera); !st) return st;
        auto img = level.renderer->ReadImage();
        if (!img) return img.error();
        avatar_img_ = std::move(*img);
        drawn_inputs_.emplace(faps, pose);
        const double ms = 1e3 * Seconds(Clock::now() - t_avatar);
        avatar_ms_.push_back(ms);
        lod_.Add(ms);
      } else {
        ++redraws_skipped_;
      }
    }
    const auto t_present = Clock::now();
    LiveView v;
    if (last_) {
      v.camera_bgr = last_->frame.image_bgr.clone();
      DrawFaceOverlay(last_->result.analysis, {}, &v.camera_bgr);
      if (session.mirror()) cv::flip(v.camera_bgr, v.camera_bgr, 1);
      v.analysis = &last_->result.analysis;
      v.estimate = &last_->result.estimate;
    }
    v.avatar_bgr = avatar_img_;
    v.mirror = session.mirror();
    v.mode = LiveModeName(session.mode());
    v.keys = KeyHelp(session);
    v.status = state.status;
    v.info = state.info;
    v.recording = state.recording;
    v.fps = recent_.size() > 1
                ? (recent_.size() - 1) / std::max(1e-6, Seconds(recent_.back() - recent_.front()))
                : 0.0;
    if (!recent_latency_.empty()) {
      std::vector<double> l(recent_latency_.begin(), recent_latency_.end());
      std::nth_element(l.begin(), l.begin() + l.size() / 2, l.end());
      v.latency_ms = l[l.size() / 2];
    }
    v.dropped = state.dropped;
    composite_ = ComposeLiveWindow(v);
    if (Status st = blit_->Show(composite_, win_->framebuffer_width(), win_->framebuffer_height());
        !st)
      return st;
    win_->SwapBuffers();
    last_present_ = Clock::now();
    present_ms_.push_back(1e3 * Seconds(last_present_ - t_present));
    status_shown_ = state.status;
    if (r) {
      const double ms = 1e3 * Seconds(last_present_ - r->arrival);
      recent_.push_back(last_present_);
      recent_latency_.push_back(ms);
      while (recent_.size() > 1 && Seconds(recent_.back() - recent_.front()) > 1.0)
        recent_.pop_front();
      while (recent_latency_.size() > 30) recent_latency_.pop_front();
    }
    return Status::Ok();
  }

  const LiveOptions& o_;
  std::unique_ptr<GlfwWindow> win_;
  const PepFapTemplates& templates_;
  const PadPepModel& model_;
  const AvatarDetail* detail_;
  std::array<AvatarLevel, kAvatarLevels> levels_;
  std::optional<WindowImage> blit_;
  AvatarLevelOfDetail lod_;
  // The last drawn avatar's inputs: an unchanged one is not drawn again.
  std::optional<std::pair<Faps, AvatarPose>> drawn_inputs_;
  std::vector<double> avatar_ms_, deform_ms_, present_ms_;
  std::deque<Clock::time_point> recent_;  // draw times of the last second
  std::deque<double> recent_latency_;
  std::optional<LiveFrame> last_;
  cv::Mat avatar_img_, composite_;
  std::string status_shown_ = "-";
  Clock::time_point last_present_;
  int redraws_skipped_ = 0;
  bool failed_ = false;
  std::string screenshot_;
};

// The engine's figures into *s.
void Report(const runtime::PuppeteerStats& p, LiveStats* s) {
  s->captured = p.captured;
  s->processed = p.processed;
  s->drawn = p.delivered;
  s->dropped = p.dropped;
  s->disconnects = p.disconnects;
  s->reconnects = p.reconnects;
  s->wall_s = p.wall_s;
  s->fps = p.delivered / std::max(1e-9, p.wall_s);
  s->latency_median_ms = p.latency_median_ms;
  s->latency_p95_ms = p.latency_p95_ms;
  s->recordings = p.recordings;
}

}  // namespace

bool HaveDisplay() {
  const char* x = std::getenv("DISPLAY");
  const char* w = std::getenv("WAYLAND_DISPLAY");
  return (x && *x) || (w && *w);
}

namespace {
std::vector<runtime::FrameSink*> WithExtra(runtime::FrameSink* main,
                                           const std::vector<runtime::FrameSink*>& extra) {
  std::vector<runtime::FrameSink*> sinks = {main};
  sinks.insert(sinks.end(), extra.begin(), extra.end());
  return sinks;
}
}  // namespace

Expected<LiveStats> RunLive(const LiveOptions& o, const PepFapTemplates& templates,
                            const PadPepModel& model) {
  auto input = OpenLiveInput(o.input);
  if (!input) return input.error();
  auto pipeline = MakePipeline(o, templates, model);
  if (!pipeline) return pipeline.error();
  runtime::PuppeteerOptions po;
  po.session = o.session;
  po.seconds = o.seconds;
  po.calibration_s = o.calibration_s;
  po.record = o.record;
  po.stop = o.interrupted;
  const LiveInput in = o.input;
  const runtime::SourceOpener reopen = [in] { return OpenLiveInput(in); };
  if (!o.headless && HaveDisplay()) {
    WindowOptions wo;
    wo.width = kLiveWindowWidth;
    wo.height = kLiveWindowHeight;
    wo.title = "padface live: " + o.input.path();
    wo.vsync = false;
    auto win = GlfwWindow::Create(wo);
    if (win) {
      auto sink = WindowSink::Create(o, std::move(*win), templates, model);
      if (!sink) return sink.error();
      po.realtime = true;
      po.pace = !o.input.is_camera();  // a file arrives at its own pace
      po.reconnect = o.input.is_camera();
      po.loop = o.loop && !o.input.is_camera();
      runtime::Puppeteer engine(po, std::move(*input), reopen, std::move(*pipeline));
      auto run = engine.Run(WithExtra(sink->get(), o.extra_sinks));
      if (!run) return run.error();
      LiveStats stats;
      Report(*run, &stats);
      (*sink)->Report(&stats);
      return stats;
    }
    fmt::print(stderr, "padface live: no window ({}); writing the side-by-side video instead\n",
               win.error().message);
  }
  const std::string path = input->recording.path;
  auto sink = SideBySideVideoSink::Create(o.output, input->recording.fps, templates, model);
  if (!sink) return sink.error();
  po.realtime = false;  // every frame, in order, unpaced
  runtime::Puppeteer engine(po, std::move(*input), reopen, std::move(*pipeline));
  auto run = engine.Run(WithExtra(sink->get(), o.extra_sinks));
  if (!run) return run.error();
  if (run->delivered == 0) return Error{path + ": no frames"};
  LiveStats stats;
  Report(*run, &stats);
  stats.output = o.output;
  stats.gl = (*sink)->gl();
  return stats;
}

}  // namespace padface::runtime
