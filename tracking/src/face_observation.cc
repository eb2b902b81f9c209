#include "padface/tracking/face_observation.h"

#include <opencv2/imgproc.hpp>

namespace padface::tracking {

FaceObservation ObserveTrack(FaceTracker& tracker, const cv::Mat& gray, int index, double t,
                             bool is_still, const std::optional<HeadPose>& previous_pose,
                             const FaceObservationOptions& options) {
  FaceObservation o;
  o.track = tracker.Track(gray, index, t, is_still);
  if (!o.track.landmarks_px) return o;
  const Landmarks68& l = *o.track.landmarks_px;
  const bool seeded = o.track.state != TrackState::kReacquired;
  if (auto pose = EstimateHeadPose(l, gray.cols, gray.rows,
                                   seeded ? previous_pose : std::nullopt, options.pose)) {
    o.pose = *pose;
  }
  return o;
}

void CompleteObservation(const cv::Mat& gray, const FaceObservationOptions& options,
                         FaceObservation* o) {
  if (!o->track.landmarks_px) return;
  const Landmarks68& l = *o->track.landmarks_px;
  if (options.find_pupils) o->pupils_px = FindPupils(gray, l, options.eyes);
  o->head_frame = HeadFrameOf(l);
  o->landmarks_hf = ToHeadFrame(o->head_frame, l);
  if (options.measure_lips) o->lips_apart = MeasureLipsApart(gray, l);
  if (o->pupils_px) {
    PupilPair p = *o->pupils_px;
    p.right = ToHeadFrame(o->head_frame, p.right);
    p.left = ToHeadFrame(o->head_frame, p.left);
    o->pupils_hf = p;
  }
}

FaceObservation ObserveFace(FaceTracker& tracker, const cv::Mat& gray, int index, double t,
                            bool is_still, const std::optional<HeadPose>& previous_pose,
                            const FaceObservationOptions& options) {
  FaceObservation o = ObserveTrack(tracker, gray, index, t, is_still, previous_pose, options);
  CompleteObservation(gray, options, &o);
  return o;
}

FaceObservation ObserveStill(FaceTracker& tracker, const cv::Mat& image,
                             const FaceObservationOptions& options) {
  cv::Mat gray;
  if (image.channels() == 1) {
    gray = image;
  } else {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  }
  tracker.Reset();
  return ObserveFace(tracker, gray, 0, 0.0, /*is_still=*/true, std::nullopt, options);
}

}  // namespace padface::tracking
