#include "padface/runtime/track_input.h"

#include <opencv2/core/mat.hpp>

#include "padface/runtime/frame_views.h"
#include "padface/runtime/track_csv.h"
#include "padface/synth/export.h"

namespace padface::runtime {
using synth::VideoExporter;
using tracking::FrameAnalysis;

TrackInputResult TrackInput(capture::FrameSource& source, tracking::FaceAnalyzer& analyzer,
                            const TrackInputOptions& o) {
  const capture::SourceInfo info = source.info();
  TrackInputResult r;
  std::optional<VideoExporter> writer;
  bool calibrating = false;
  auto end_calibration = [&](double t, bool at_end) {
    Status s = analyzer.neutral().EndCalibration(t);
    calibrating = false;
    if (!s && o.on_calibration_failure) o.on_calibration_failure(s.error().message, at_end);
  };
  while (true) {
    if (o.stop && o.stop()) {
      r.stopped = true;
      break;
    }
    auto next = source.Next();
    if (!next) {
      r.error = next.error();
      break;
    }
    if (!next->has_value()) break;
    capture::Frame& f = **next;
    if (o.calibrate_s > 0 && f.index == 0) {
      analyzer.neutral().BeginCalibration(f.timestamp_s);
      calibrating = true;
    }
    if (calibrating && f.timestamp_s >= o.calibrate_s) end_calibration(f.timestamp_s, false);
    const FrameAnalysis a = analyzer.Analyze(f.image_bgr, f.index, f.timestamp_s, info.is_still);
    ++r.frames;
    if (a.track.landmarks_px) ++r.with_face;
    if (o.csv) {
      *o.csv << TrackCsvRow(a);
      if (r.frames % 25 == 0) o.csv->flush();
    }
    if (!o.overlay.empty()) {
      if (!writer) {
        const double fps = info.fps > 0 ? info.fps : 25.0;
        auto v = VideoExporter::Open(o.overlay, f.image_bgr.cols, f.image_bgr.rows, fps);
        if (!v) {
          r.error = Error{"--overlay: " + v.error().message};
          break;
        }
        writer.emplace(std::move(*v));
      }
      cv::Mat img = f.image_bgr.clone();
      DrawTrackOverlay(img, a, o.analyzer_options);
      if (Status st = writer->Add(img); !st) {
        r.error = Error{"--overlay: " + st.error().message};
        break;
      }
    }
    if (o.on_frame) o.on_frame(r.frames);
  }
  if (calibrating) end_calibration(0, true);
  if (o.csv) o.csv->flush();
  if (writer) {
    if (Status st = writer->Close(); !st && !r.error) r.error = Error{"--overlay: " + st.error().message};
  }
  return r;
}

}  // namespace padface::runtime
