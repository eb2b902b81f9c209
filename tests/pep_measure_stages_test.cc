// MeasurePeps stage by stage (tracking/src/pep_measure_stages.h): each stage
// on its own input, writing only its own outputs. The whole measurement is
// tested in tracking_test.cc (PepMeasure.*).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "padface/synth/forward.h"
#include "padface/tracking/head_pose.h"
#include "padface/tracking/pep_measure.h"
#include "pep_measure_stages.h"
#include "test_support.h"

namespace padface::tracking::internal {
namespace {

using test::HandTemplates;

constexpr double kSentinel = 999.0;

Landmarks68 FrontalNeutralPx() {
  HeadPose p;
  p.translation_mm = {0, 0, 600};
  return ProjectHeadTemplate(p, 640, 480);
}

NeutralFace Neutral(const Landmarks68& px) {
  auto n = NeutralFaceFromPixels(px);
  EXPECT_TRUE(n.ok());
  return *n;
}

bool SolvedByTemplates(PepId id) {
  return id != PepId::k2_2L && id != PepId::k2_2R && id != PepId::k2_3L && id != PepId::k2_3R &&
         id != PepId::k3_3;
}

// Stage 2 reads zero on the neutral and writes only translation FAPs (the
// eyeball rotations 23-26 and the pout's 16-17 are other stages').
TEST(PepMeasureStages, ObserveFapsWritesTheInPlaneFapsOnly) {
  const NeutralFace n = Neutral(FrontalNeutralPx());
  Faps f;
  for (int k = 1; k <= kFapCount; ++k) f[k] = kSentinel;
  ObserveFaps(n.landmarks_hf, n, &f);
  int written = 0;
  for (int k = 1; k <= kFapCount; ++k) {
    if (f[k] == kSentinel) continue;
    ++written;
    EXPECT_NEAR(f[k], 0.0, 1e-12) << "FAP " << k;
    EXPECT_EQ(FapTable(k).motion, FapMotion::kTranslation) << "FAP " << k;
  }
  EXPECT_GT(written, 25);
  for (int k : {16, 17, 23, 24, 25, 26}) EXPECT_EQ(f[k], kSentinel) << "FAP " << k;
  // The right mouth corner (iBUG 48, FDP 8.4; the image's left) moved
  // outward by 50 MW units: FAP 54 (stretch_r_cornerlip, positive outward)
  // reads 50, the other corner's FAP 53 nothing.
  Landmarks68 c = n.landmarks_hf;
  c[48].x -= 50 * n.fapu.mw;
  ObserveFaps(c, n, &f);
  EXPECT_NEAR(f[54], 50.0, 1e-9);
  EXPECT_NEAR(f[53], 0.0, 1e-12);
}

// Stage 3 inverts the templates: FAPs made from known PEPs give them back,
// and it writes no gaze or pout PEP.
TEST(PepMeasureStages, SolveTemplatePepsInvertsTheTemplates) {
  const NeutralFace n = Neutral(FrontalNeutralPx());
  const PepFapTemplates& tpl = HandTemplates();
  Peps truth;
  double v = -0.7;
  for (int i = 0; i < kPepCount; ++i) {
    if (!SolvedByTemplates(PepAt(i))) continue;
    truth[PepAt(i)] = v;
    v += 0.11;
  }
  truth[PepId::k3_1] = 0.4;
  const Faps faps = synth::PepsToFaps(tpl, truth);
  Peps raw;
  for (int i = 0; i < kPepCount; ++i) raw[PepAt(i)] = kSentinel;
  SolveTemplatePeps(faps, n.fapu, tpl, /*ridge=*/1e-9, &raw);
  for (int i = 0; i < kPepCount; ++i) {
    const PepId id = PepAt(i);
    if (SolvedByTemplates(id))
      EXPECT_NEAR(raw[id], truth[id], 1e-5) << Info(id).code;
    else
      EXPECT_EQ(raw[id], kSentinel) << Info(id).code;
  }
  // A ridge shrinks the solution toward zero, never past it.
  Peps shrunk;
  SolveTemplatePeps(faps, n.fapu, tpl, /*ridge=*/0.5, &shrunk);
  double norm_truth = 0, norm_shrunk = 0;
  for (int i = 0; i < kPepCount; ++i) {
    if (!SolvedByTemplates(PepAt(i))) continue;
    norm_truth += truth[PepAt(i)] * truth[PepAt(i)];
    norm_shrunk += shrunk[PepAt(i)] * shrunk[PepAt(i)];
  }
  EXPECT_LT(norm_shrunk, norm_truth);
  EXPECT_GT(norm_shrunk, 0.0);
}

// Stage 1b: the same face 1; a face squashed vertically (a nod) scaled back
// up; the scale clamped to [0.6, 1.6]; a degenerate face 1.
TEST(PepMeasureStages, ForeshorteningScaleUndoesAVerticalSquash) {
  const NeutralFace n = Neutral(FrontalNeutralPx());
  EXPECT_DOUBLE_EQ(ForeshorteningScale(n.landmarks_hf, n.landmarks_hf), 1.0);
  const auto squashed = [&](double k) {
    Landmarks68 c = n.landmarks_hf;
    for (Point2& p : c) p.y *= k;
    return c;
  };
  EXPECT_NEAR(ForeshorteningScale(squashed(0.8), n.landmarks_hf), 1.25, 1e-9);
  EXPECT_DOUBLE_EQ(ForeshorteningScale(squashed(0.2), n.landmarks_hf), 1.6);
  EXPECT_DOUBLE_EQ(ForeshorteningScale(squashed(3.0), n.landmarks_hf), 0.6);
  EXPECT_DOUBLE_EQ(ForeshorteningScale(Landmarks68{}, n.landmarks_hf), 1.0);
}

// Stage 1a: at the neutral's own pose the landmarks come back unchanged; a
// head pitched 15 degrees comes back close to the neutral.
TEST(PepMeasureStages, PoseCorrectionBringsAPitchedHeadBack) {
  const Landmarks68 px = FrontalNeutralPx();
  const NeutralFace n = Neutral(px);
  HeadPose frontal;
  frontal.translation_mm = {0, 0, 600};
  auto same = PoseCorrectedLandmarks(n.landmarks_hf, n, frontal);
  ASSERT_TRUE(same.has_value());
  for (int i = 0; i < kLandmarkCount; ++i) {
    EXPECT_NEAR((*same)[i].x, n.landmarks_hf[i].x, 1e-6) << i;
    EXPECT_NEAR((*same)[i].y, n.landmarks_hf[i].y, 1e-6) << i;
  }
  HeadPose pitched = frontal;
  pitched.pitch_rad = 15 * 3.14159265358979323846 / 180;
  const Landmarks68 seen = ToHeadFrame(ProjectHeadTemplate(pitched, 640, 480));
  auto back = PoseCorrectedLandmarks(seen, n, pitched);
  ASSERT_TRUE(back.has_value());
  double before = 0, after = 0;
  for (int i = 0; i < kLandmarkCount; ++i) {
    before += std::hypot(seen[i].x - n.landmarks_hf[i].x, seen[i].y - n.landmarks_hf[i].y);
    after += std::hypot((*back)[i].x - n.landmarks_hf[i].x, (*back)[i].y - n.landmarks_hf[i].y);
  }
  EXPECT_LT(after, 0.2 * before) << after << " vs " << before;
}

// Stage 5: more visible lip reads as pout, and only FAPs 16, 17 and PEP 3.3
// are written.
TEST(PepMeasureStages, PoutFromTheVisibleLipHeight) {
  const NeutralFace n = Neutral(FrontalNeutralPx());
  Landmarks68 c = n.landmarks_hf;
  c[51].y += 0.05;  // head frame: eye distance 1, y up
  c[57].y -= 0.05;
  Faps f;
  Peps raw;
  for (int i = 0; i < kPepCount; ++i) raw[PepAt(i)] = kSentinel;
  MeasurePout(c, n, HandTemplates(), PepMeasureOptions{}, &f, &raw);
  EXPECT_GT(raw[PepId::k3_3], 0.1);
  EXPECT_GT(f[16], 0.0);
  EXPECT_EQ(raw[PepId::k3_1], kSentinel);
  MeasurePout(n.landmarks_hf, n, HandTemplates(), PepMeasureOptions{}, &f, &raw);
  EXPECT_NEAR(raw[PepId::k3_3], 0.0, 1e-12);
}

// Stage 4: a closed eye hides its pupil (confidence 0 for that eye only);
// without the neutral's pupils the confidence is 0.7 of the pupil's.
TEST(PepMeasureStages, GazeConfidenceFollowsTheLidAndTheNeutralPupil) {
  const Landmarks68 px = FrontalNeutralPx();
  const NeutralFace n = Neutral(px);  // no neutral pupils
  const HeadFrameTransform t = HeadFrameOf(px);
  const auto mid = [&](int a, int b) { return Point2{(px[a].x + px[b].x) / 2, (px[a].y + px[b].y) / 2}; };
  const PupilPair pupils{mid(36, 39), mid(42, 45), 1, 1};
  Faps f;
  Peps raw;
  const Landmarks68& c = n.landmarks_hf;
  auto conf = MeasureGaze(pupils, t, 1.0, c, c, n, HandTemplates(), PepMeasureOptions{}, &f, &raw);
  EXPECT_NEAR(conf[0], 0.7, 1e-9);
  EXPECT_NEAR(conf[1], 0.7, 1e-9);
  Landmarks68 closed = c;  // the right eye's upper lid down onto the lower (iBUG 37, 38 -> 41, 40)
  closed[37] = closed[41];
  closed[38] = closed[40];
  conf = MeasureGaze(pupils, t, 1.0, c, closed, n, HandTemplates(), PepMeasureOptions{}, &f, &raw);
  EXPECT_NEAR(conf[0], 0.0, 1e-9);
  EXPECT_NEAR(conf[1], 0.7, 1e-9);

  // Both pupils moved as an eyeball of the options' radius turned 12 degrees
  // to the subject's left (image right) and 8 down: FAPs 23-26 read those
  // angles in AU (1e-5 rad), the gaze PEPs those over their Fmax.
  const PepMeasureOptions o;
  const double eye_w = std::hypot(px[45].x - px[42].x, px[45].y - px[42].y);
  const double r = o.eyeball_radius_eye_widths * eye_w, yaw = 12 * 3.14159265358979323846 / 180,
               pitch = 8 * 3.14159265358979323846 / 180;
  PupilPair turned = pupils;
  for (Point2* q : {&turned.right, &turned.left}) {
    q->x += r * std::sin(yaw);
    q->y += r * std::sin(pitch);
  }
  MeasureGaze(turned, t, 1.0, c, c, n, HandTemplates(), o, &f, &raw);
  for (int fap : {23, 24}) EXPECT_NEAR(f[fap], yaw / n.fapu.au, 1e-3 * yaw / n.fapu.au) << fap;
  for (int fap : {25, 26}) EXPECT_NEAR(f[fap], pitch / n.fapu.au, 1e-3 * pitch / n.fapu.au) << fap;
  EXPECT_DOUBLE_EQ(raw[PepId::k2_2L], f[23] / HandTemplates().by_pep[Index(PepId::k2_2L)].fmax);
  EXPECT_DOUBLE_EQ(raw[PepId::k2_3R], f[26] / HandTemplates().by_pep[Index(PepId::k2_3R)].fmax);
  // The vertical scale (a nod's foreshortening undone) applies to the pupil
  // as to the eye it sits in: with both stretched by 1.3 the yaw is the
  // same and the pitch that of a vertical offset 1.3 times as large.
  Landmarks68 tall = c;
  for (Point2& p : tall) p.y *= 1.3;
  Faps g;
  Peps graw;
  MeasureGaze(turned, t, 1.3, tall, tall, n, HandTemplates(), o, &g, &graw);
  EXPECT_NEAR(g[23], f[23], 1e-3 * std::abs(f[23]));
  const double stretched = std::asin(1.3 * std::sin(pitch)) / n.fapu.au;
  EXPECT_NEAR(g[25], stretched, 1e-3 * stretched);
}

// Stage 6: a non-finite value is dropped (0, confidence 0, in raw too), a
// value past 1.5 clamped with half the confidence, and a head turned to the
// subject's left trusts the left side less.
TEST(PepMeasureStages, ObservationDropsNonFiniteAndHalvesExtremeValues) {
  const NeutralFace n = Neutral(FrontalNeutralPx());
  PepMeasureOptions o;
  o.neutral_noise_reference_sd = 0;  // the neutral is known
  Peps raw;
  raw[PepId::k3_1] = std::numeric_limits<double>::quiet_NaN();
  raw[PepId::k1_1L] = 1.7;
  raw[PepId::k1_1R] = 0.5;
  PepObservation ob = ObservationOf(&raw, {1, 1}, PepMeasureExtras{}, n, HandTemplates(), o);
  EXPECT_EQ(raw[PepId::k3_1], 0.0);
  EXPECT_EQ(ob.value[PepId::k3_1], 0.0);
  EXPECT_EQ(ob.confidence[PepId::k3_1], 0.0);
  EXPECT_EQ(ob.value[PepId::k1_1L], 1.0);
  EXPECT_DOUBLE_EQ(ob.confidence[PepId::k1_1L], 0.5 * ob.confidence[PepId::k1_1R]);
  EXPECT_DOUBLE_EQ(ob.confidence[PepId::k1_1R], 1.0);
  PepMeasureExtras turned;
  turned.pose = HeadPose{};
  turned.pose->yaw_rad = 0.35;
  raw = Peps{};
  ob = ObservationOf(&raw, {1, 1}, turned, n, HandTemplates(), o);
  EXPECT_LT(ob.confidence[PepId::k1_1L], ob.confidence[PepId::k1_1R]);
  // No pupil seen: the gaze PEPs unobserved, the others not.
  ob = ObservationOf(&raw, {0, 0}, PepMeasureExtras{}, n, HandTemplates(), o);
  for (PepId id : {PepId::k2_2L, PepId::k2_2R, PepId::k2_3L, PepId::k2_3R})
    EXPECT_EQ(ob.confidence[id], 0.0) << Info(id).code;
  EXPECT_GT(ob.confidence[PepId::k3_2], 0.0);
}

}  // namespace
}  // namespace padface::tracking::internal
