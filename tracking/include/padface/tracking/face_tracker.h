#pragma once
// FaceTracker: one face followed through a sequence of frames with dlib's HOG
// frontal face detector and 68-point shape predictor (libdlib-data).
//
// WHAT THIS REPRESENTS: the per-sequence tracking state (the tracked face's
// last landmarks and its box model) and the two dlib models, which it owns.
// Per frame (Track):
//   - while a face is tracked, the shape predictor runs in a box derived from
//     the previous frame's landmarks (no detection). Small or tilted faces
//     are resampled to a crop where the box is `predict_box_px` wide and the
//     face upright (dlib returns integer pixels and is trained on upright
//     faces); others are predicted on the frame itself.
//   - failure is decided from evidence: a periodic verification (the HOG
//     detector run on a small region around the tracked box, every
//     `verify_interval_frames`), and at once when the landmarks jump or change
//     scale abruptly or the face region's image changes abruptly. A verification whose detection
//     overlaps the tracked box by less than IoU 0.5 re-anchors the landmarks in the detection
//     (drift). A failed verification triggers a full-frame detection; a face found near the tracked
//     one keeps the track, none loses it.
//   - without a track, a full-frame detection runs on a frame downscaled so
//     that a face `min_face_width_px` wide meets the detector's 80 px window.
//     With several faces, the one nearest the last tracked position (within
//     `reacquire_gate_face_widths`) is taken, else the best-scoring one.
// States: kReacquired on a frame where a new track starts (the first
// detection too), kTracking while it holds, kLost when no face is tracked.
// Confidence in [0, 1]: from the last detection/verification score, decaying
// with the frames since it; 0 when lost.
// Timestamps are inputs (seconds); the tracker never reads a clock.
// THREAD SAFETY: one thread per tracker; move-only. Trackers share the shape
// model (ShapeModel, read-only: loaded once per process, any number of
// trackers on any threads use it at once); each has its own copy of the HOG
// detector (dlib's detector is not const while it runs).

#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "padface/core/landmarks.h"
#include "padface/core/status.h"
#include "padface/tracking/shape_model.h"

