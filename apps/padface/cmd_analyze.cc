// padface analyze INPUT... [-o DIR]: video files or images -> tracking ->
// PEPs -> PAD (the Ceres inverse with its temporal prior), one CSV per input
// (and JSON Lines with --jsonl). Several inputs run in parallel.
//
// Outputs per input, named by the input's stem, in DIR:
//   <stem>.pad.csv     one row per frame (flushed as it goes)
//   <stem>.pad.jsonl   --jsonl
//   <stem>.fap         --fap: the re-synthesised animation (estimated PAD ->
//                      PEPs -> FAPs per frame, at the input's frame rate)
//   <stem>.html        --report: plots, summary, keyframes
//   <stem>.kf<N>.face.jpg / .avatar.jpg   the report's keyframe images
//   --resynth FILE     (one input) a video: the input | the input with its
//                      landmarks | the avatar at the estimated PAD
//   <stem>.done        written last, when the input finished without error;
//                      a re-run skips such inputs unless --force
// A folder input expands to the video files in it (sorted); a folder without
// video files is read as an image sequence. With --report and several
// inputs, DIR/index.html links the pages.
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "padface/runtime/batch.h"
#include "padface/runtime/frame_sink.h"
#include "pipeline_flags.h"
#include "vmc_flags.h"
#include "live_view.h"
#include "model_options.h"
#include "padface/capture/frame_source.h"
#include "padface/core/fap_file.h"
#include "padface/core/io.h"
#include "padface/inverse/estimator.h"
#include "padface/report/analysis_page.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/export.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"
#include "padface/tracking/face_analyzer.h"

namespace padface::app {
namespace {

std::atomic<bool> g_interrupted{false};
void OnSignal(int) { g_interrupted = true; }

struct AnalyzeOptions {
  std::vector<std::string> inputs;
  std::string output_dir = ".";
  bool jsonl = false;
  bool fap = false;
  bool report = false;
  bool force = false;
  int keyframes = 5;
  std::string resynth;       // output video; empty: none
  std::string gain;          // --gain for the avatar of --resynth / --report
  PipelineOptions pipeline;  // --neutral, --no-temporal, --drift, --sequence
  bool two_pass = false;     // --two-pass: the clip's neutral first, then measure
  int jobs = 0;
  std::string shard;         // --shard K/N: the K-th of N shares of the inputs
  VmcFlags vmc;              // --vmc: each frame to a VTuber app, at the clip's pace
  ModelPaths models;
};

std::filesystem::path OutPath(const AnalyzeOptions& o, const std::string& input,
                              const std::string& suffix) {
  return runtime::BatchOutputPath(o.output_dir, input, suffix);
}

// The avatar, built once; rendering is serialised (one EGL context at a time).
struct AvatarRendering {
  Avatar avatar;
  std::mutex mutex;
};

// A bounded, evenly spaced sample of the frames for the report's keyframes:
// every `stride`-th frame, the stride doubling when the buffer is full.
struct KeyframeCandidate {
  int frame = 0;
  double t = 0;
  Pad pad{};
  std::string word;
  bool has_face = false;
  cv::Mat face;  // the frame cropped to the face, landmarks drawn, BGR8
};

class KeyframeSampler {
 public:
  void Offer(int index, const std::function<KeyframeCandidate()>& make) {
    if (index % stride_ != 0) return;
    kept_.push_back(make());
    if (kept_.size() >= kCapacity) {
      std::vector<KeyframeCandidate> half;
      for (size_t i = 0; i < kept_.size(); i += 2) half.push_back(std::move(kept_[i]));
      kept_ = std::move(half);
      stride_ *= 2;
    }
  }
  // Up to `n` candidates evenly spaced in time, those with a face preferred.
  std::vector<KeyframeCandidate> Pick(int n) const {
    std::vector<const KeyframeCandidate*> pool;
    for (const auto& k : kept_)
      if (k.has_face) pool.push_back(&k);
    if (pool.empty())
      for (const auto& k : kept_) pool.push_back(&k);
    std::vector<KeyframeCandidate> out;
    const int m = std::min<int>(n, static_cast<int>(pool.size()));
    for (int i = 0; i < m; ++i) {
      const size_t j =
          m == 1 ? 0 : static_cast<size_t>(std::lround(i * (pool.size() - 1.0) / (m - 1)));
      if (!out.empty() && out.back().frame == pool[j]->frame) continue;
      out.push_back(*pool[j]);
    }
    return out;
  }

