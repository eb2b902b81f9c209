// Unit tests of capture and tracking that need no shared data: the pure PEP
// measurement (exactness on template-deformed landmarks, invariance to
// roll/scale/translation), head pose, One Euro, the neutral estimator and
// frame sources on files made here.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "padface/core/model_files.h"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "padface/capture/frame_source.h"
#include "padface/synth/forward.h"
#include "padface/tracking/head_pose.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/one_euro.h"
#include "padface/tracking/pep_measure.h"
#include "noise_clip.h"
#include "test_support.h"

namespace padface {
using synth::PepsToFaps;
using tracking::DefaultNeutralFacePrior;
using tracking::DisplaceLandmarks;
using tracking::EstimateHeadPose;
using tracking::FdpCodes;
using tracking::FdpPoint;
using tracking::FromHeadFrame;
using tracking::HeadFrameOf;
using tracking::HeadFrameTransform;
using tracking::HeadPose;
using tracking::MeasurePeps;
using tracking::NeutralEstimator;
using tracking::NeutralFaceFromPixels;
using tracking::NeutralFacePrior;
using tracking::NeutralMode;
using tracking::OneEuroFilter;
using tracking::ParseNeutralFacePrior;
using tracking::PepMeasureExtras;
using tracking::PepMeasureOptions;
using tracking::PepMeasurement;
using tracking::ProjectHeadTemplate;
using tracking::PupilPair;
using tracking::StrangerNeutralOptions;
using tracking::ToHeadFrame;
namespace {

using test::HandTemplates;
using capture::DecodeAhead;
using capture::Frame;
using capture::FrameSource;
using capture::OpenFrameSource;
using capture::SourceOptions;


constexpr double kPi = 3.14159265358979323846;
constexpr int kW = 640, kH = 480;

// A frontal neutral face in pixels: the 3D template seen at 600 mm.
Landmarks68 FrontalNeutralPx() {
  HeadPose p;
  p.translation_mm = {0, 0, 600};
  return ProjectHeadTemplate(p, kW, kH);
}

Landmarks68 Similarity(const Landmarks68& l, double angle, double scale, double tx, double ty) {
  Landmarks68 out;
  const double c = std::cos(angle), s = std::sin(angle);
  for (int i = 0; i < kLandmarkCount; ++i) {
    const double x = l[i].x - 320, y = l[i].y - 240;
    out[i] = {320 + tx + scale * (c * x - s * y), 240 + ty + scale * (s * x + c * y)};
  }
  return out;
}

// PEPs that the landmarks determine through the templates.
bool Solved(PepId id) {
  return id != PepId::k2_2L && id != PepId::k2_2R && id != PepId::k2_3L &&
         id != PepId::k2_3R && id != PepId::k3_3;
}

TEST(HeadFrame, RoundTripAndInvariance) {
  const Landmarks68 l = FrontalNeutralPx();
  const HeadFrameTransform t = HeadFrameOf(l);
  for (const Point2& p : l) {
    const Point2 q = FromHeadFrame(t, ToHeadFrame(t, p));
    EXPECT_NEAR(q.x, p.x, 1e-9);
    EXPECT_NEAR(q.y, p.y, 1e-9);
  }
  const Landmarks68 a = ToHeadFrame(l);
  const Landmarks68 b = ToHeadFrame(Similarity(l, 0.3, 1.7, 25, -40));
  for (int i = 0; i < kLandmarkCount; ++i) {
    EXPECT_NEAR(a[i].x, b[i].x, 1e-9);
    EXPECT_NEAR(a[i].y, b[i].y, 1e-9);
  }
  // Axes: subject's left eye (42-47) has x > 0, brows y > 0, chin y < 0.
  EXPECT_GT(a[45].x, 0);
  EXPECT_GT(a[24].y, 0);
  EXPECT_LT(a[8].y, 0);
  EXPECT_NEAR(a[39].x - a[36].x + a[45].x - a[42].x, 1.0, 0.2);  // two eye widths ~ 1
}

TEST(Fdp, MappingFollowsReference) {
  const Landmarks68 l = FrontalNeutralPx();
  EXPECT_DOUBLE_EQ(FdpPoint(l, "2.1")->x, l[8].x);
  EXPECT_DOUBLE_EQ(FdpPoint(l, "3.1")->y, (l[43].y + l[44].y) / 2);
  EXPECT_DOUBLE_EQ(FdpPoint(l, "8.3")->x, l[54].x);
  EXPECT_DOUBLE_EQ(FdpPoint(l, "9.15")->y, l[33].y);
  EXPECT_FALSE(FdpPoint(l, "3.13").has_value());
  EXPECT_GE(FdpCodes().size(), 40u);
}

TEST(PepMeasure, NeutralReadsZero) {
  const Landmarks68 l = FrontalNeutralPx();
  auto n = NeutralFaceFromPixels(l);
  ASSERT_TRUE(n.ok()) << n.error().message;
  const PepMeasurement m = MeasurePeps(l, *n, HandTemplates());
  for (int i = 0; i < kPepCount; ++i) EXPECT_NEAR(m.raw[PepAt(i)], 0.0, 1e-9) << Info(PepAt(i)).code;
}

TEST(PepMeasure, ExactOnTemplateDeformedLandmarks) {
  const Landmarks68 l = FrontalNeutralPx();
  auto n = NeutralFaceFromPixels(l);
  ASSERT_TRUE(n.ok());
  const PepFapTemplates& tpl = HandTemplates();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  for (int trial = 0; trial < 20; ++trial) {
    Peps truth;
    for (int i = 0; i < kPepCount; ++i) {
      if (Solved(PepAt(i))) truth[PepAt(i)] = u(rng);
    }
    // Mouth opening cannot be negative beyond closed lips; keep it physical.
    truth[PepId::k3_1] = std::abs(truth[PepId::k3_1]);
    const Landmarks68 moved = DisplaceLandmarks(l, *n, PepsToFaps(tpl, truth));
    // The same under an arbitrary similarity (roll, scale, translation).
    for (const Landmarks68& face : {moved, Similarity(moved, -0.4, 0.6, 30, 12)}) {
      const PepMeasurement m = MeasurePeps(face, *n, tpl);
      for (int i = 0; i < kPepCount; ++i) {
        const PepId id = PepAt(i);
        EXPECT_NEAR(m.raw[id], truth[id], 1e-6) << Info(id).code << " trial " << trial;
      }
    }
  }
}

TEST(PepMeasure, GazeFromPupils) {
  const Landmarks68 l = FrontalNeutralPx();
  const double eye_w = std::hypot(l[45].x - l[42].x, l[45].y - l[42].y);
  const auto mid = [&](int a, int b) { return Point2{(l[a].x + l[b].x) / 2, (l[a].y + l[b].y) / 2}; };
  PupilPair neutral_pupils{mid(36, 39), mid(42, 45), 1, 1};
  auto n = NeutralFaceFromPixels(l, neutral_pupils);
  ASSERT_TRUE(n.ok());
  const PepFapTemplates& tpl = HandTemplates();
  // Look 15 degrees to the subject's left (image right) and 10 degrees down.
  const PepMeasureOptions o;
  const double r = o.eyeball_radius_eye_widths * eye_w;
  const double yaw = 15 * kPi / 180, pitch = 10 * kPi / 180;
  PupilPair p = neutral_pupils;
  for (Point2* q : {&p.right, &p.left}) {
    q->x += r * std::sin(yaw);
    q->y += r * std::sin(pitch);  // image y down = looking down
  }
  PepMeasureExtras ex;
  ex.pupils_px = p;
  const PepMeasurement m = MeasurePeps(l, *n, tpl, ex, o);
  EXPECT_NEAR(m.raw[PepId::k2_2L], yaw / 1e-5 / tpl.by_pep[Index(PepId::k2_2L)].fmax, 1e-6);
  EXPECT_NEAR(m.raw[PepId::k2_2R], yaw / 1e-5 / tpl.by_pep[Index(PepId::k2_2R)].fmax, 1e-6);
  EXPECT_NEAR(m.raw[PepId::k2_3L], pitch / 1e-5 / tpl.by_pep[Index(PepId::k2_3L)].fmax, 1e-6);
  EXPECT_GT(m.raw[PepId::k2_2L], 0.3);  // "look left" is positive
  EXPECT_GT(m.raw[PepId::k2_3L], 0.3);  // "look down" is positive
  EXPECT_GT(m.observation.confidence[PepId::k2_2L], 0.5);
  // Without pupils the gaze PEPs are unobserved.
  const PepMeasurement none = MeasurePeps(l, *n, tpl);
  EXPECT_EQ(none.observation.confidence[PepId::k2_2L], 0.0);
}

TEST(PepMeasure, PoutProxyAndConfidences) {
  const Landmarks68 l = FrontalNeutralPx();
  auto n = NeutralFaceFromPixels(l);
  ASSERT_TRUE(n.ok());
  // Show more lip: raise 51 and lower 57 by 0.05 eye distances.
  Landmarks68 pout = l;
  const double e = HeadFrameOf(l).scale_px * 0.05;
  pout[51].y -= e;
  pout[57].y += e;
  const PepMeasurement m = MeasurePeps(pout, *n, HandTemplates());
  EXPECT_GT(m.raw[PepId::k3_3], 0.1);
  EXPECT_LT(m.observation.confidence[PepId::k3_3], 0.5);
  EXPECT_NEAR(m.observation.confidence[PepId::k3_1], 1.0, 1e-9);
  // A head turned to the subject's left lowers confidence, more on the left.
  PepMeasureExtras ex;
  ex.pose = HeadPose{};
  ex.pose->yaw_rad = 0.35;
  const PepMeasurement t = MeasurePeps(l, *n, HandTemplates(), ex);
  EXPECT_LT(t.observation.confidence[PepId::k1_1L], t.observation.confidence[PepId::k1_1R]);
  EXPECT_LT(t.observation.confidence[PepId::k1_1R], 1.0);
}

TEST(PepMeasure, HeadPitchIsNotAnExpression) {
  // Pitch the template head by 15 degrees: vertical distances shrink; the
  // eye-nose rescaling must keep PEPs near 0.
  HeadPose p;
  p.translation_mm = {0, 0, 600};
  const Landmarks68 l0 = ProjectHeadTemplate(p, kW, kH);
  p.pitch_rad = 15 * kPi / 180;
  const Landmarks68 l1 = ProjectHeadTemplate(p, kW, kH);
  auto n = NeutralFaceFromPixels(l0);
  ASSERT_TRUE(n.ok());
  PepMeasureOptions off;
  off.correct_foreshortening = false;
  off.correct_pose = false;
  PepMeasureExtras ex;
  ex.pose = p;
  const PepMeasurement a = MeasurePeps(l1, *n, HandTemplates(), ex);
  const PepMeasurement b = MeasurePeps(l1, *n, HandTemplates(), ex, off);
  EXPECT_TRUE(a.pose_corrected);
  double sa = 0, sb = 0;
  for (int i = 0; i < kPepCount; ++i) {
    sa += std::abs(a.raw[PepAt(i)]);
    sb += std::abs(b.raw[PepAt(i)]);
  }
  EXPECT_LT(sa, 0.1 * sb) << sa << " vs " << sb;
  for (int i = 0; i < kPepCount; ++i) {
    EXPECT_LT(std::abs(a.raw[PepAt(i)]), 0.1) << Info(PepAt(i)).code;
  }
}

TEST(HeadPose, RecoversKnownPose) {
  for (const auto& ypr : std::vector<std::array<double, 3>>{
           {0, 0, 0}, {0.3, 0, 0}, {-0.25, 0.15, 0}, {0.1, -0.2, 0.3}, {0, 0, -0.5}}) {
    HeadPose truth;
    truth.yaw_rad = ypr[0];
    truth.pitch_rad = ypr[1];
    truth.roll_rad = ypr[2];
    truth.translation_mm = {20, -10, 550};
    const Landmarks68 l = ProjectHeadTemplate(truth, kW, kH);
    auto est = EstimateHeadPose(l, kW, kH, std::nullopt);
    ASSERT_TRUE(est.ok()) << est.error().message;
    EXPECT_NEAR(est->yaw_rad, truth.yaw_rad, 1e-3);
    EXPECT_NEAR(est->pitch_rad, truth.pitch_rad, 1e-3);
    EXPECT_NEAR(est->roll_rad, truth.roll_rad, 1e-3);
    EXPECT_NEAR(est->translation_mm[2], 550, 1.0);
    EXPECT_LT(est->reprojection_rms_px, 1e-3);
  }
  // Signs: a head turned to the subject's left moves the nose tip toward the
  // subject's left, which is image right.
  HeadPose left;
  left.yaw_rad = 0.3;
  left.translation_mm = {0, 0, 600};
  const Landmarks68 l = ProjectHeadTemplate(left, kW, kH);
  EXPECT_GT(l[30].x, (l[39].x + l[42].x) / 2);
}

TEST(OneEuro, SmoothsNoiseFollowsSteps) {
  OneEuroFilter f;
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.1);
  double sq_in = 0, sq_out = 0;
  for (int i = 0; i < 300; ++i) {
    const double x = noise(rng);
    const double y = f.Apply(i / 30.0, x);
    if (i > 30) {
      sq_in += x * x;
      sq_out += y * y;
    }
  }
  EXPECT_LT(sq_out, 0.5 * sq_in);
  f.Reset();
  EXPECT_DOUBLE_EQ(f.Apply(100.0, 0.0), 0.0);  // first sample passes through
  double y = 0;
  for (int i = 1; i <= 30; ++i) y = f.Apply(100.0 + i / 30.0, 1.0);
  EXPECT_GT(y, 0.95);  // a step is followed within one second
  EXPECT_DOUBLE_EQ(f.Apply(100.0 + 30 / 30.0, 5.0), y);  // repeated timestamp: no change
}

TEST(NeutralEstimator, StrangerTakesIdentityNotExpression) {
  const NeutralFacePrior& prior = DefaultNeutralFacePrior();
  // A person whose nose is longer than the population's (identity) and who
  // smiles through the whole clip (expression: corners up).
  Landmarks68 person = prior.mean_hf;
  for (int i = 31; i <= 35; ++i) person[i].y -= 0.06;
  Landmarks68 smiling = person;
  smiling[48].y += 0.08;
  smiling[54].y += 0.08;
  NeutralEstimator e = NeutralEstimator::Stranger(prior);
  EXPECT_FALSE(e.Current().has_value());
  for (int k = 0; k < 60; ++k) e.Observe(k / 30.0, smiling, std::nullopt, std::nullopt, 0.9);
  ASSERT_TRUE(e.Current().has_value());
  const Landmarks68& n = e.Current()->landmarks_hf;
  // Nose base mostly taken from the person; the smile mostly not.
  EXPECT_LT(std::abs(n[33].y - person[33].y), 0.4 * 0.06);
  EXPECT_LT(std::abs(n[54].y - prior.mean_hf[54].y), 0.3 * 0.08);
  EXPECT_LT(e.Current()->confidence, 1.0);
  // Low-confidence frames are ignored; Reset forgets.
  e.Reset();
  e.Observe(0, smiling, std::nullopt, std::nullopt, 0.1);
  EXPECT_FALSE(e.Current().has_value());
}

TEST(NeutralEstimator, MemoryIsBounded) {
  StrangerNeutralOptions o;
  o.max_samples = 50;
  NeutralEstimator e = NeutralEstimator::Stranger(DefaultNeutralFacePrior(), o);
  for (int k = 0; k < 20000; ++k) {
    e.Observe(k / 30.0, DefaultNeutralFacePrior().mean_hf, std::nullopt, std::nullopt, 1.0);
  }
  EXPECT_LT(e.samples(), 50);
  EXPECT_GT(e.samples(), 10);
}

TEST(NeutralEstimator, CalibrationWindow) {
  const Landmarks68 shape = ToHeadFrame(FrontalNeutralPx());
  NeutralEstimator e = NeutralEstimator::Stranger(DefaultNeutralFacePrior());
  e.BeginCalibration(0);
  EXPECT_EQ(e.mode(), NeutralMode::kCalibrating);
  e.Observe(0.0, shape, std::nullopt, std::nullopt, 1.0);
  EXPECT_FALSE(e.EndCalibration(0.1).ok());  // too few frames
  EXPECT_EQ(e.mode(), NeutralMode::kStranger);
  e.BeginCalibration(1);
  for (int k = 0; k < 10; ++k) e.Observe(1 + k / 30.0, shape, std::nullopt, std::nullopt, 1.0);
  ASSERT_TRUE(e.EndCalibration(2).ok());
  EXPECT_EQ(e.mode(), NeutralMode::kGiven);
  EXPECT_NEAR(e.Current()->landmarks_hf[57].y, shape[57].y, 1e-12);
}

TEST(NeutralPrior, RejectsBadFiles) {
  EXPECT_FALSE(ParseNeutralFacePrior("{", "x.json").ok());
  EXPECT_FALSE(ParseNeutralFacePrior(R"({"schema":"padface.neutral_face","version":2})", "x").ok());
  auto round = ParseNeutralFacePrior(ToJson(DefaultNeutralFacePrior()), "round");
  ASSERT_TRUE(round.ok()) << round.error().message;
  EXPECT_NEAR(round->mean_hf[8].y, DefaultNeutralFacePrior().mean_hf[8].y, 1e-4);
}

// ---------------------------------------------------------------- capture
class CaptureFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("padface_capture_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

TEST_F(CaptureFiles, MissingEmptyAndNonVideoFilesNameTheFile) {
  auto a = OpenFrameSource(Path("nope.mp4"));
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find("nope.mp4"), std::string::npos);
  std::ofstream(Path("empty.mp4")).close();
  auto b = OpenFrameSource(Path("empty.mp4"));
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("empty.mp4"), std::string::npos);
  std::ofstream(Path("text.mp4")) << "this is not a video at all\n";
  auto c = OpenFrameSource(Path("text.mp4"));
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("text.mp4"), std::string::npos);
  std::ofstream(Path("bad.png")) << "not a png";
  auto d = OpenFrameSource(Path("bad.png"));
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("bad.png"), std::string::npos);
  std::filesystem::create_directories(Path("emptydir"));
  EXPECT_FALSE(OpenFrameSource(Path("emptydir")).ok());
}

