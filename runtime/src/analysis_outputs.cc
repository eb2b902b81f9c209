#include "padface/runtime/analysis_outputs.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "padface/capture/image_codec.h"
#include "padface/core/io.h"
#include "padface/runtime/batch.h"
#include "padface/runtime/frame_views.h"
#include "padface/synth/forward.h"

namespace padface::runtime {
using tracking::FrameAnalysis;
using tracking::TrackStateName;
using inverse::PadEstimate;
using synth::Avatar;
using synth::AvatarFaps;
using synth::Camera;
using synth::CameraOptions;
using synth::HeadlessRenderer;
using synth::PadToPeps;
using synth::VideoExporter;

using capture::Frame;
using capture::SourceInfo;

void KeyframeSampler::Offer(int index, const std::function<KeyframeCandidate()>& make) {
  if (index % stride_ != 0) return;
  kept_.push_back(make());
  if (kept_.size() >= kCapacity) {
    std::vector<KeyframeCandidate> half;
    for (size_t i = 0; i < kept_.size(); i += 2) half.push_back(std::move(kept_[i]));
    kept_ = std::move(half);
    stride_ *= 2;
  }
}

std::vector<KeyframeCandidate> KeyframeSampler::Pick(int n) const {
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

Status WriteJpeg(const std::filesystem::path& path, const cv::Mat& bgr) {
  auto buf = capture::EncodeJpeg(bgr, 88);
  if (!buf) return Error{path.string() + ": " + buf.error().message};
  return WriteFileAtomic(path.string(), std::string(buf->begin(), buf->end()));
}

Expected<ResynthSink> ResynthSink::Create(const std::string& path, double fps,
                                          const PepFapTemplates& templates,
                                          const PadPepModel& model, const Avatar& avatar) {
  auto hr = HeadlessRenderer::Create(avatar);
  if (!hr) return Error{"--resynth: " + hr.error().message};
  CameraOptions co;
  co.width = co.height = kSideBySidePx;
  co.view_height_mm /= 1.6;
  co.look_at_mm = Eigen::Vector3d(0, -20, 55);
  return ResynthSink(path, fps, templates, model, std::move(*hr), Camera(co));
}

ResynthSink::ResynthSink(std::string path, double fps, const PepFapTemplates& templates,
                         const PadPepModel& model, HeadlessRenderer renderer, Camera camera)
    : path_(std::move(path)), fps_(fps), templates_(&templates), model_(&model),
      renderer_(std::move(renderer)), camera_(std::move(camera)) {}

Status ResynthSink::Write(const Frame& f, const PipelineFrame& p) {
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

Status ResynthSink::Finish(bool) {
  Status st = Status::Ok();
  if (video_) {
    if (Status c = video_->Close(); !c) st = Error{"--resynth: " + c.error().message};
  }
  renderer_.reset();  // one GL context per thread at a time
  return st;
}

ReportSink::ReportSink(ReportOptions options, const std::string& input, const SourceInfo& info,
                       const PepFapTemplates& templates, const PadPepModel& model,
                       AvatarRendering* rendering)
    : o_(std::move(options)), input_(input), templates_(templates), model_(model),
      rendering_(rendering) {
  const std::string stem = std::filesystem::path(input).stem().string();
  page_.input = std::filesystem::path(input).filename().string();
  page_.csv = stem + ".pad.csv";
  if (o_.link_fap) page_.fap = stem + ".fap";
  page_.fps = info.fps;
}

Status ReportSink::Write(const Frame& f, const PipelineFrame& p) {
  const FrameAnalysis& a = p.analysis;
  const PadEstimate& e = p.estimate;
  report::PageFrame pf;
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

// The keyframe images and the page.
Status ReportSink::Finish(bool complete) {
  if (!complete) return Status::Ok();
  const std::vector<KeyframeCandidate> keys = sampler_.Pick(o_.keyframes);
  const std::string stem = std::filesystem::path(input_).stem().string();
  report::AnalysisPage page = std::move(page_);
  {
    std::lock_guard<std::mutex> lock(rendering_->mutex);
    auto hr = HeadlessRenderer::Create(rendering_->avatar);
    if (!hr) return Error{"report: " + hr.error().message};
    CameraOptions co;
    co.width = co.height = kThumbPx;
    co.view_height_mm /= 2.0;  // the face, as `padface render --zoom 2`
    co.look_at_mm = Eigen::Vector3d(0, -25, 60);
    const Camera camera(co);
    for (size_t i = 0; i < keys.size(); ++i) {
      const KeyframeCandidate& k = keys[i];
      auto img = hr->Render(AvatarFaps(templates_, PadToPeps(model_, k.pad)), camera);
      if (!img) return Error{"report: " + img.error().message};
      report::PageKeyframe pk;
      pk.frame = k.frame;
      pk.t = k.t;
      pk.p = k.pad.p;
      pk.a = k.pad.a;
      pk.d = k.pad.d;
      pk.word = k.word;
      pk.face_image = fmt::format("{}.kf{}.face.jpg", stem, i + 1);
      pk.avatar_image = fmt::format("{}.kf{}.avatar.jpg", stem, i + 1);
      const std::filesystem::path dir(o_.output_dir);
      if (Status st = WriteJpeg(dir / pk.face_image, k.face); !st) return st;
      if (Status st = WriteJpeg(dir / pk.avatar_image, *img); !st) return st;
      page.keyframes.push_back(pk);
    }
  }
  return WriteFileAtomic(BatchOutputPath(o_.output_dir, input_, ".html"), report::AnalysisPageHtml(page));
}

}  // namespace padface::runtime
