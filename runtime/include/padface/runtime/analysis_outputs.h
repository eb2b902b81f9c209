#pragma once
// The outputs of an analysis run that render: the re-synthesised video
// (input | input with landmarks | the avatar at the estimated PAD, one video
// frame per input frame) and the HTML report (per-frame rows, keyframes with
// the avatar's renders), as FrameSinks of RunPipeline. `padface analyze
// --resynth / --report` builds them from its flags; any front end may.
// In padface_runtime_render (EGL, OpenCV drawing), apart from padface_runtime.
// THREAD SAFETY: a sink belongs to one run (one thread); AvatarRendering is
// shared by the runs of a batch and serialises their renders.

#include <filesystem>
#include <functional>
#include <mutex>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/core/landmarks.h"
#include "padface/core/model_files.h"
#include "padface/report/analysis_page.h"
#include "padface/runtime/frame_sink.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/export.h"
#include "padface/synth/renderer.h"

namespace padface::runtime {

// The avatar, built once; rendering is serialised (one EGL context at a time).
struct AvatarRendering {
  synth::Avatar avatar;
  std::mutex mutex;
};

// A keyframe candidate of the report.
struct KeyframeCandidate {
  int frame = 0;
  double t = 0;
  Pad pad{};
  std::string word;
  bool has_face = false;
  cv::Mat face;  // the frame cropped to the face, landmarks drawn, BGR8
};

// A bounded, evenly spaced sample of the frames for the report's keyframes:
// every `stride`-th frame, the stride doubling when the buffer is full.
class KeyframeSampler {
 public:
  static constexpr size_t kCapacity = 64;
  void Offer(int index, const std::function<KeyframeCandidate()>& make);
  // Up to `n` candidates evenly spaced in time, those with a face preferred.
  std::vector<KeyframeCandidate> Pick(int n) const;
  size_t kept() const { return kept_.size(); }

 private:
  int stride_ = 1;
  std::vector<KeyframeCandidate> kept_;
};

// Height of the report's thumbnails, pixels.
inline constexpr int kThumbPx = 240;

// The face region (landmarks' box, enlarged) scaled to kThumbPx high, with
// the landmarks drawn; the whole frame when there are none.
cv::Mat FaceThumbnail(const cv::Mat& bgr, const std::optional<Landmarks68>& landmarks_px);

// `bgr` as a JPEG (quality 88), written atomically.
Status WriteJpeg(const std::filesystem::path& path, const cv::Mat& bgr);

// The re-synthesised video, opened at the first frame; errors are prefixed
// "--resynth: " (the flag of `analyze`).
class ResynthSink : public FrameSink {
 public:
  static Expected<ResynthSink> Create(const std::string& path, double fps,
                                      const PepFapTemplates& templates, const PadPepModel& model,
                                      const synth::Avatar& avatar);
  Status Write(const capture::Frame& f, const PipelineFrame& p) override;
  Status Finish(bool complete) override;

 private:
  ResynthSink(std::string path, double fps, const PepFapTemplates& templates,
              const PadPepModel& model, synth::HeadlessRenderer renderer, synth::Camera camera);
  std::string path_;
  double fps_;
  const PepFapTemplates* templates_;
  const PadPepModel* model_;
  std::optional<synth::HeadlessRenderer> renderer_;
  synth::Camera camera_;
  std::optional<synth::VideoExporter> video_;
};

struct ReportOptions {
  std::string output_dir = ".";  // the page <stem>.html and its images go here
  int keyframes = 5;
  bool link_fap = false;         // the page links <stem>.fap
};

// The report page of one input: its per-frame rows and keyframe candidates,
// written (with the keyframes' avatar renders) when the run completes:
//   DIR/<stem>.html, DIR/<stem>.kf<N>.face.jpg, DIR/<stem>.kf<N>.avatar.jpg.
// Errors are prefixed "report: ".
class ReportSink : public FrameSink {
 public:
  ReportSink(ReportOptions options, const std::string& input, const capture::SourceInfo& info,
             const PepFapTemplates& templates, const PadPepModel& model,
             AvatarRendering* rendering);
  Status Write(const capture::Frame& f, const PipelineFrame& p) override;
  Status Finish(bool complete) override;

 private:
  ReportOptions o_;
  std::string input_;
  const PepFapTemplates& templates_;
  const PadPepModel& model_;
  AvatarRendering* rendering_;
  report::AnalysisPage page_;
  KeyframeSampler sampler_;
};

}  // namespace padface::runtime