 private:
  static constexpr size_t kCapacity = 64;
  int stride_ = 1;
  std::vector<KeyframeCandidate> kept_;
};

constexpr int kThumbPx = 240;

// The face region (landmarks' box, enlarged) scaled to kThumbPx high, with
// the landmarks drawn; the whole frame when there are none.
cv::Mat FaceThumbnail(const cv::Mat& bgr, const std::optional<Landmarks68>& lm) {
  cv::Rect roi(0, 0, bgr.cols, bgr.rows);
  cv::Mat img = bgr.clone();
  if (lm) {
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (int k = 0; k < kLandmarkCount; ++k) {
      x0 = std::min(x0, (*lm)[k].x);
      x1 = std::max(x1, (*lm)[k].x);
      y0 = std::min(y0, (*lm)[k].y);
      y1 = std::max(y1, (*lm)[k].y);
    }
    const double side = 1.5 * std::max(x1 - x0, y1 - y0);
    const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2 - 0.08 * side;
    roi = cv::Rect(static_cast<int>(cx - side / 2), static_cast<int>(cy - side / 2),
                   static_cast<int>(side), static_cast<int>(side)) &
          roi;
    const int r = std::max(1, static_cast<int>(std::lround(side / 160)));
    for (int k = 0; k < kLandmarkCount; ++k)
      cv::circle(img, cv::Point2d((*lm)[k].x, (*lm)[k].y), r, cv::Scalar(0, 255, 0), -1,
                 cv::LINE_AA);
  }
  if (roi.width < 8 || roi.height < 8) roi = cv::Rect(0, 0, bgr.cols, bgr.rows);
  cv::Mat out;
  const double scale = static_cast<double>(kThumbPx) / roi.height;
  cv::resize(img(roi), out,
             cv::Size(std::max(1, static_cast<int>(std::lround(roi.width * scale))), kThumbPx), 0,
             0, cv::INTER_AREA);
  return out;
}

constexpr int kResynthPx = kSideBySidePx;

Status WriteJpeg(const std::filesystem::path& path, const cv::Mat& bgr) {
  std::vector<uchar> buf;
  if (!cv::imencode(".jpg", bgr, buf, {cv::IMWRITE_JPEG_QUALITY, 88}))
    return Error{path.string() + ": JPEG encoding failed"};
  return WriteFileAtomic(path.string(), std::string(buf.begin(), buf.end()));
}

// What the results depend on besides the input, as written in <stem>.done:
// a re-run with other settings redoes the input.
std::string Settings(const AnalyzeOptions& o) {
  std::string neutral;
  for (const std::string& n : o.pipeline.neutral_images) neutral += " " + n;
  return fmt::format("neutral{}\ntemporal {}\ndrift {}\npad_pep {}\npep_fap {}\n", neutral,
                     o.pipeline.temporal ? 1 : 0, o.pipeline.drift_sd_per_sqrt_s, o.models.pad_pep,
                     o.models.pep_fap) +
         fmt::format("prior {}\ncategory_hold {}\ncategory_tau {}\n",
                     o.pipeline.prior == PriorKind::kCategories ? "categories" : "neutral",
                     o.pipeline.categories.category_hold_s,
                     o.pipeline.categories.pad_time_constant_s) +
         fmt::format("sequence {}\npasses {}\nstranger_model {}\ngain {}\n",
                     o.pipeline.sequence ? 1 : 0, o.two_pass ? 2 : 1, o.pipeline.stranger_model,
                     o.gain) +
         fmt::format("neutral_noise_sd {}\n", o.pipeline.analyzer.measure.neutral_noise_reference_sd);
}

// The outputs of `input` that <stem>.done vouches for.
std::vector<std::string> DoneOutputs(const AnalyzeOptions& o, const std::string& input) {
  std::vector<std::string> out = {OutPath(o, input, ".pad.csv").string()};
  if (o.jsonl) out.push_back(OutPath(o, input, ".pad.jsonl").string());
  if (o.fap) out.push_back(OutPath(o, input, ".fap").string());
  if (o.report) out.push_back(OutPath(o, input, ".html").string());
  if (!o.resynth.empty()) out.push_back(o.resynth);
  return out;
}

// The report's keyframe images and page for one input.
Status WriteReport(const AnalyzeOptions& o, const std::string& input, AnalysisPage page,
                   const std::vector<KeyframeCandidate>& keys, const PepFapTemplates& templates,
                   const PadPepModel& model, AvatarRendering* rendering) {
  const std::string stem = std::filesystem::path(input).stem().string();
  {
    std::lock_guard<std::mutex> lock(rendering->mutex);
    auto hr = HeadlessRenderer::Create(rendering->avatar);
    if (!hr) return Error{"report: " + hr.error().message};
    CameraOptions co;
    co.width = co.height = kThumbPx;
    co.view_height_mm /= 2.0;  // the face, as `padface render --zoom 2`
    co.look_at_mm = Eigen::Vector3d(0, -25, 60);
    const Camera camera(co);
    for (size_t i = 0; i < keys.size(); ++i) {
      const KeyframeCandidate& k = keys[i];
      auto img = hr->Render(AvatarFaps(templates, PadToPeps(model, k.pad)), camera);
      if (!img) return Error{"report: " + img.error().message};
      PageKeyframe pk;
      pk.frame = k.frame;
      pk.t = k.t;
      pk.p = k.pad.p;
      pk.a = k.pad.a;
      pk.d = k.pad.d;
      pk.word = k.word;
      pk.face_image = fmt::format("{}.kf{}.face.jpg", stem, i + 1);
      pk.avatar_image = fmt::format("{}.kf{}.avatar.jpg", stem, i + 1);
      const std::filesystem::path dir(o.output_dir);
      if (Status st = WriteJpeg(dir / pk.face_image, k.face); !st) return st;
      if (Status st = WriteJpeg(dir / pk.avatar_image, *img); !st) return st;
      page.keyframes.push_back(pk);
    }
  }
  return WriteFileAtomic(OutPath(o, input, ".html").string(), AnalysisPageHtml(page));
}

// --resynth: input, landmarks and the avatar of the estimated PAD side by
// side, one video frame per input frame.
class ResynthSink : public runtime::FrameSink {
 public:
  static Expected<ResynthSink> Create(const std::string& path, double fps,
                                      const PepFapTemplates& templates, const PadPepModel& model,
                                      const Avatar& avatar) {
    auto hr = HeadlessRenderer::Create(avatar);
    if (!hr) return Error{"--resynth: " + hr.error().message};
    CameraOptions co;
    co.width = co.height = kResynthPx;
    co.view_height_mm /= 1.6;
    co.look_at_mm = Eigen::Vector3d(0, -20, 55);
    return ResynthSink(path, fps, templates, model, std::move(*hr), Camera(co));
  }
  Status Write(const Frame& f, const PipelineFrame& p) override {
    const PadEstimate& e = p.estimate;
    auto img = renderer_->Render(AvatarFaps(*templates_, PadToPeps(*model_, e.pad)), camera_);
    if (!img) return Error{"--resynth: " + img.error().message};
    const cv::Mat frame = SideBySideFrame(
        f.image_bgr, p.analysis.track.landmarks_px, *img,
        fmt::format("P {:.2f} A {:.2f} D {:.2f} {}", e.pad.p, e.pad.a, e.pad.d, e.nearest_word));
    if (!video_) {
      auto v = VideoExporter::Open(path_, frame.cols, frame.rows, fps_);
      if (!v) return Error{"--resynth: " + v.error().message};
      video_.emplace(std::move(*v));
    }
    if (Status st = video_->Add(frame); !st) return Error{"--resynth: " + st.error().message};
    return Status::Ok();
  }
  Status Finish(bool) override {
    Status st = Status::Ok();
    if (video_) {
      if (Status c = video_->Close(); !c) st = Error{"--resynth: " + c.error().message};
    }
    renderer_.reset();  // one GL context per thread at a time
    return st;
  }