TEST_F(CaptureFiles, ImageFolderInOrderWithTimestamps) {
  for (int i : {2, 0, 1}) {
    cv::Mat m(40, 60, CV_8UC1, cv::Scalar(i * 100));
    cv::imwrite(Path("img" + std::to_string(i) + ".png"), m);
  }
  std::ofstream(Path("notes.txt")) << "ignored";
  SourceOptions so;
  so.image_sequence_fps = 10;
  auto src = OpenFrameSource(dir_.string(), so);
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_FALSE((*src)->info().is_still);
  for (int i = 0; i < 3; ++i) {
    auto f = (*src)->Next();
    ASSERT_TRUE(f.ok() && f->has_value());
    EXPECT_EQ((*f)->index, i);
    EXPECT_DOUBLE_EQ((*f)->timestamp_s, i * 0.1);
    EXPECT_EQ((*f)->image_bgr.type(), CV_8UC3);
    EXPECT_EQ((*f)->image_bgr.at<cv::Vec3b>(0, 0)[0], i * 100);
  }
  auto end = (*src)->Next();
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(end->has_value());
  auto single = OpenFrameSource(Path("img1.png"));
  ASSERT_TRUE(single.ok());
  EXPECT_TRUE((*single)->info().is_still);
}

// Everything a source yields, in order: frames (index, timestamp, pixels),
// then the end or the error message, and what a second call after it gives.
struct Yielded {
  std::vector<Frame> frames;
  std::string end;    // "" at the normal end, else the error message
  std::string again;  // the same, from one more Next() after the end
};
Yielded Drain(FrameSource& src) {
  Yielded y;
  auto tail = [](const Expected<std::optional<Frame>>& f) {
    return f.ok() ? std::string(f->has_value() ? "frame" : "") : f.error().message;
  };
  for (;;) {
    auto f = src.Next();
    if (!f.ok() || !f->has_value()) {
      y.end = tail(f);
      y.again = tail(src.Next());
      return y;
    }
    y.frames.push_back(std::move(**f));
  }
}