namespace padface::tracking {

inline constexpr const char* kDefaultShapeModelPath =
    "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

enum class TrackState { kLost, kTracking, kReacquired };
const char* TrackStateName(TrackState s);  // "lost", "tracking", "reacquired"

struct FaceBox {  // image pixels
  double left = 0, top = 0, width = 0, height = 0;
  double cx() const { return left + width / 2; }
  double cy() const { return top + height / 2; }
};

struct FaceDetection {
  FaceBox box;       // full-frame pixels
  double score = 0;  // HOG detector score (0 = the detector's threshold)
};

struct TrackerOptions {
  std::string shape_model_path = kDefaultShapeModelPath;  // dlib 68-point model
  // Smallest face width (full-frame pixels) a full detection must find; the
  // detection image is downscaled by 80 / min_face_width_px when < 1.
  double min_face_width_px = 120;
  // HOG score threshold for full detections (dlib's own default is 0).
  double detect_threshold = 0.0;
  // Still images: retry at full resolution and then upsampled 2x
  // (pyramid_up) when the downscaled detection finds nothing.
  bool exhaustive_on_stills = true;
  // Verification while tracking: every N frames, HOG on a region around the
  // tracked box (the box resampled to ~100 px), threshold `verify_threshold`.
  int verify_interval_frames = 5;
  double verify_threshold = -0.6;
  // Landmark evidence of failure: frame-to-frame jump of the face centre (in
  // face widths) or change of face scale (ratio) beyond which verification
  // runs at once.
  double max_jump_face_widths = 0.35;
  double max_scale_change = 0.25;
  // Image evidence: mean absolute change (grey levels) of a 16x16 thumbnail
  // of the face region between frames beyond which verification runs at
  // once (scene cuts, a face replaced by something else).
  double max_region_change = 35.0;
  // Re-detection prefers a face within this many face widths of the last
  // tracked position (the same person); beyond, the best-scoring face.
  double reacquire_gate_face_widths = 1.5;
  // Faces narrower than direct_min_box_px, or tilted by more than ~6
  // degrees, are resampled (box predict_box_px wide) and rotated upright
  // for the shape predictor; others are predicted on the frame directly.
  double predict_box_px = 256;
  double direct_min_box_px = 150;
  // Still images (Track with is_still): always predict on the resampled crop
  // (sub-pixel landmarks: dlib returns whole pixels of the image it runs on,
  // ~1/60 of the eye distance on a JAFFE face) and average 10 predictions:
  // the box and the box shifted by 4% of its width in 4 directions, each on
  // the crop and on its mirror image (the cascade's result depends on its
  // start; averaging cancels part of that noise and of any left/right bias).
  // ~10x the shape-prediction cost of a still; video frames are not refined
  // (throughput). On JAFFE: Table 7 validation average 0.65 -> 0.70,
  // subject-disjoint D correlation 0.47 -> 0.66 (README, Results).
  bool refine_stills = true;
};

struct TrackResult {
  int frame_index = 0;
  double timestamp_s = 0;
  TrackState state = TrackState::kLost;
  double confidence = 0;  // 0 when lost
  std::optional<Landmarks68> landmarks_px;
  FaceBox box;                    // box the landmarks were fitted in
  bool detection_ran = false;     // a full-frame detection ran
  bool verification_ran = false;  // a region verification ran
  int faces_detected = 0;         // by the full detection, if it ran
  bool reanchored = false;        // refitted in a new detection while tracking
};

// dlib's HOG face detector is built from a compressed model compiled into
// dlib (~0.5 s of entropy decoding per process). The decoded detector is
// cached beside the shape model, in DefaultShapeCacheDir(), as
// frontal_face_detector-dlib<version>.v1.padface-hog (dlib's serialisation
// behind a magic and a hash of it; decoded again and rewritten when missing
// or damaged). The first tracker of a process loads it; the others copy it.
struct FaceDetectorLoadInfo {
  bool from_cache = false;  // the cache was valid and used
  std::string cache_path;   // empty: no cache directory
  double seconds = 0;       // wall time of the load
  std::string serialized;   // the detector in dlib's serialisation (equal bytes: equal detector)
};
// The cache file's path in `cache_dir` (empty for an empty `cache_dir`).
std::string FaceDetectorCachePath(const std::string& cache_dir);
// Loads the detector through `cache_dir` as the trackers do (for tests and
// benchmarks; the trackers share one process-wide copy).
FaceDetectorLoadInfo LoadFaceDetector(const std::string& cache_dir);

class FaceTracker {
 public:
  // Uses the process-wide shape model of options.shape_model_path
  // (ShapeModel::Shared: loaded by the first tracker, from its cache); fails
  // with a message naming the file when it is missing or not a dlib shape
  // predictor.
  static Expected<FaceTracker> Create(const TrackerOptions& options = {});
  // With a given model (options.shape_model_path is then not read).
  // Requires: model non-null.
  static Expected<FaceTracker> Create(const TrackerOptions& options,
                                      std::shared_ptr<const ShapeModel> model);
  FaceTracker(FaceTracker&&) noexcept;
  FaceTracker& operator=(FaceTracker&&) noexcept;
  ~FaceTracker();

  // Tracks one frame. `image` is 8-bit grey or BGR. Frame indices and
  // timestamps must increase (checked); `is_still` enables the exhaustive
  // detection of still images.
  TrackResult Track(const cv::Mat& image, int frame_index, double timestamp_s,
                    bool is_still = false);

  // Forgets the tracked face (next frame detects afresh).
  void Reset();

  // Building blocks (stateless; the naive baseline and tests use them):
  // full-frame detection at the options' scale, best score first.
  std::vector<FaceDetection> Detect(const cv::Mat& gray, bool is_still = false);
  // Shape prediction in `box` (full-frame pixels). Without `roll_rad`:
  // upright first, then refitted on a crop rotated by the face's roll when
  // it is tilted (up to 3 predictions); with it: exactly one prediction at
  // that roll.
  Landmarks68 FitLandmarks(const cv::Mat& gray, const FaceBox& box,
                           std::optional<double> roll_rad = std::nullopt);
  // The box the predictor expects for a face with these landmarks (the
  // detector's framing, learned from the detections of this tracker).
  FaceBox BoxFromLandmarks(const Landmarks68& landmarks_px) const;

  const TrackerOptions& options() const;

 private:
  struct Impl;
  explicit FaceTracker(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace padface::tracking