 private:
  ResynthSink(std::string path, double fps, const PepFapTemplates& templates,
              const PadPepModel& model, HeadlessRenderer renderer, Camera camera)
      : path_(std::move(path)), fps_(fps), templates_(&templates), model_(&model),
        renderer_(std::move(renderer)), camera_(std::move(camera)) {}
  std::string path_;
  double fps_;
  const PepFapTemplates* templates_;
  const PadPepModel* model_;
  std::optional<HeadlessRenderer> renderer_;
  Camera camera_;
  std::optional<VideoExporter> video_;
};

// --report: the page's per-frame rows and keyframe candidates, written (with
// the keyframes' avatar renders) when the run completes.
class ReportSink : public runtime::FrameSink {
 public:
  ReportSink(const AnalyzeOptions& o, const std::string& input, const SourceInfo& info,
             const PepFapTemplates& templates, const PadPepModel& model,
             AvatarRendering* rendering)
      : o_(o), input_(input), templates_(templates), model_(model), rendering_(rendering) {
    const std::string stem = std::filesystem::path(input).stem().string();
    page_.input = std::filesystem::path(input).filename().string();
    page_.csv = stem + ".pad.csv";
    if (o.fap) page_.fap = stem + ".fap";
    page_.fps = info.fps;
  }
  Status Write(const Frame& f, const PipelineFrame& p) override {
    const FrameAnalysis& a = p.analysis;
    const PadEstimate& e = p.estimate;
    PageFrame pf;
    pf.frame = f.index;
    pf.t = f.timestamp_s;
    pf.p = e.pad.p;
    pf.a = e.pad.a;
    pf.d = e.pad.d;
    pf.sigma_p = e.sigma.p;
    pf.sigma_a = e.sigma.a;
    pf.sigma_d = e.sigma.d;
    pf.state = TrackStateName(a.track.state);
    pf.confidence = a.track.confidence;
    pf.word = std::string(e.nearest_word);
    pf.has_face = p.ok;
    page_.frames.push_back(pf);
    sampler_.Offer(f.index, [&] {
      KeyframeCandidate k;
      k.frame = f.index;
      k.t = f.timestamp_s;
      k.pad = e.pad;
      k.word = pf.word;
      k.has_face = p.ok;
      k.face = FaceThumbnail(f.image_bgr, a.track.landmarks_px);
      return k;
    });
    return Status::Ok();
  }
  Status Finish(bool complete) override {
    if (!complete) return Status::Ok();
    return WriteReport(o_, input_, std::move(page_), sampler_.Pick(o_.keyframes), templates_,
                       model_, rendering_);
  }