TEST_F(CaptureFiles, DecodeAheadYieldsTheSameFramesEndAndError) {
  const std::string full = Path("clip.avi"), cut = Path("cut.avi");
  ASSERT_TRUE(test::WriteNoiseClip(full, 60, 5));
  test::WriteCutCopy(full, cut, 0.5);
  for (const std::string& path : {full, cut}) {
    auto direct = OpenFrameSource(path);
    ASSERT_TRUE(direct.ok()) << direct.error().message;
    const Yielded want = Drain(**direct);
    ASSERT_GT(want.frames.size(), 10u) << path;
    for (int depth : {1, 4}) {
      auto opened = OpenFrameSource(path);
      ASSERT_TRUE(opened.ok());
      auto ahead = DecodeAhead(std::move(*opened), depth);
      EXPECT_EQ(ahead->info().frame_count, (*direct)->info().frame_count);
      const Yielded got = Drain(*ahead);
      ASSERT_EQ(got.frames.size(), want.frames.size()) << path << " depth " << depth;
      for (size_t i = 0; i < want.frames.size(); ++i) {
        EXPECT_EQ(got.frames[i].index, want.frames[i].index);
        EXPECT_EQ(got.frames[i].timestamp_s, want.frames[i].timestamp_s);
        EXPECT_EQ(cv::norm(got.frames[i].image_bgr, want.frames[i].image_bgr, cv::NORM_INF), 0.0)
            << path << " frame " << i;
      }
      EXPECT_EQ(got.end, want.end) << path;
      EXPECT_EQ(got.again, want.again) << path;
    }
  }
  EXPECT_NE(Drain(**OpenFrameSource(cut)).end, "");  // the cut clip does end in an error
  // Dropped after a few frames, with the decode thread waiting on a full
  // queue: the destructor returns (the test would hang otherwise).
  auto opened = OpenFrameSource(full);
  ASSERT_TRUE(opened.ok());
  auto ahead = DecodeAhead(std::move(*opened), 2);
  for (int i = 0; i < 3; ++i) {
    auto f = ahead->Next();
    ASSERT_TRUE(f.ok() && f->has_value());
    EXPECT_EQ((*f)->index, i);
  }
  ahead.reset();
}

