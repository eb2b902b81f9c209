#include "live_loop.h"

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
#include "live_view.h"
#include "mailbox.h"
#include "padface/capture/recording_writer.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/export.h"
#include "padface/synth/forward.h"
#include "padface/synth/gl_context.h"
#include "padface/synth/renderer.h"
#include "padface/synth/window_image.h"

namespace padface::app {
namespace {

using Clock = std::chrono::steady_clock;
using runtime::FramePipeline;
using runtime::PipelineFrame;
using runtime::PipelineOptions;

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

struct Captured {
  Frame frame;
  Clock::time_point arrival;  // when the source handed the frame over
};

struct Processed {
  Frame frame;
  PipelineFrame result;
  Clock::time_point arrival;
};

// Text the worker threads show on screen.
class SharedText {
 public:
  void Set(std::string s) {
    std::lock_guard<std::mutex> lock(m_);
    s_ = std::move(s);
  }
  std::string Get() const {
    std::lock_guard<std::mutex> lock(m_);
    return s_;
  }

 private:
  mutable std::mutex m_;
  std::string s_;
};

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

AvatarPose PoseOf(const LiveSession& session, const FrameAnalysis& a) {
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

void Percentiles(std::vector<double> v, LiveStats* s) {
  if (v.empty()) return;
  std::sort(v.begin(), v.end());
  s->latency_median_ms = v[v.size() / 2];
  s->latency_p95_ms =
      v[std::min(v.size() - 1, static_cast<size_t>(std::ceil(0.95 * v.size())) - 1)];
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
  return FramePipeline::Create(po, templates, model, /*is_still=*/false);
}

// ---- no display: every frame into the side-by-side video ----------------

Expected<LiveStats> RunHeadless(const LiveOptions& o, OpenedInput input, FramePipeline pipeline,
                                const PepFapTemplates& templates, const PadPepModel& model) {
  LiveStats stats;
  stats.output = o.output;
  auto avatar = Avatar::Build();
  if (!avatar) return avatar.error();
  auto hr = HeadlessRenderer::Create(*avatar);
  if (!hr) return Error{"headless rendering: " + hr.error().message};
  stats.gl = hr->context().Describe();
  const std::filesystem::path out_dir = std::filesystem::path(o.output).parent_path();
  std::error_code ec;
  if (!out_dir.empty()) std::filesystem::create_directories(out_dir, ec);
  LiveSession session(o.session);
  std::optional<VideoExporter> video;
  std::optional<RecordingWriter> recording;
  if (o.session.record) {
    auto w = RecordingWriter::Open(RecordingPath(o.record, 0), input.recording);
    if (!w) return w.error();
    recording.emplace(std::move(*w));
  }
  std::vector<double> latencies;
  const auto start = Clock::now();
  while (!(o.interrupted && *o.interrupted)) {
    auto next = input.source->Next();
    if (!next) return next.error();
    if (!next->has_value()) break;
    const Frame& f = **next;
    if (o.seconds > 0 && f.timestamp_s >= o.seconds) break;
    const auto arrival = Clock::now();
    ++stats.captured;
    if (recording) {
      if (Status st = recording->Add(f.image_bgr, f.timestamp_s, f.index); !st) return st.error();
    }
    auto p = pipeline.Process(f);
    if (!p) return p.error();
    ++stats.processed;
    const FrameAnalysis& a = p->analysis;
    const Peps peps = session.AvatarPeps(model, p->estimate.pad, MeasuredPeps(a));
    const Camera camera(AvatarCamera(kSideBySidePx, kSideBySidePx, PoseOf(session, a)));
    auto img = hr->Render(AvatarFaps(templates, peps), camera);
    if (!img) return img.error();
    const PadEstimate& e = p->estimate;
    cv::Mat frame =
        SideBySideFrame(f.image_bgr, a.track.landmarks_px, *img,
                        fmt::format("P{:+.2f} A{:+.2f} D{:+.2f} sd {:.2f} {:.2f} {:.2f}", e.pad.p,
                                    e.pad.a, e.pad.d, e.sigma.p, e.sigma.a, e.sigma.d),
                        a.pose);
    cv::putText(frame,
                fmt::format("{} ({})", e.tracking_ok ? std::string(e.nearest_word) : "no face",
                            LiveModeName(session.mode())),
                cv::Point(frame.cols - kSideBySidePx + 8, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
    if (!video) {
      auto v = VideoExporter::Open(o.output, frame.cols, frame.rows, input.recording.fps);
      if (!v) return v.error();
      video.emplace(std::move(*v));
    }
    if (Status st = video->Add(frame); !st) return st.error();
    ++stats.drawn;
    latencies.push_back(1e3 * Seconds(Clock::now() - arrival));
  }
  if (video) {
    if (Status st = video->Close(); !st) return st.error();
  }
  if (recording) {
    if (Status st = recording->Close(); !st) return st.error();
    stats.recordings.push_back(recording->video_path());
  }
  if (stats.drawn == 0) return Error{input.recording.path + ": no frames"};
  stats.wall_s = Seconds(Clock::now() - start);
  stats.fps = stats.drawn / std::max(1e-9, stats.wall_s);
  Percentiles(std::move(latencies), &stats);
  return stats;
}

// ---- the window: three threads --------------------------------------------

struct Shared {
  std::atomic<bool> stop{false};
  std::atomic<bool> record_wanted{false};
  std::atomic<int> neutral_requests{0};
  std::atomic<int> reconnects{0};  // processing resets its state when this changes
  std::atomic<int> disconnects{0};
  std::atomic<bool> source_ended{false};
  std::atomic<int> captured{0}, processed{0};
  Mailbox<Captured> frames;
  Mailbox<Processed> results;
  SharedText status;  // "camera disconnected, waiting"
  SharedText info;    // neutral calibration
  SharedText recording_path;
  std::mutex mutex;  // guards error, recordings
  std::string error;
  std::vector<std::string> recordings;
  void Fail(const std::string& e) {
    std::lock_guard<std::mutex> lock(mutex);
    if (error.empty()) error = e;
    stop = true;
  }
};

void SleepUntil(const Shared& sh, Clock::time_point t) {
  while (!sh.stop && Clock::now() < t)
    std::this_thread::sleep_for(
        std::min<Clock::duration>(t - Clock::now(), std::chrono::milliseconds(20)));
}

void CaptureLoop(const LiveOptions& o, OpenedInput input, Shared* sh) {
  const Clock::time_point origin = Clock::now();
  double offset_s = 0;  // added to the source's timestamps (loops, reconnects)
  int index_offset = 0;
  double last_t = 0;
  int last_index = -1;
  std::optional<RecordingWriter> writer;
  int recording_number = 0;
  auto close_writer = [&] {
    if (!writer) return;
    if (Status st = writer->Close(); !st) sh->Fail(st.error().message);
    std::lock_guard<std::mutex> lock(sh->mutex);
    sh->recordings.push_back(writer->video_path());
    writer.reset();
    sh->recording_path.Set("");
  };
  while (!sh->stop) {
    if (!input.source) {  // the camera went away: wait for it
      sh->status.Set("camera disconnected, waiting");
      SleepUntil(*sh, Clock::now() + std::chrono::seconds(1));
      if (sh->stop) break;
      auto again = OpenLiveInput(o.input);
      if (!again) continue;
      input = std::move(*again);
      offset_s = Seconds(Clock::now() - origin);
      index_offset = last_index + 1;
      ++sh->reconnects;
      sh->status.Set("");
      continue;
    }
    auto next = input.source->Next();
    if (!next) {
      if (o.input.is_camera()) {
        close_writer();
        input.source.reset();
        ++sh->disconnects;
        continue;
      }
      sh->Fail(next.error().message);
      break;
    }
    if (!next->has_value()) {
      if (o.loop && !o.input.is_camera()) {
        auto again = OpenLiveInput(o.input);
        if (!again) {
          sh->Fail(again.error().message);
          break;
        }
        input = std::move(*again);
        offset_s = last_t + 1.0 / input.recording.fps;
        index_offset = last_index + 1;
        continue;
      }
      sh->source_ended = true;
      break;
    }
    Frame f = std::move(**next);
    f.index += index_offset;
    f.timestamp_s += offset_s;
    if (!o.input.is_camera())  // a file arrives at its own pace
      SleepUntil(*sh, origin + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(f.timestamp_s)));
    const auto arrival = Clock::now();
    last_t = f.timestamp_s;
    last_index = f.index;
    ++sh->captured;
    const bool want = sh->record_wanted;
    if (want && !writer) {
      const std::string path = RecordingPath(o.record, recording_number++);
      std::error_code ec;
      const auto dir = std::filesystem::path(path).parent_path();
      if (!dir.empty()) std::filesystem::create_directories(dir, ec);
      auto w = RecordingWriter::Open(path, input.recording);
      if (!w) {
        sh->Fail(w.error().message);
        break;
      }
      writer.emplace(std::move(*w));
      sh->recording_path.Set(path);
    } else if (!want && writer) {
      close_writer();
    }
    if (writer) {
      if (Status st = writer->Add(f.image_bgr, f.timestamp_s, f.index); !st) {
        sh->Fail(st.error().message);
        break;
      }
    }
    sh->frames.Put(Captured{std::move(f), arrival});
  }
  close_writer();
  sh->frames.Close();
}

void ProcessLoop(const LiveOptions& o, FramePipeline pipeline, Shared* sh) {
  int neutral_taken = 0, reconnects_seen = 0;
  std::optional<double> calibration_end;
  while (true) {
    auto c = sh->frames.Take(std::chrono::milliseconds(100));
    if (!c) {
      if (sh->frames.closed()) break;
      continue;
    }
    const double t = c->frame.timestamp_s;
    if (const int r = sh->reconnects; r != reconnects_seen) {
      reconnects_seen = r;
      pipeline.Reset();
      calibration_end.reset();
    }
    if (const int n = sh->neutral_requests; n != neutral_taken) {
      neutral_taken = n;
      pipeline.analyzer().neutral().BeginCalibration(t);
      calibration_end = t + o.calibration_s;
      sh->info.Set(
          fmt::format("neutral: calibrating for {:.0f} s, keep a neutral face", o.calibration_s));
    }
    auto p = pipeline.Process(c->frame);
    if (!p) {
      sh->Fail(p.error().message);
      break;
    }
    if (calibration_end && t >= *calibration_end) {
      calibration_end.reset();
      Status st = pipeline.analyzer().neutral().EndCalibration(t);
      sh->info.Set(st ? std::string("neutral: calibrated from this face")
                      : "neutral calibration failed: " + st.error().message);
    }
    ++sh->processed;
    sh->results.Put(Processed{std::move(c->frame), std::move(*p), c->arrival});
  }
  sh->results.Close();
}

Expected<LiveStats> RunWindow(const LiveOptions& o, std::unique_ptr<GlfwWindow> win,
                              OpenedInput input, FramePipeline pipeline,
                              const PepFapTemplates& templates, const PadPepModel& model) {
  LiveStats stats;
  stats.windowed = true;
  stats.gl = win->Describe();
  const AvatarDetail* detail = o.full_avatar ? kFullAvatarDetail : kAvatarDetail;
  std::array<AvatarLevel, kAvatarLevels> levels;
  if (Status st = BuildAvatarLevel(detail[0], &levels[0]); !st) return st.error();
  auto blit = WindowImage::Create();
  if (!blit) return blit.error();
  LiveSession session(o.session);
  Shared sh;
  sh.record_wanted = session.recording();
  std::thread capture(CaptureLoop, std::cref(o), std::move(input), &sh);
  std::thread processing(ProcessLoop, std::cref(o), std::move(pipeline), &sh);

  AvatarLevelOfDetail lod;
  // The last drawn avatar's inputs: an unchanged one is not drawn again.
  std::optional<std::pair<Faps, AvatarPose>> drawn_inputs;
  std::vector<double> latencies, avatar_ms, deform_ms, present_ms;
  std::deque<Clock::time_point> recent;  // draw times of the last second
  std::deque<double> recent_latency;
  std::optional<Processed> last;
  cv::Mat avatar_img, composite;
  std::string status_shown = "-";
  Status failure = Status::Ok();
  const auto start = Clock::now();
  auto last_present = start;
  while (!win->ShouldClose()) {
    win->PollEvents();
    for (int key = win->TakeKey(); key != 0; key = win->TakeKey()) {
      switch (session.HandleKey(key)) {
        case LiveAction::kNeutral:
          ++sh.neutral_requests;
          break;
        case LiveAction::kRecord:
          sh.record_wanted = session.recording();
          break;
        default:
          break;
      }
    }
    if (session.quit() || (o.interrupted && *o.interrupted)) break;
    const auto now = Clock::now();
    if (o.seconds > 0 && Seconds(now - start) >= o.seconds) break;
    {
      std::lock_guard<std::mutex> lock(sh.mutex);
      if (!sh.error.empty()) break;
    }
    auto r = sh.results.Take(std::chrono::milliseconds(10));
    const std::string status = sh.status.Get();
    if (!r && sh.results.closed()) break;  // the source ended (or failed)
    const bool periodic = Seconds(now - last_present) > 0.25 || status != status_shown;
    if (!r && !periodic) continue;
    const auto t_avatar = Clock::now();
    if (r) {
      last = std::move(r);
      const FrameAnalysis& a = last->result.analysis;
      const Faps faps = AvatarFaps(
          templates, session.AvatarPeps(model, last->result.estimate.pad, MeasuredPeps(a)));
      const AvatarPose pose = PoseOf(session, a);
      const int k = lod.level();
      const cv::Size size = detail[k].size;
      if (!drawn_inputs || !SameAvatar(drawn_inputs->first, drawn_inputs->second, faps, pose) ||
          avatar_img.size() != size) {
        AvatarLevel& level = levels[k];
        if (!level.avatar) {
          if (failure = BuildAvatarLevel(detail[k], &level); !failure) break;
        }
        level.avatar->Deform(faps, &level.frame);
        deform_ms.push_back(1e3 * Seconds(Clock::now() - t_avatar));
        const Camera camera(AvatarCamera(size.width, size.height, pose));
        if (failure = level.renderer->Draw(level.frame, camera); !failure) break;
        auto img = level.renderer->ReadImage();
        if (!img) {
          failure = img.error();
          break;
        }
        avatar_img = std::move(*img);
        drawn_inputs.emplace(faps, pose);
        const double ms = 1e3 * Seconds(Clock::now() - t_avatar);
        avatar_ms.push_back(ms);
        lod.Add(ms);
      } else {
        ++stats.avatar_redraws_skipped;
      }
    }
    const auto t_present = Clock::now();
    LiveView v;
    if (last) {
      v.camera_bgr = last->frame.image_bgr.clone();
      DrawFaceOverlay(last->result.analysis, {}, &v.camera_bgr);
      if (session.mirror()) cv::flip(v.camera_bgr, v.camera_bgr, 1);
      v.analysis = &last->result.analysis;
      v.estimate = &last->result.estimate;
    }
    v.avatar_bgr = avatar_img;
    v.mirror = session.mirror();
    v.mode = LiveModeName(session.mode());
    v.keys = session.KeyHelp();
    v.status = status;
    v.info = sh.info.Get();
    v.recording = sh.recording_path.Get();
    v.fps = recent.size() > 1
                ? (recent.size() - 1) / std::max(1e-6, Seconds(recent.back() - recent.front()))
                : 0.0;
    if (!recent_latency.empty()) {
      std::vector<double> l(recent_latency.begin(), recent_latency.end());
      std::nth_element(l.begin(), l.begin() + l.size() / 2, l.end());
      v.latency_ms = l[l.size() / 2];
    }
    v.dropped = sh.frames.dropped() + sh.results.dropped();
    composite = ComposeLiveWindow(v);
    if (failure = blit->Show(composite, win->framebuffer_width(), win->framebuffer_height());
        !failure)
      break;
    win->SwapBuffers();
    last_present = Clock::now();
    present_ms.push_back(1e3 * Seconds(last_present - t_present));
    status_shown = status;
    if (r) {
      ++stats.drawn;
      const double ms = 1e3 * Seconds(last_present - last->arrival);
      latencies.push_back(ms);
      recent.push_back(last_present);
      recent_latency.push_back(ms);
      while (recent.size() > 1 && Seconds(recent.back() - recent.front()) > 1.0) recent.pop_front();
      while (recent_latency.size() > 30) recent_latency.pop_front();
    }
  }
  stats.wall_s = Seconds(Clock::now() - start);
  sh.stop = true;
  capture.join();
  processing.join();
  if (!o.screenshot.empty() && !composite.empty() && failure) {
    // The last window frame, drawn again and read back from the window.
    failure = blit->Show(composite, win->framebuffer_width(), win->framebuffer_height());
    if (failure) {
      auto shot = levels[0].renderer->ReadDefault(win->framebuffer_width(), win->framebuffer_height());
      if (!shot) {
        failure = shot.error();
      } else {
        failure = WritePng(o.screenshot, *shot);
        stats.screenshot = o.screenshot;
      }
    }
  }
  stats.captured = sh.captured;
  stats.disconnects = sh.disconnects;
  stats.reconnects = sh.reconnects;
  stats.processed = sh.processed;
  stats.dropped = sh.frames.dropped() + sh.results.dropped();
  stats.recordings = sh.recordings;
  stats.fps = stats.drawn / std::max(1e-9, stats.wall_s);
  stats.avatar_ms_median = Median(avatar_ms);
  stats.avatar_level = lod.level();
  {
    const AvatarDetail& d = detail[lod.level()];
    stats.avatar_detail = fmt::format(
        "{}, rendered at {}x{}, MSAA {}",
        d.columns > 0 ? fmt::format("{}x{} head grid", d.columns, d.rows)
                      : std::string("full head grid"),
        d.size.width, d.size.height, d.samples);
  }
  stats.deform_ms_median = Median(deform_ms);
  stats.present_ms_median = Median(present_ms);
  Percentiles(std::move(latencies), &stats);
  if (!sh.error.empty()) return Error{sh.error};
  if (!failure) return failure.error();
  return stats;
}

}  // namespace

bool HaveDisplay() {
  const char* x = std::getenv("DISPLAY");
  const char* w = std::getenv("WAYLAND_DISPLAY");
  return (x && *x) || (w && *w);
}

std::string RecordingPath(const std::string& first, int n) {
  namespace fs = std::filesystem;
  if (first.empty()) return fmt::format("out/recordings/live-{}.mkv", n + 1);
  if (n == 0) return first;
  const fs::path p(first);
  return (p.parent_path() /
          fmt::format("{}-{}{}", p.stem().string(), n + 1, p.extension().string()))
      .string();
}

Expected<LiveStats> RunLive(const LiveOptions& o, const PepFapTemplates& templates,
                            const PadPepModel& model) {
  auto input = OpenLiveInput(o.input);
  if (!input) return input.error();
  auto pipeline = MakePipeline(o, templates, model);
  if (!pipeline) return pipeline.error();
  if (!o.headless && HaveDisplay()) {
    WindowOptions wo;
    wo.width = kLiveWindowWidth;
    wo.height = kLiveWindowHeight;
    wo.title = "padface live: " + o.input.path();
    wo.vsync = false;
    auto win = GlfwWindow::Create(wo);
    if (win)
      return RunWindow(o, std::move(*win), std::move(*input), std::move(*pipeline), templates,
                       model);
    fmt::print(stderr, "padface live: no window ({}); writing the side-by-side video instead\n",
               win.error().message);
  }
  return RunHeadless(o, std::move(*input), std::move(*pipeline), templates, model);
}

}  // namespace padface::app
