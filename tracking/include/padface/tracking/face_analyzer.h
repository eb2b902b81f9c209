#pragma once
// FaceAnalyzer: the tracking pipeline from a frame to PEPs, one stage after
// the other (each stage is usable alone):
//   frame (BGR, timestamp) --FaceTracker--> state, confidence, landmarks_px
//     --EstimateHeadPose--> HeadPose --FindPupils--> pupils_px
//     --NeutralEstimator (given / calibration / stranger)--> NeutralFace
//     --MeasurePeps--> PepObservation --PepFilter (One Euro, videos only)-->
// Video, image and (later) live modes share this one path; stills only
// differ in exhaustive detection and no temporal filter.
// THREAD SAFETY: one thread per analyzer, or one thread per stage of
// Observe / Measure (see there); move-only.

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "padface/core/model_files.h"
#include "padface/tracking/eye_centre.h"
#include "padface/tracking/face_observation.h"
#include "padface/tracking/face_tracker.h"
#include "padface/tracking/head_pose.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/one_euro.h"
#include "padface/tracking/pep_measure.h"

namespace padface::tracking {

struct AnalyzerOptions {
  TrackerOptions tracker;
  HeadPoseOptions pose;
  EyeCentreOptions eyes;
  PepMeasureOptions measure;
  StrangerNeutralOptions stranger;
  bool find_pupils = true;   // Timm & Barth gaze (2.2/2.3); off: zero confidence
  bool filter = true;        // One Euro filter on PEPs (never on stills)
  OneEuroOptions filter_options;
  // pose, eyes and find_pupils, as ObserveFace / ObserveStill take them;
  // the lips' opening measured only where the PEPs use it.
  FaceObservationOptions observation() const {
    return {pose, eyes, find_pupils, measure.lips_from_image};
  }
};

struct FrameAnalysis {
  TrackResult track;
  std::optional<HeadPose> pose;
  std::optional<PupilPair> pupils_px;
  // All 18 PEPs; has_peps is false when there is no face or no neutral yet
  // (a stranger before the first usable frame, or during a calibration
  // window that started without a neutral).
  PepObservation peps;
  bool has_peps = false;
  // With has_peps: the low-level FAPs measured from the landmarks against the
  // neutral (PepMeasurement::observed_faps, in the neutral's FAPU; the FAPs of
  // ObservedFapNumbers() plus gaze and the pout proxy), not filtered over
  // time. The faithful raw path of the avatar draws them directly
  // (runtime/faithful_retarget.h).
  Faps observed_faps;
  NeutralMode neutral_mode = NeutralMode::kStranger;
};

// One frame after the first of FaceAnalyzer's two stages (Observe): the
// grey image, the track and the pose; Measure does the rest.
struct TrackedFrame {
  FaceObservation seen;  // track and pose (pupils and head frame not yet)
  cv::Mat gray;          // the frame in grey (owned, or the caller's grey image)
  int index = 0;
  double t = 0;
  bool is_still = false;
};

class FaceAnalyzer {
 public:
  // `neutral`: the estimator to use (Given for a known subject, Stranger for
  // anyone else); `templates`: Fmax and alpha (PepFapTemplates).
  static Expected<FaceAnalyzer> Create(const AnalyzerOptions& options,
                                       const PepFapTemplates& templates,
                                       NeutralEstimator neutral);

  FrameAnalysis Analyze(const cv::Mat& image_bgr, int frame_index, double timestamp_s,
                        bool is_still);
  // Analyze in two stages, for a caller that runs them on two threads
  // (runtime/staged_run.h): Analyze(...) == Measure(Observe(...)), the same
  // operations in the same order. Observe holds the state that carries
  // from frame to frame in tracking (the tracker, the last pose); Measure
  // the rest (pupils, head frame, neutral, PEPs, One Euro filter). They
  // share no mutable state: Observe of frame t+1 may run on one thread
  // while Measure of frame t runs on another, as long as each stage is
  // called from one thread at a time and Measure gets the frames in
  // Observe's order. Reset() and neutral() / tracker() only while neither
  // stage runs.
  TrackedFrame Observe(const cv::Mat& image_bgr, int frame_index, double timestamp_s,
                       bool is_still);
  FrameAnalysis Measure(TrackedFrame frame);

  // Neutral from neutral images of the subject (each analysed as a still;
  // the median shape). Fails naming the image without a face.
  Expected<NeutralFace> NeutralFromImages(const std::vector<cv::Mat>& images,
                                          const std::vector<std::string>& names);
  // Neutral from a neutral clip of the subject (frames of one face, e.g. a
  // few seconds of calm face recorded as the expressive clip is): the frames
  // tracked as a video (one prediction per frame, the box of the last
  // landmarks), as the clip's frames will be, and the median shape of those
  // with a face. Fails naming the clip when none has a face. (Issue 14,
  // seventh round: the avatar's neutral as a PNG read as a still put the
  // chin ~4% of the eye distance higher than its frames read as video, and
  // its brows differently from the same face through the mp4 encoder.)
  Expected<NeutralFace> NeutralFromClip(const std::vector<cv::Mat>& frames, const std::string& name);

  NeutralEstimator& neutral() { return neutral_; }
  const NeutralEstimator& neutral() const { return neutral_; }
  FaceTracker& tracker() { return tracker_; }
  // Forgets the track, the filter state and a stranger's samples.
  void Reset();

 private:
  FaceAnalyzer(AnalyzerOptions o, PepFapTemplates t, FaceTracker tracker, NeutralEstimator n);
  AnalyzerOptions o_;
  PepFapTemplates templates_;
  FaceTracker tracker_;
  NeutralEstimator neutral_;
  PepFilter filter_;
  std::optional<HeadPose> last_pose_;
  // The current neutral with its PEP uncertainty (NeutralFace::pep_sd),
  // computed once per neutral.
  const NeutralFace& WithPepSd(const NeutralFace& neutral);
  std::optional<NeutralFace> measured_neutral_;
};

}  // namespace padface::tracking
