// TrackingPolicy without dlib and without images: a scripted frame says
// where the face is, what the detector finds and what a verification sees;
// the tests check the decisions (detect, verify, re-anchor, keep, lose,
// start a new track, which face to take) and the confidence.
#include "padface/tracking/tracking_policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "padface/tracking/pep_measure.h"

namespace padface {
using tracking::FaceBox;
using tracking::FaceDetection;
using tracking::FaceVerification;
using tracking::FrameEvidence;
using tracking::FromHeadFrame;
using tracking::HeadFrameTransform;
using tracking::TrackResult;
using tracking::TrackState;
using tracking::TrackerOptions;
using tracking::TrackingPolicy;
namespace {

// A face in the image: eye-centre midpoint, eye distance, roll.
struct FaceSpec {
  double cx = 320, cy = 240, scale = 60, roll = 0;
};

// A face-like shape in the head frame (eye centres at x = -0.5 and +0.5,
// y up): the jaw a U below the eyes, the rest spread over the face.
Landmarks68 FaceLandmarks(const FaceSpec& f) {
  Landmarks68 hf{};
  for (int i = 0; i <= 16; ++i) {  // jaw
    const double a = 3.14159265358979 * i / 16;
    hf[i] = {-1.0 * std::cos(a), -0.2 - 1.3 * std::sin(a)};
  }
  for (int i = 17; i < 36; ++i) hf[i] = {-0.8 + 1.6 * (i - 17) / 18.0, 0.3 - 0.05 * (i % 3)};
  const double eye[6][2] = {{-0.2, 0}, {-0.1, 0.05}, {0.1, 0.05}, {0.2, 0}, {0.1, -0.05}, {-0.1, -0.05}};
  for (int k = 0; k < 6; ++k) {
    hf[36 + k] = {-0.5 + eye[k][0], eye[k][1]};
    hf[42 + k] = {0.5 + eye[k][0], eye[k][1]};
  }
  for (int i = 48; i < 68; ++i) hf[i] = {-0.4 + 0.8 * (i - 48) / 19.0, -0.9 - 0.05 * (i % 2)};
  HeadFrameTransform t;
  t.origin_px = {f.cx, f.cy};
  t.roll_rad = f.roll;
  t.scale_px = f.scale;
  Landmarks68 px{};
  for (int i = 0; i < kLandmarkCount; ++i) px[i] = FromHeadFrame(t, hf[i]);
  return px;
}

// The detector's box for a face (the policy's initial framing), so that the
// box model learned from detections stays where it starts.
FaceBox DetectorBox(const FaceSpec& f) {
  return TrackingPolicy(TrackerOptions{}).BoxFrom(FaceLandmarks(f));
}

// One frame as the policy sees it. The shape predictor finds `face` in any
// box (it always returns a face shape: without a face, one centred in the
// box); the detector finds `detections`; a verification finds `verified`.
struct ScriptedFrame : FrameEvidence {
  int w = 640, h = 480;
  std::optional<FaceSpec> face;
  std::vector<FaceDetection> detections;
  std::optional<FaceVerification> verified;
  std::optional<double> region_change;  // nullopt: nothing to compare
  int detect_calls = 0, verify_calls = 0, forget_calls = 0;

