#pragma once
// What one image shows of a face, before any neutral or PEP: the tracker's
// landmarks, the head pose, the pupils, and the landmarks and pupils in the
// head frame (pep_measure.h). Written once for every path that looks at an
// image: FaceAnalyzer::Analyze (videos, stills, live), and the still-image
// tools through ObserveStill: the person's neutral images
// (FaceAnalyzer::NeutralFromImages), `padface db build` (BuildDatabase),
// the neutral-prior training (CollectFaceShapes, padface_make_neutral_prior).
// THREAD SAFETY: the tracker belongs to one thread.

#include <optional>

#include <opencv2/core/mat.hpp>

#include "padface/core/landmarks.h"
#include "padface/tracking/eye_centre.h"
#include "padface/tracking/face_tracker.h"
#include "padface/tracking/head_pose.h"
#include "padface/tracking/lips_apart.h"
#include "padface/tracking/pep_measure.h"

namespace padface::tracking {

struct FaceObservationOptions {
  HeadPoseOptions pose;
  EyeCentreOptions eyes;
  bool find_pupils = true;  // Timm & Barth gaze (2.2/2.3); off: no pupils
  // The lips' opening from the image (lips_apart.h): only where the PEPs
  // use it (PepMeasureOptions::lips_from_image); off: lips_apart stays empty.
  bool measure_lips = false;
};

struct FaceObservation {
  TrackResult track;  // track.landmarks_px empty: no face (the rest is unset)
  std::optional<HeadPose> pose;  // empty when the pose solver failed
  std::optional<PupilPair> pupils_px;
  HeadFrameTransform head_frame{};
  Landmarks68 landmarks_hf{};
  std::optional<PupilPair> pupils_hf;
  // The lips' opening read from the image (lips_apart.h), with
  // FaceObservationOptions::measure_lips; used by MeasurePeps only with
  // PepMeasureOptions::lips_from_image.
  std::optional<LipsApart> lips_apart;
  bool has_face() const { return track.landmarks_px.has_value(); }
};

// `gray` (8-bit, one channel) tracked as frame `index` at `t` (a still with
// is_still), then the pose (seeded by `previous_pose` unless the tracker
// reacquired the face), the pupils and the head frame.
FaceObservation ObserveFace(FaceTracker& tracker, const cv::Mat& gray, int index, double t,
                            bool is_still, const std::optional<HeadPose>& previous_pose,
                            const FaceObservationOptions& options);

// ObserveFace in two steps, for a caller that runs them on two threads
// (runtime's staged run): ObserveTrack is the part whose state carries from
// frame to frame (the tracker; the pose, seeded by the previous one), and
// CompleteObservation the stateless rest (the pupils on `gray`, the head
// frame, with measure_lips the lips' opening on `gray`). ObserveFace(...) == CompleteObservation(gray, options,
// &ObserveTrack(...)), the same operations in the same order.
FaceObservation ObserveTrack(FaceTracker& tracker, const cv::Mat& gray, int index, double t,
                             bool is_still, const std::optional<HeadPose>& previous_pose,
                             const FaceObservationOptions& options);
// Nothing without a face; reads only `gray`, `options` and `*o`.
void CompleteObservation(const cv::Mat& gray, const FaceObservationOptions& options,
                         FaceObservation* o);

// One still image (BGR or gray) on its own: the tracker reset, then
// ObserveFace as a still (exhaustive detection, refinement), no pose seed.
FaceObservation ObserveStill(FaceTracker& tracker, const cv::Mat& image,
                             const FaceObservationOptions& options);

}  // namespace padface::tracking
