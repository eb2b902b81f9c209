// TrackingPolicy: see tracking_policy.h. No dlib and no pixels here.
#include "padface/tracking/tracking_policy.h"

#include <algorithm>
#include <cmath>

#include "padface/core/status.h"
#include "padface/tracking/pep_measure.h"

namespace padface::tracking {

namespace {

bool LandmarksInFrame(const Landmarks68& l, int width, int height) {
  int inside = 0;
  for (const Point2& p : l) {
    if (p.x >= 0 && p.y >= 0 && p.x < width && p.y < height) ++inside;
  }
  return inside >= 48;
}

}  // namespace

double TrackingPolicy::ScoreConfidence(double score) {
  return 1.0 / (1.0 + std::exp(-2.0 * (score + 0.5)));
}

Landmarks68 TrackingPolicy::FitDetected(FrameEvidence& frame, const FaceBox& box) {
  Landmarks68 l = frame.Fit(box, 0.0);
  for (int pass = 0; pass < 2; ++pass) {
    const double roll = HeadFrameOf(l).roll_rad;
    if (std::abs(roll) < 0.1) break;
    l = frame.Fit(box, roll);
  }
  return l;
}

FaceBox TrackingPolicy::BoxFrom(const Landmarks68& l) const {
  const HeadFrameTransform t = HeadFrameOf(l);
  const Point2 c = FromHeadFrame(t, Point2{box_model_.cx_hf, box_model_.cy_hf});
  const double w = box_model_.width_hf * t.scale_px;
  return {c.x - w / 2, c.y - w / 2, w, w};
}

// Learns the detector's framing from a detection and the landmarks fitted in
// it (running mean, first 50 detections).
void TrackingPolicy::LearnBoxModel(const FaceBox& det, const Landmarks68& l) {
  const HeadFrameTransform t = HeadFrameOf(l);
  const Point2 c = ToHeadFrame(t, Point2{det.cx(), det.cy()});
  const double w = det.width / t.scale_px;
  if (!(w > 1.0 && w < 5.0)) return;  // implausible fit
  if (box_model_samples_ < 50) ++box_model_samples_;
  const double a = 1.0 / box_model_samples_;
  box_model_.cx_hf += a * (c.x - box_model_.cx_hf);
  box_model_.cy_hf += a * (c.y - box_model_.cy_hf);
  box_model_.width_hf += a * (w - box_model_.width_hf);
}

void TrackingPolicy::Reset() {
  tracking_ = false;
  frames_since_verify_ = 0;
  last_seen_box_.reset();
  last_index_ = -1;
  last_t_ = -1e300;
}

// Full detection; picks the same person where possible: the face nearest
// where the last one was seen, within the gate and of a similar size.
std::optional<FaceDetection> TrackingPolicy::Acquire(FrameEvidence& frame, TrackResult* r) {
  auto dets = frame.DetectFaces();
  r->detection_ran = true;
  r->faces_detected = static_cast<int>(dets.size());
  if (dets.empty()) return std::nullopt;
  if (last_seen_box_) {
    const FaceBox& lb = *last_seen_box_;
    const FaceDetection* nearest = nullptr;
    double best_d = 1e300;
    for (const auto& d : dets) {
      const double dist = std::hypot(d.box.cx() - lb.cx(), d.box.cy() - lb.cy()) / lb.width;
      const double size = std::abs(std::log(d.box.width / lb.width));
      if (dist < options_.reacquire_gate_face_widths && size < 0.5 && dist < best_d) {
        best_d = dist;
        nearest = &d;
      }
    }
    if (nearest) return *nearest;
  }
  return dets.front();
}

TrackResult TrackingPolicy::Track(FrameEvidence& frame, int index, double t) {
  PADFACE_CHECK(index > last_index_, "frame indices must increase");
  PADFACE_CHECK(t >= last_t_, "timestamps must not decrease");
  last_index_ = index;
  last_t_ = t;
  TrackResult r;
  r.frame_index = index;
  r.timestamp_s = t;
  return tracking_ ? Follow(frame, r) : Start(frame, r);
}

// No track: a full detection; a face found starts one.
TrackResult TrackingPolicy::Start(FrameEvidence& frame, TrackResult r) {
  auto det = Acquire(frame, &r);
  if (!det) {
    r.state = TrackState::kLost;
    return r;
  }
  Landmarks68 l = FitDetected(frame, det->box);
  LearnBoxModel(det->box, l);
  tracking_ = true;
  last_landmarks_ = l;
  last_box_ = det->box;
  last_seen_box_ = det->box;
  last_score_ = det->score;
  frames_since_verify_ = 0;
  frame.RememberRegion(BoxFrom(l));
  r.state = TrackState::kReacquired;
  r.box = det->box;
  r.confidence = ScoreConfidence(det->score);
  r.landmarks_px = l;
  return r;
}

// A track: fit in the box the last landmarks imply; verify periodically and
// at once on evidence of failure (a jump, a scale change, landmarks off the
// frame, a cut); a failed verification looks again in the whole frame.
TrackResult TrackingPolicy::Follow(FrameEvidence& frame, TrackResult r) {
  const FaceBox box = BoxFrom(last_landmarks_);
  Landmarks68 l = frame.Fit(box, HeadFrameOf(last_landmarks_).roll_rad);
  const FaceBox nb = BoxFrom(l);
  const double jump = std::hypot(nb.cx() - box.cx(), nb.cy() - box.cy()) / box.width;
  const double scale = std::abs(std::log(nb.width / box.width));
  const std::optional<double> change = frame.RegionChange(box);
  const bool cut = change && *change > options_.max_region_change;
  const bool suspicious = jump > options_.max_jump_face_widths ||
                          scale > std::log1p(options_.max_scale_change) ||
                          !LandmarksInFrame(l, frame.width(), frame.height()) || cut;
  ++frames_since_verify_;
  bool keep = true;
  if (suspicious || frames_since_verify_ >= options_.verify_interval_frames) {
    r.verification_ran = true;
    const auto ver = suspicious ? std::nullopt : frame.Verify(nb);
    if (ver) {
      last_score_ = ver->detection.score;
      frames_since_verify_ = 0;
      if (ver->iou < 0.5) {
        // The landmarks drift off the face the detector sees: re-anchor.
        l = FitDetected(frame, ver->detection.box);
        r.box = ver->detection.box;
        r.reanchored = true;
      }
    } else {
      // Failed: look again in the whole frame, near the tracked face.
      last_seen_box_ = nb;
      auto det = Acquire(frame, &r);
      if (det) {
        const double dist =
            std::hypot(det->box.cx() - nb.cx(), det->box.cy() - nb.cy()) / nb.width;
        l = FitDetected(frame, det->box);
        LearnBoxModel(det->box, l);
        r.reanchored = true;
        last_score_ = det->score;
        frames_since_verify_ = 0;
        r.box = det->box;
        keep = dist < options_.reacquire_gate_face_widths;
        if (!keep) {
          // Another face: a new track starts here.
          last_landmarks_ = l;
          last_box_ = det->box;
          r.state = TrackState::kReacquired;
          r.confidence = ScoreConfidence(last_score_);
          r.landmarks_px = l;
          return r;
        }
      } else {
        keep = false;
      }
    }
  }
  if (keep) {
    last_landmarks_ = l;
    last_box_ = r.box.width > 0 ? r.box : box;
    r.state = TrackState::kTracking;
    r.box = last_box_;
    r.confidence = ScoreConfidence(last_score_) * std::max(0.5, 1.0 - 0.03 * frames_since_verify_);
    r.landmarks_px = l;
    return r;
  }
  tracking_ = false;
  frames_since_verify_ = 0;
  frame.ForgetRegion();
  r.state = TrackState::kLost;
  r.confidence = 0;
  return r;
}

}  // namespace padface::tracking