  int width() const override { return w; }
  int height() const override { return h; }
  std::vector<FaceDetection> DetectFaces() override {
    ++detect_calls;
    return detections;
  }
  std::optional<FaceVerification> Verify(const FaceBox&) override {
    ++verify_calls;
    return verified;
  }
  Landmarks68 Fit(const FaceBox& box, double) override {
    if (face) return FaceLandmarks(*face);
    return FaceLandmarks({box.cx(), box.cy() - 0.2 * box.width, box.width / 2.44, 0});
  }
  std::optional<double> RegionChange(const FaceBox&) override { return region_change; }
  void RememberRegion(const FaceBox&) override {}
  void ForgetRegion() override { ++forget_calls; }
};

FaceDetection DetectionOf(const FaceSpec& f, double score = 1.0) {
  return {DetectorBox(f), score};
}

// A frame with the face at `f`, found by the detector and by verifications.
ScriptedFrame FrameWith(const FaceSpec& f, double score = 1.0) {
  ScriptedFrame s;
  s.face = f;
  s.detections = {DetectionOf(f, score)};
  s.verified = FaceVerification{DetectionOf(f, score), 0.9};
  s.region_change = 2.0;
  return s;
}

// A policy with the default options but a verification every `frames` frames.
TrackingPolicy VerifyingEvery(int frames) {
  TrackerOptions o;
  o.verify_interval_frames = frames;
  return TrackingPolicy(o);
}

TEST(TrackingPolicy, NoFaceIsLostAfterAFullDetection) {
  TrackingPolicy p(TrackerOptions{});
  ScriptedFrame s;
  const TrackResult r = p.Track(s, 0, 0.0);
  EXPECT_EQ(r.state, TrackState::kLost);
  EXPECT_TRUE(r.detection_ran);
  EXPECT_EQ(r.faces_detected, 0);
  EXPECT_EQ(r.confidence, 0.0);
  EXPECT_FALSE(r.landmarks_px.has_value());
  EXPECT_FALSE(p.tracking());
}

TEST(TrackingPolicy, ADetectionStartsATrackThatFollowsWithoutDetecting) {
  TrackingPolicy p(TrackerOptions{});
  ScriptedFrame s = FrameWith({});
  const TrackResult first = p.Track(s, 0, 0.0);
  EXPECT_EQ(first.state, TrackState::kReacquired);
  EXPECT_TRUE(first.detection_ran);
  EXPECT_DOUBLE_EQ(first.confidence, TrackingPolicy::ScoreConfidence(1.0));
  ASSERT_TRUE(first.landmarks_px.has_value());
  for (int i = 1; i < 4; ++i) {
    const TrackResult r = p.Track(s, i, i / 30.0);
    EXPECT_EQ(r.state, TrackState::kTracking) << i;
    EXPECT_FALSE(r.detection_ran) << i;
    EXPECT_FALSE(r.verification_ran) << i;
  }
  EXPECT_EQ(s.detect_calls, 1);
  EXPECT_EQ(s.verify_calls, 0);
}

TEST(TrackingPolicy, VerifiesEveryIntervalAndTheConfidenceDecaysInBetween) {
  TrackingPolicy p = VerifyingEvery(5);
  ScriptedFrame s = FrameWith({}, 1.0);
  p.Track(s, 0, 0.0);
  const double c0 = TrackingPolicy::ScoreConfidence(1.0);
  for (int i = 1; i < 5; ++i) {
    const TrackResult r = p.Track(s, i, i / 30.0);
    EXPECT_NEAR(r.confidence, c0 * (1.0 - 0.03 * i), 1e-12) << i;
  }
  s.verified->detection.score = 0.0;  // the verification scores lower
  const TrackResult v = p.Track(s, 5, 5 / 30.0);
  EXPECT_TRUE(v.verification_ran);
  EXPECT_EQ(s.verify_calls, 1);
  EXPECT_FALSE(v.reanchored);  // IoU 0.9: the landmarks are on the face
  EXPECT_EQ(v.state, TrackState::kTracking);
  EXPECT_DOUBLE_EQ(v.confidence, TrackingPolicy::ScoreConfidence(0.0));
}

TEST(TrackingPolicy, TheConfidenceDecayIsFlooredAtHalf) {
  TrackingPolicy p = VerifyingEvery(100);
  ScriptedFrame s = FrameWith({});
  p.Track(s, 0, 0.0);
  TrackResult r;
  for (int i = 1; i < 40; ++i) r = p.Track(s, i, i / 30.0);
  EXPECT_DOUBLE_EQ(r.confidence, 0.5 * TrackingPolicy::ScoreConfidence(1.0));
}

TEST(TrackingPolicy, AVerificationOffTheLandmarksReanchorsThemInItsBox) {
  TrackingPolicy p = VerifyingEvery(2);
  ScriptedFrame s = FrameWith({});
  p.Track(s, 0, 0.0);
  p.Track(s, 1, 0.03);
  FaceDetection shifted = DetectionOf({330, 240, 60, 0});
  s.verified = FaceVerification{shifted, 0.3};
  const TrackResult r = p.Track(s, 2, 0.06);
  EXPECT_TRUE(r.verification_ran);
  EXPECT_TRUE(r.reanchored);
  EXPECT_EQ(r.state, TrackState::kTracking);
  EXPECT_DOUBLE_EQ(r.box.left, shifted.box.left);
  EXPECT_DOUBLE_EQ(r.box.width, shifted.box.width);
}

// Evidence of failure skips the region verification and searches the frame.
void ExpectSearchAtOnce(ScriptedFrame& s, TrackingPolicy& p, int index) {
  const int detects = s.detect_calls, verifies = s.verify_calls;
  const TrackResult r = p.Track(s, index, index / 30.0);
  EXPECT_TRUE(r.verification_ran);
  EXPECT_TRUE(r.detection_ran);
  EXPECT_EQ(s.detect_calls, detects + 1);
  EXPECT_EQ(s.verify_calls, verifies);
}

TEST(TrackingPolicy, AJumpOfTheLandmarksSearchesTheFrameAtOnce) {
  TrackingPolicy p(TrackerOptions{});
  ScriptedFrame s = FrameWith({});
  p.Track(s, 0, 0.0);
  const FaceSpec moved{320 + 0.6 * 2.44 * 60, 240, 60, 0};  // 0.6 face widths
  s = FrameWith(moved);
  ExpectSearchAtOnce(s, p, 1);
}

TEST(TrackingPolicy, AScaleChangeSearchesTheFrameAtOnce) {
  TrackingPolicy p(TrackerOptions{});
  ScriptedFrame s = FrameWith({});
  p.Track(s, 0, 0.0);
  s = FrameWith({320, 240, 60 * 1.4, 0});
  ExpectSearchAtOnce(s, p, 1);
}

TEST(TrackingPolicy, ACutInTheFaceRegionSearchesTheFrameAtOnce) {
  const TrackerOptions o;
  TrackingPolicy p(o);
  ScriptedFrame s = FrameWith({});
  p.Track(s, 0, 0.0);
  s.region_change = o.max_region_change - 1;
  const TrackResult calm = p.Track(s, 1, 0.03);
  EXPECT_FALSE(calm.verification_ran);
  s.region_change = o.max_region_change + 1;
  ExpectSearchAtOnce(s, p, 2);
}

TEST(TrackingPolicy, LandmarksLeavingTheFrameSearchAtOnce) {
  TrackingPolicy p(TrackerOptions{});
  ScriptedFrame s = FrameWith({600, 240, 60, 0});
  p.Track(s, 0, 0.0);
  s.w = 560;  // most of the face now outside the frame
  ExpectSearchAtOnce(s, p, 1);
}

TEST(TrackingPolicy, AFailedVerificationWithAFaceNearbyKeepsTheTrack) {
  TrackingPolicy p = VerifyingEvery(1);
  ScriptedFrame s = FrameWith({});
  p.Track(s, 0, 0.0);
  s.verified.reset();
  const TrackResult r = p.Track(s, 1, 0.03);
  EXPECT_TRUE(r.detection_ran);
  EXPECT_TRUE(r.reanchored);
  EXPECT_EQ(r.state, TrackState::kTracking);
  EXPECT_DOUBLE_EQ(r.confidence, TrackingPolicy::ScoreConfidence(1.0));
}

TEST(TrackingPolicy, AFailedVerificationWithAnotherFaceFarAwayStartsANewTrack) {
  TrackingPolicy p = VerifyingEvery(1);
  ScriptedFrame s = FrameWith({160, 240, 40, 0});
  p.Track(s, 0, 0.0);
  const FaceSpec other{480, 240, 40, 0};  // 2.9 face widths away
  s.verified.reset();
  s.detections = {DetectionOf(other, 0.5)};
  s.face.reset();  // the predictor in the old box finds a shape there
  const TrackResult r = p.Track(s, 1, 0.03);
  EXPECT_EQ(r.state, TrackState::kReacquired);
  EXPECT_DOUBLE_EQ(r.box.left, s.detections[0].box.left);
  EXPECT_DOUBLE_EQ(r.confidence, TrackingPolicy::ScoreConfidence(0.5));
  EXPECT_TRUE(p.tracking());
}

TEST(TrackingPolicy, AFailedVerificationWithNoFaceLosesTheTrackAndForgetsTheRegion) {
  TrackingPolicy p = VerifyingEvery(1);
  ScriptedFrame s = FrameWith({});
  p.Track(s, 0, 0.0);
  s.verified.reset();
  s.detections.clear();
  const TrackResult r = p.Track(s, 1, 0.03);
  EXPECT_EQ(r.state, TrackState::kLost);
  EXPECT_EQ(r.confidence, 0.0);
  EXPECT_FALSE(r.landmarks_px.has_value());
  EXPECT_EQ(s.forget_calls, 1);
  EXPECT_FALSE(p.tracking());
  s.detections = {DetectionOf({})};
  EXPECT_EQ(p.Track(s, 2, 0.06).state, TrackState::kReacquired);
}

TEST(TrackingPolicy, AfterALossTheSamePersonIsPreferredOverABetterScoringStranger) {
  TrackingPolicy p = VerifyingEvery(1);
  const FaceSpec person{200, 240, 40, 0};
  ScriptedFrame s = FrameWith(person);
  p.Track(s, 0, 0.0);
  s.verified.reset();
  s.detections.clear();
  p.Track(s, 1, 0.03);  // lost where the person was
  const FaceDetection stranger = DetectionOf({480, 240, 40, 0}, 2.0);
  const FaceDetection same = DetectionOf({210, 240, 40, 0}, 0.1);
  s.detections = {stranger, same};  // best score first, as the detector sorts
  s.face = FaceSpec{210, 240, 40, 0};
  const TrackResult r = p.Track(s, 2, 0.06);
  EXPECT_EQ(r.state, TrackState::kReacquired);
  EXPECT_DOUBLE_EQ(r.box.left, same.box.left);

  // A new sequence forgets the person: the best score wins.
  p.Reset();
  const TrackResult fresh = p.Track(s, 0, 0.0);  // frame order restarts too
  EXPECT_DOUBLE_EQ(fresh.box.left, stranger.box.left);
}

TEST(TrackingPolicy, AFaceOfAnotherSizeIsNotTakenForTheSamePerson) {
  TrackingPolicy p = VerifyingEvery(1);
  ScriptedFrame s = FrameWith({200, 240, 40, 0});
  p.Track(s, 0, 0.0);
  s.verified.reset();
  s.detections.clear();
  p.Track(s, 1, 0.03);
  const FaceDetection big_near = DetectionOf({205, 240, 80, 0}, 0.1);  // twice the size
  const FaceDetection far = DetectionOf({480, 240, 40, 0}, 2.0);
  s.detections = {far, big_near};
  s.face = FaceSpec{480, 240, 40, 0};
  EXPECT_DOUBLE_EQ(p.Track(s, 2, 0.06).box.left, far.box.left);
}

TEST(TrackingPolicy, FitDetectedRefitsATiltedFaceAtItsRoll) {
  struct RollFrame : ScriptedFrame {
    std::vector<double> rolls;
    Landmarks68 Fit(const FaceBox& box, double roll) override {
      rolls.push_back(roll);
      return ScriptedFrame::Fit(box, roll);
    }
  };
  RollFrame upright;
  upright.face = FaceSpec{};
  TrackingPolicy::FitDetected(upright, DetectorBox({}));
  EXPECT_EQ(upright.rolls, std::vector<double>{0.0});
  RollFrame tilted;
  tilted.face = FaceSpec{320, 240, 60, 0.3};
  TrackingPolicy::FitDetected(tilted, DetectorBox({}));
  ASSERT_EQ(tilted.rolls.size(), 3u);  // upright, then twice at the implied roll
  EXPECT_NEAR(tilted.rolls[1], 0.3, 1e-9);
}

TEST(TrackingPolicyDeathTest, FrameIndicesMustIncrease) {
  TrackingPolicy p(TrackerOptions{});
  ScriptedFrame s = FrameWith({});
  p.Track(s, 3, 0.1);
  EXPECT_DEATH(p.Track(s, 3, 0.2), "frame indices must increase");
  EXPECT_DEATH(p.Track(s, 4, 0.05), "timestamps must not decrease");
}

}  // namespace
}  // namespace padface
