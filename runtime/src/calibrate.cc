#include "padface/runtime/calibrate.h"

#include "padface/core/model_files.h"
#include "padface/tracking/face_analyzer.h"

namespace padface::runtime {
using tracking::AnalyzerOptions;
using tracking::FaceAnalyzer;
using tracking::FrameAnalysis;
using tracking::NeutralEstimator;

Expected<CalibrationRun> CalibrateNeutral(capture::FrameSource& source, double limit_s,
                                          const std::function<bool()>& stop) {
  auto analyzer = FaceAnalyzer::Create(AnalyzerOptions{}, DefaultPepFapTemplates(),
                                       NeutralEstimator::DefaultStranger());
  if (!analyzer) return analyzer.error();
  const bool still = source.info().is_still;
  CalibrationRun run;
  double first_t = -1;
  while (!(stop && stop())) {
    auto next = source.Next();
    if (!next) return next.error();
    if (!next->has_value()) break;
    const capture::Frame& f = **next;
    if (first_t < 0) first_t = f.timestamp_s;
    if (limit_s > 0 && f.timestamp_s - first_t > limit_s) break;
    // A folder of images is several looks at one person: nominal times.
    const FrameAnalysis a = analyzer->Analyze(f.image_bgr, f.index, f.timestamp_s, still);
    ++run.frames;
    if (a.has_peps) ++run.used;
    if (still) analyzer->tracker().Reset();
  }
  run.neutral = analyzer->neutral().Current();
  run.samples = analyzer->neutral().samples();
  run.calm_seconds = analyzer->neutral().calm_seconds();
  return run;
}

}  // namespace padface::runtime