TEST_F(CaptureFiles, TruncatedVideoYieldsFramesThenReportsWhere) {
  const std::string full = Path("clip.avi");
  ASSERT_TRUE(test::WriteNoiseClip(full, 80, 3));
  // Complete file: 80 frames, increasing timestamps, normal end.
  {
    auto src = OpenFrameSource(full);
    ASSERT_TRUE(src.ok()) << src.error().message;
    int n = 0;
    double last = -1;
    while (true) {
      auto f = (*src)->Next();
      ASSERT_TRUE(f.ok()) << f.error().message;
      if (!f->has_value()) break;
      EXPECT_GT((*f)->timestamp_s, last);
      last = (*f)->timestamp_s;
      ++n;
    }
    EXPECT_EQ(n, 80);
    EXPECT_NEAR(last, 79 / 25.0, 0.01);
  }
  // Cut at 40%: the first frames decode, then an error names file and frame.
  const std::string cut = Path("cut.avi");
  test::WriteCutCopy(full, cut, 0.4);
  auto src = OpenFrameSource(cut);
  ASSERT_TRUE(src.ok()) << src.error().message;
  int n = 0;
  std::string error;
  while (true) {
    auto f = (*src)->Next();
    if (!f.ok()) {
      error = f.error().message;
      break;
    }
    if (!f->has_value()) break;
    ++n;
  }
  EXPECT_GT(n, 10);
  EXPECT_LT(n, 60);
  EXPECT_NE(error.find("cut.avi"), std::string::npos) << "frames read: " << n;
  EXPECT_NE(error.find("frame " + std::to_string(n)), std::string::npos) << error;
}

}  // namespace
}  // namespace padface