 private:
  const AnalyzeOptions& o_;
  std::string input_;
  const PepFapTemplates& templates_;
  const PadPepModel& model_;
  AvatarRendering* rendering_;
  AnalysisPage page_;
  KeyframeSampler sampler_;
};

runtime::BatchResult AnalyzeOne(const AnalyzeOptions& o, const std::string& input,
                                const PepFapTemplates& templates, const PadPepModel& model,
                                AvatarRendering* rendering, std::mutex* log) {
  runtime::BatchResult s;
  const std::string stem = std::filesystem::path(input).stem().string();
  for (const std::string& out : DoneOutputs(o, input)) {
    if (Status st = CheckOutputNotInput(out, "-o", o.inputs); !st) {
      s.error = st.error().message;
      return s;
    }
  }
  auto opened = runtime::OpenAnalysisInput(input, o.pipeline, o.two_pass, templates, model);
  if (!opened) {
    s.error = WithFlagNames(opened.error().message);
    return s;
  }
  const SourceInfo& info = opened->info;
  // The outputs, one sink each; rows are flushed as they go, so an
  // interruption keeps what was computed.
  auto csv = runtime::CsvSink::Open(OutPath(o, input, ".pad.csv").string());
  if (!csv) {
    s.error = csv.error().message;
    return s;
  }
  std::vector<runtime::FrameSink*> sinks = {csv->get()};
  std::unique_ptr<runtime::TextRowSink> jsonl;
  if (o.jsonl) {
    auto j = runtime::JsonlSink::Open(
        (std::filesystem::path(o.output_dir) / (stem + ".pad.jsonl")).string());
    if (!j) {
      s.error = j.error().message;
      return s;
    }
    jsonl = std::move(*j);
    sinks.push_back(jsonl.get());
  }
  const double fps = info.fps > 0 ? info.fps : SourceOptions().image_sequence_fps;
  std::optional<runtime::FapSink> fap;
  if (o.fap) {
    fap.emplace(OutPath(o, input, ".fap").string(), stem, fps, templates, model);
    sinks.push_back(&*fap);
  }
  std::optional<ResynthSink> resynth;
  if (!o.resynth.empty()) {
    auto r = ResynthSink::Create(o.resynth, fps, templates, model, rendering->avatar);
    if (!r) {
      s.error = r.error().message;
      return s;
    }
    resynth.emplace(std::move(*r));
    sinks.push_back(&*resynth);
  }
  std::optional<ReportSink> report;
  if (o.report) {
    report.emplace(o, input, info, templates, model, rendering);
    sinks.push_back(&*report);
  }
  auto vmc = MakeVmcSink(o.vmc, /*paced=*/true, model);
  if (!vmc) {
    s.error = vmc.error().message;
    return s;
  }
  if (*vmc) sinks.push_back(vmc->get());
  int next_report = 10;
  runtime::RunOptions ro;
  ro.stop = &g_interrupted;
  ro.on_frame = [&](const Frame&, const PipelineFrame&) {
    const int frames = ++s.frames;
    if (info.frame_count > 0 && frames * 100 >= next_report * info.frame_count) {
      std::lock_guard<std::mutex> lock(*log);
      std::cerr << fmt::format("padface analyze: {}: {}%\n", input, next_report);
      next_report += 10 * ((frames * 100 / info.frame_count - next_report) / 10 + 1);
    }
  };
  const runtime::RunStats run = runtime::RunPipeline(*opened->source, opened->pipeline, sinks, ro);
  s.frames = run.frames;
  s.tracked = run.tracked;
  s.mean = run.mean_pad;
  s.interrupted = run.stopped;
  if (run.error) s.error = run.error->message;
  return s;
}

int RunAnalyze(const AnalyzeOptions& options) {
  AnalyzeOptions o = options;
  o.inputs = runtime::ExpandInputs(options.inputs);
  if (!o.shard.empty()) {
    auto shard = runtime::ParseShard(o.shard);
    if (!shard) {
      std::cerr << "padface analyze: --shard: " << shard.error().message << "\n";
      return kExitUsage;
    }
    o.inputs = runtime::ShardOf(o.inputs, *shard);
    if (o.inputs.empty()) {
      fmt::print("padface analyze: shard {}: no inputs (fewer inputs than shards)\n", o.shard);
      return kExitOk;
    }
  }
  if (auto vmc = MakeVmcSink(o.vmc, true, DefaultPadPepModel()); !vmc) {  // the flags, once
    std::cerr << "padface analyze: " << vmc.error().message << "\n";
    return kExitUsage;
  }
  if (!o.vmc.target.empty() && o.inputs.size() > 1 && o.jobs != 1) {
    std::cerr << "padface analyze: --vmc sends one input at a time to one receiver: give -j 1\n";
    return kExitUsage;
  }
  if (Status st = runtime::CheckDistinctStems(o.inputs); !st) {
    std::cerr << "padface analyze: " << st.error().message << "\n";
    return kExitUsage;
  }
  if (Status st = CheckOutputNotInput(o.resynth, "--resynth", o.inputs); !st) {
    std::cerr << "padface analyze: " << st.error().message << "\n";
    return kExitUsage;
  }
  if (!o.resynth.empty() && o.inputs.size() != 1) {
    std::cerr << "padface analyze: --resynth writes one video: give exactly one input (got "
              << o.inputs.size() << ")\n";
    return kExitUsage;
  }
  std::unique_ptr<AvatarRendering> rendering;
  if (o.report || !o.resynth.empty()) {
    auto avatar = Avatar::Build();
    if (!avatar) {
      std::cerr << "padface analyze: " << avatar.error().message << "\n";
      return kExitFailure;
    }
    rendering.reset(new AvatarRendering{std::move(*avatar), {}});
  }
  auto templates = LoadPepFap(o.models);
  auto model = LoadPadPep(o.models);
  if (!templates || !model) {
    std::cerr << "padface analyze: " << (templates ? model.error() : templates.error()).message
              << "\n";
    return kExitFailure;
  }
  if (Status g = ApplyGain(o.gain, &*templates); !g) {
    std::cerr << "padface analyze: " << g.error().message << "\n";
    return kExitUsage;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::mutex log;
  runtime::BatchOptions bo;
  bo.output_dir = o.output_dir;
  bo.force = o.force || !o.vmc.target.empty();  // --vmc: send it even if the files are done
  bo.jobs = o.jobs;
  bo.stop = &g_interrupted;
  bo.settings = Settings(o);
  bo.outputs = [&o](const std::string& input) { return DoneOutputs(o, input); };
  bo.on_done = [&log](const runtime::BatchResult& r, size_t finished, size_t total) {
    std::lock_guard<std::mutex> lock(log);
    const std::string count = fmt::format("[{}/{}]", finished, total);
    if (r.interrupted && r.error.empty()) {
      std::cerr << fmt::format(
          "padface analyze: {} {}: interrupted after {} frames (rows kept; not marked done)\n",
          count, r.input, r.frames);
    } else if (r.skipped) {
      std::cerr << fmt::format(
          "padface analyze: {} {}: already done, skipped (--force redoes it)\n", count, r.input);
    } else if (!r.error.empty()) {
      std::cerr << "padface analyze: " << count << " " << r.input << ": " << r.error << "\n";
    } else {
      std::cerr << fmt::format("padface analyze: {} {}: done, {} frames, face in {}\n", count,
                               r.input, r.frames, r.tracked);
    }
  };
  auto results = runtime::RunBatch(o.inputs, bo, [&](const std::string& input) {
    return AnalyzeOne(o, input, *templates, *model, rendering.get(), &log);
  });
  if (!results) {
    std::cerr << "padface analyze: " << results.error().message << "\n";
    return kExitFailure;
  }
  int failed = 0;
  fmt::print("{:<40} {:>7} {:>7} {:>7} {:>7} {:>7}  {}\n", "input", "frames", "tracked", "P", "A",
             "D", "csv");
  std::vector<IndexEntry> index;
  for (const runtime::BatchResult& r : *results) {
    if (!r.error.empty()) ++failed;
    const std::string name = std::filesystem::path(r.input).filename().string();
    const std::string csv = OutPath(o, r.input, ".pad.csv").string();
    if (r.skipped) {
      fmt::print("{:<40} {:>7} {:>7} {:>7} {:>7} {:>7}  {}  (already done)\n", name, "-", "-", "-",
                 "-", "-", csv);
    } else {
      fmt::print("{:<40} {:>7} {:>7} {:7.3f} {:7.3f} {:7.3f}  {}{}\n", name, r.frames, r.tracked,
                 r.mean.p, r.mean.a, r.mean.d, r.frames > 0 ? csv : "-",
                 r.error.empty() ? "" : "  (error: " + r.error + ")");
    }
    IndexEntry e;
    e.input = name;
    const std::string html = OutPath(o, r.input, ".html").string();
    if (o.report && std::filesystem::exists(html))
      e.html = std::filesystem::path(html).filename().string();
    e.status = r.skipped         ? "skipped (already done)"
               : r.error.empty() ? "done"
                                 : "error: " + r.error;
    e.has_summary = !r.skipped && r.error.empty();
    e.frames = r.frames;
    e.with_face = r.tracked;
    e.mean_p = r.mean.p;
    e.mean_a = r.mean.a;
    e.mean_d = r.mean.d;
    index.push_back(e);
  }
  if (o.report && o.inputs.size() > 1 && !g_interrupted) {
    const std::string path = (std::filesystem::path(o.output_dir) / "index.html").string();
    if (Status st = WriteFileAtomic(path, BatchIndexHtml(index)); !st) {
      std::cerr << "padface analyze: " << st.error().message << "\n";
      ++failed;
    }
  }
  if (g_interrupted) {
    std::cerr << "padface analyze: interrupted; the rows computed so far are in the CSVs\n";
    return kExitFailure;
  }
  return failed ? kExitFailure : kExitOk;
}

}  // namespace

void AddAnalyzeCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<AnalyzeOptions>();
  CLI::App* sub = app.add_subcommand(
      "analyze", "PAD with sigmas per frame from video files or images: one CSV per input");
  sub->add_option("inputs", o->inputs, "video files, images or image folders")->required();
  sub->add_option("-o,--output-dir", o->output_dir, "folder for the outputs (<input>.pad.csv, ...)")
      ->capture_default_str();
  AddPipelineFlags(sub, &o->pipeline);
  sub->add_flag("--jsonl", o->jsonl, "also write <input>.pad.jsonl (JSON Lines)");
  sub->add_flag("--fap", o->fap,
                "also write <input>.fap: the re-synthesised animation (MPEG-4 FAP text file)");
  sub->add_flag("--report", o->report,
                "also write <input>.html (plots, summary, keyframes with the avatar; index.html "
                "for several inputs)");
  sub->add_option("--keyframes", o->keyframes, "keyframes per report")
      ->capture_default_str()
      ->check(CLI::Range(1, 12));
  sub->add_option(
      "--resynth", o->resynth,
      "video (.mp4/.avi) of the input | its landmarks | the avatar at the estimated PAD "
      "(one input)");
  sub->add_option("--gain", o->gain,
                  "avatar expressiveness gain for --resynth / --report (as padface render --gain)");
  sub->add_flag("--two-pass", o->two_pass,
                "video without --neutral: first the person's neutral from the whole clip (its "
                "calm frames and the learned stranger model), then every frame measured against "
                "it; default: the neutral adapts causally as the clip plays (as in live, replay)");
  sub->add_flag("--force", o->force, "redo inputs an earlier run finished (<input>.done)");
  sub->add_option("--shard", o->shard,
                  "K/N: only the K-th of N shares of the inputs (after folders expand, in sorted "
                  "order: input i goes to share ((i - 1) mod N) + 1), e.g. one Slurm array task "
                  "each (docs/slurm-array.sh)");
  AddVmcFlags(sub, &o->vmc);
  sub->add_option("-j,--jobs", o->jobs, "inputs analysed in parallel (default: cores)")
      ->check(CLI::Range(0, 256));
  AddModelOptions(sub, &o->models);
  sub->callback([o, rc] { *rc = RunAnalyze(*o); });
}

}  // namespace padface::app
