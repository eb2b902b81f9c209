#pragma once
// TrackingPolicy: the decisions of FaceTracker, apart from dlib and pixels.
//
// WHAT THIS REPRESENTS: the per-sequence state of one tracked face (its last
// landmarks, box, score, frames since the last verification, where it was
// last seen, and the detector's framing learned from detections) and the
// rules that turn a frame's evidence into a TrackResult: when to detect,
// when to verify, when a verification re-anchors the landmarks, when a face
// found again is the same person, when the track is lost, and the
// confidence. FaceTracker (face_tracker.h) runs it with dlib's detector and
// shape predictor behind FrameEvidence; tests run it with scripted evidence,
// no image and no model.
//
// THREAD SAFETY: one thread per policy (it is the tracker's state).

#include <optional>
#include <vector>

#include "padface/core/landmarks.h"
#include "padface/tracking/face_tracker.h"

namespace padface::tracking {

// A verification: the detector run on a region around a tracked box found
// `detection` (full-frame pixels), overlapping the box by `iou`.
struct FaceVerification {
  FaceDetection detection;
  double iou = 0;
};

// What the policy asks of the frame being tracked. Implemented over pixels
// and dlib by FaceTracker; by scripted fakes in tests.
class FrameEvidence {
 public:
  virtual ~FrameEvidence() = default;
  virtual int width() const = 0;   // frame size, pixels
  virtual int height() const = 0;
  // Full-frame detection (the options' scale; exhaustive on stills), best
  // score first.
  virtual std::vector<FaceDetection> DetectFaces() = 0;
  // The detector on a region around `box`: the best detection overlapping
  // it by IoU >= 0.25, if any.
  virtual std::optional<FaceVerification> Verify(const FaceBox& box) = 0;
  // One shape prediction in `box`, the face rotated upright by `roll_rad`.
  virtual Landmarks68 Fit(const FaceBox& box, double roll_rad) = 0;
  // Image evidence of a cut: the mean absolute change of the region `box`
  // since the remembered region (grey levels; nullopt when either is too
  // small to compare); remembers this frame's region.
  virtual std::optional<double> RegionChange(const FaceBox& box) = 0;
  virtual void RememberRegion(const FaceBox& box) = 0;
  virtual void ForgetRegion() = 0;
};

class TrackingPolicy {
 public:
  explicit TrackingPolicy(const TrackerOptions& options) : options_(options) {}

  // One frame: index and timestamp must increase (checked).
  TrackResult Track(FrameEvidence& frame, int frame_index, double timestamp_s);

  // A new sequence: forgets the tracked face, where it was last seen and
  // the frame order (the caller forgets the remembered region).
  void Reset();

  // Upright fit in a detector box; refitted at the roll it implies (twice at
  // most) when the head is tilted (the detector's box is poor for tilted
  // faces).
  static Landmarks68 FitDetected(FrameEvidence& frame, const FaceBox& box);
  // The box the predictor expects for these landmarks (the detector's
  // framing learned so far).
  FaceBox BoxFrom(const Landmarks68& landmarks_px) const;
  // Confidence from a HOG score: 0.73 at the detector's threshold (0), ~0.95
  // at 1, 0.5 at -0.5.
  static double ScoreConfidence(double score);

  bool tracking() const { return tracking_; }
  const TrackerOptions& options() const { return options_; }

 private:
  // Where the detector's box sits relative to the landmarks, in the head
  // frame of the landmarks (eye-centre distance units): centre and width.
  struct BoxModel {
    double cx_hf = 0.0;
    double cy_hf = -0.48;
    double width_hf = 2.44;
  };

  TrackResult Follow(FrameEvidence& frame, TrackResult r);
  TrackResult Start(FrameEvidence& frame, TrackResult r);
  std::optional<FaceDetection> Acquire(FrameEvidence& frame, TrackResult* r);
  void LearnBoxModel(const FaceBox& detection, const Landmarks68& l);

  TrackerOptions options_;
  BoxModel box_model_;
  int box_model_samples_ = 0;
  bool tracking_ = false;
  Landmarks68 last_landmarks_{};
  FaceBox last_box_;
  double last_score_ = 0.0;
  int frames_since_verify_ = 0;
  int last_index_ = -1;
  double last_t_ = -1e300;
  std::optional<FaceBox> last_seen_box_;  // after a loss, for the identity gate
};

}  // namespace padface::tracking
