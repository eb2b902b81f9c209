// The lips' opening read from the image (tracking/lips_apart.h) and its use
// in MeasurePeps (PepMeasureOptions::lips_from_image, stage 1c):
//   - synthetic mouth crops: a closed mouth with its seam, an open one with
//     a dark cavity, an open one with teeth between two dark gaps;
//   - the profile rule: a run has to lie between lips (skin past an outer
//     lip landmark is not an opening);
//   - stage 1c alone (capped to the neutral's gap plus the image's opening,
//     by the closed confidence) and MeasurePeps with the option off and on;
//   - named JAFFE faces (data required): the closed AN / DI / SA mouths on
//     which dlib parts the inner lips measure closed and their 3.1 falls; the
//     wide open SU mouths measure open and keep their 3.1.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "padface/capture/frame_source.h"
#include "padface/core/model_files.h"
#include "padface/tracking/face_analyzer.h"
#include "padface/tracking/face_observation.h"
#include "padface/tracking/head_pose.h"
#include "padface/tracking/lips_apart.h"
#include "padface/tracking/pep_measure.h"
#include "pep_measure_stages.h"
#include "test_support.h"

namespace padface::tracking {
namespace {

// A 200 x 200 grey face: skin 160, eyes 60 px apart (centres at (70, 60)
// and (130, 60)), the mouth's outer lips at y = top (51 / 50 / 52) and
// y = bottom (57 / 58 / 56), x = 85 / 100 / 115. `rows(y)` paints the
// mouth's rows between them.
struct SyntheticMouth {
  cv::Mat gray;
  Landmarks68 l;
};

template <typename RowGrey>
SyntheticMouth MakeMouth(int top, int bottom, RowGrey rows) {
  SyntheticMouth m;
  m.gray = cv::Mat(200, 200, CV_8UC1, cv::Scalar(160));
  for (int y = top - 3; y <= bottom + 3; ++y) {
    for (int x = 70; x <= 130; ++x) m.gray.at<uchar>(y, x) = static_cast<uchar>(rows(y));
  }
  for (auto& p : m.l) p = {100, 100};
  m.l[36] = {55, 60}; m.l[39] = {85, 60};   // right eye corners
  m.l[42] = {115, 60}; m.l[45] = {145, 60}; // left eye corners
  m.l[50] = {85, double(top)}; m.l[51] = {100, double(top)}; m.l[52] = {115, double(top)};
  m.l[58] = {85, double(bottom)}; m.l[57] = {100, double(bottom)};
  m.l[56] = {115, double(bottom)};
  return m;
}

// Lips 80 (upper) and 95 (lower) from y = 130 to y = 150; outside them skin.
int Lips(int y, int top, int bottom) { return y < top || y > bottom ? 160 : y < 140 ? 80 : 95; }

TEST(LipsApart, ClosedMouthShowsOnlyItsSeam) {
  // A two-pixel dark seam where the lips meet.
  const auto m = MakeMouth(130, 150, [](int y) { return y == 139 || y == 140 ? 30 : Lips(y, 130, 150); });
  const auto a = MeasureLipsApart(m.gray, m.l);
  ASSERT_TRUE(a.has_value());
  std::printf("closed: apart %.3f (centre %.3f) closed confidence %.2f\n", a->apart_hf, a->centre,
              a->closed_confidence);
  EXPECT_NEAR(a->apart_hf, 2.0 / 60.0, 0.5 / 60.0);  // the seam, 2 px of 60
  EXPECT_DOUBLE_EQ(a->closed_confidence, 1.0);
}

TEST(LipsApart, OpenMouthWithADarkCavity) {
  // Lips 4 px each, a 12 px cavity (grey 10) between them.
  const auto m = MakeMouth(130, 150, [](int y) {
    if (y < 130 || y > 150) return 160;
    return y >= 134 && y <= 145 ? 10 : 85;
  });
  const auto a = MeasureLipsApart(m.gray, m.l);
  ASSERT_TRUE(a.has_value());
  std::printf("cavity: apart %.3f closed confidence %.2f\n", a->apart_hf, a->closed_confidence);
  EXPECT_NEAR(a->apart_hf, 12.0 / 60.0, 1.0 / 60.0);
  EXPECT_DOUBLE_EQ(a->closed_confidence, 0.0);
}

TEST(LipsApart, OpenMouthWithTeeth) {
  // Upper lip, a dark gap, 6 px of bright teeth (220), a dark gap, lower lip:
  // the teeth are not lip, so the whole 10 px between the lips is open.
  const auto m = MakeMouth(130, 150, [](int y) {
    if (y < 130 || y > 150) return 160;
    if (y < 136 || y > 145) return 90;
    if (y == 136 || y == 137 || y == 144 || y == 145) return 15;
    return 220;
  });
  const auto a = MeasureLipsApart(m.gray, m.l);
  ASSERT_TRUE(a.has_value());
  std::printf("teeth: apart %.3f closed confidence %.2f\n", a->apart_hf, a->closed_confidence);
  EXPECT_NEAR(a->apart_hf, 10.0 / 60.0, 1.0 / 60.0);
  EXPECT_DOUBLE_EQ(a->closed_confidence, 0.0);
  // Teeth alone (no dark gap), 8 px: still open.
  const auto t = MakeMouth(130, 150, [](int y) {
    if (y < 130 || y > 150) return 160;
    return y >= 137 && y <= 144 ? 220 : 90;
  });
  const auto b = MeasureLipsApart(t.gray, t.l);
  ASSERT_TRUE(b.has_value());
  EXPECT_NEAR(b->apart_hf, 8.0 / 60.0, 1.0 / 60.0);
  EXPECT_LT(b->closed_confidence, 0.5);
}

TEST(LipsApart, TeethBrighterThanTheSkinAreOpenAGlossyLipIsNot) {
  // Pale lips (130): teeth at 185 are only 1.4x the lips but brighter than
  // the skin above the lip (160); a glossy lower lip at 150 is neither.
  const auto teeth = MakeMouth(130, 150, [](int y) {
    if (y < 130 || y > 150) return 160;
    return y >= 136 && y <= 143 ? 185 : 130;
  });
  const auto a = MeasureLipsApart(teeth.gray, teeth.l);
  ASSERT_TRUE(a.has_value());
  EXPECT_NEAR(a->apart_hf, 8.0 / 60.0, 1.0 / 60.0);
  EXPECT_DOUBLE_EQ(a->closed_confidence, 0.0);
  const auto glossy = MakeMouth(130, 150, [](int y) {
    if (y < 130 || y > 150) return 160;
    if (y == 139) return 40;  // the seam
    return y > 141 && y < 148 ? 150 : 130;
  });
  const auto g = MeasureLipsApart(glossy.gray, glossy.l);
  ASSERT_TRUE(g.has_value());
  std::printf("pale teeth: apart %.3f; glossy lower lip: apart %.3f closed %.2f\n", a->apart_hf,
              g->apart_hf, g->closed_confidence);
  EXPECT_NEAR(g->apart_hf, 1.0 / 60.0, 0.5 / 60.0);
  EXPECT_DOUBLE_EQ(g->closed_confidence, 1.0);
}

TEST(LipsApart, OnlyRunsBetweenLipsCount) {
  const LipsApartOptions o;
  // Skin past the outer lip landmarks at both ends (bright), a 1-sample seam.
  EXPECT_EQ(LongestNotLipRun({200, 80, 80, 80, 80, 20, 80, 80, 80, 80, 200}, o), 1);
  // A cavity with one lip-like sample inside (a reflection) is bridged.
  EXPECT_EQ(LongestNotLipRun({80, 80, 10, 10, 80, 10, 10, 80, 80, 80}, o), 5);
  // Two lip-like samples end the run.
  EXPECT_EQ(LongestNotLipRun({80, 80, 10, 10, 80, 80, 10, 80, 80, 80}, o), 2);
  EXPECT_EQ(LongestNotLipRun({}, o), 0);
  // Skin given: brighter than 1.1 x the skin is teeth, whatever the lips.
  EXPECT_EQ(LongestNotLipRun({100, 100, 100, 150, 150, 100, 100, 100}, o, 130.0), 2);
  EXPECT_EQ(LongestNotLipRun({100, 100, 100, 150, 150, 100, 100, 100}, o), 0);
  // Out of the image or degenerate: no estimate.
  auto m = MakeMouth(130, 150, [](int y) { return Lips(y, 130, 150); });
  m.l[57] = {100, 260};
  EXPECT_FALSE(MeasureLipsApart(m.gray, m.l).has_value());
  m.l[57] = {100, 150};
  EXPECT_FALSE(MeasureLipsApart(cv::Mat(), m.l).has_value());
}

Landmarks68 FrontalNeutralPx() {
  HeadPose p;
  p.translation_mm = {0, 0, 600};
  return ProjectHeadTemplate(p, 640, 480);
}

TEST(LipsApart, StageCapsTheInnerLipGapByTheClosedConfidence) {
  const Landmarks68 px = FrontalNeutralPx();
  auto neutral = NeutralFaceFromPixels(px);
  ASSERT_TRUE(neutral.ok());
  Landmarks68 c = neutral->landmarks_hf;
  const double n_gap = c[62].y - c[66].y;
  for (int i : {65, 66, 67}) c[i].y -= 0.15;  // dlib's lower inner lip, low
  LipsApart closed;
  closed.apart_hf = 0.02;
  closed.closed_confidence = 1.0;
  Landmarks68 capped = c;
  const double raised = internal::CapInnerLipGap(closed, *neutral, &capped);
  EXPECT_NEAR(capped[62].y - capped[66].y, std::max(0.0, n_gap) + 0.02, 1e-12);
  EXPECT_NEAR(raised, (c[62].y - c[66].y) - (std::max(0.0, n_gap) + 0.02), 1e-12);
  for (int i = 0; i < kLandmarkCount; ++i) {
    if (i == 65 || i == 66 || i == 67) continue;
    EXPECT_EQ(capped[i].x, c[i].x);
    EXPECT_EQ(capped[i].y, c[i].y);
  }
  // Half sure: half the excess; unsure: the landmarks stand.
  LipsApart half = closed;
  half.closed_confidence = 0.5;
  Landmarks68 h = c;
  internal::CapInnerLipGap(half, *neutral, &h);
  EXPECT_NEAR(h[66].y, 0.5 * (c[66].y + capped[66].y), 1e-12);
  LipsApart open = closed;
  open.closed_confidence = 0.0;
  Landmarks68 o = c;
  EXPECT_EQ(internal::CapInnerLipGap(open, *neutral, &o), 0.0);
  EXPECT_EQ(o[66].y, c[66].y);
  // A gap already under the cap is not widened.
  Landmarks68 small = neutral->landmarks_hf;
  internal::CapInnerLipGap(closed, *neutral, &small);
  EXPECT_EQ(small[66].y, neutral->landmarks_hf[66].y);
}

TEST(LipsApart, MeasurePepsUsesItOnlyWhenAsked) {
  const Landmarks68 px = FrontalNeutralPx();
  auto neutral = NeutralFaceFromPixels(px);
  ASSERT_TRUE(neutral.ok());
  Landmarks68 cur = px;
  const double eye = std::hypot(px[45].x - px[36].x, px[45].y - px[36].y);
  for (int i : {65, 66, 67}) cur[i].y += 0.08 * eye;  // inner lips apart in the landmarks
  PepMeasureExtras extras;
  extras.lips_apart = LipsApart{0.02, 0.02, 0.02, 0.02, 1.0};
  PepMeasureOptions off;
  PepMeasureOptions on;
  on.lips_from_image = true;
  const PepMeasurement a = MeasurePeps(cur, *neutral, test::HandTemplates(), extras, off);
  const PepMeasurement plain = MeasurePeps(cur, *neutral, test::HandTemplates(), {}, off);
  const PepMeasurement b = MeasurePeps(cur, *neutral, test::HandTemplates(), extras, on);
  std::printf("3.1: landmarks %.3f, capped %.3f\n", a.raw[PepId::k3_1], b.raw[PepId::k3_1]);
  EXPECT_EQ(a.raw[PepId::k3_1], plain.raw[PepId::k3_1]);  // off: ignored
  EXPECT_EQ(a.inner_lip_raised, 0.0);
  EXPECT_GT(a.raw[PepId::k3_1], 0.2);
  EXPECT_LT(b.raw[PepId::k3_1], 0.5 * a.raw[PepId::k3_1]);
  EXPECT_GT(b.inner_lip_raised, 0.0);
  // On, but no image evidence (the avatar checks): the landmarks alone.
  const PepMeasurement c = MeasurePeps(cur, *neutral, test::HandTemplates(), {}, on);
  EXPECT_EQ(c.raw[PepId::k3_1], a.raw[PepId::k3_1]);
}

// Named JAFFE faces, each against the subject's NE1 image with the shipped
// templates: the closed mouths of session 16's table (README, Expressive
// avatar, "Thirteenth round of the raw path") and wide open SU mouths.
struct JaffeFace {
  std::string image;
  std::string neutral;
};

TEST(LipsApartData, JaffeClosedMouthsMeasureClosedAndOpenOnesOpen) {
  PADFACE_REQUIRE_DATA_PATH(dir, "jaffe/images");
  auto templates = LoadPepFapTemplates(test::SourceRoot() + "/models/pep_fap.json");
  ASSERT_TRUE(templates.ok()) << templates.error().message;
  AnalyzerOptions ao;
  ao.filter = false;
  ao.measure.lips_from_image = true;  // so the observation measures the lips (observation())
  auto tracker = FaceTracker::Create(ao.tracker);
  ASSERT_TRUE(tracker.ok()) << tracker.error().message;
  const auto observe = [&](const std::string& name) {
    auto image = capture::ReadImageBgr(dir + "/" + name);
    EXPECT_TRUE(image.ok()) << name;
    return image.ok() ? ObserveStill(*tracker, *image, ao.observation()) : FaceObservation{};
  };
  const auto measure = [&](const FaceObservation& seen, const FaceObservation& ne, bool on) {
    auto neutral = MakeNeutralFace({ne.landmarks_hf});
    EXPECT_TRUE(neutral.ok());
    PepMeasureExtras extras;
    extras.lips_apart = seen.lips_apart;
    PepMeasureOptions o;
    o.lips_from_image = on;
    return MeasurePeps(*seen.track.landmarks_px, *neutral, *templates, extras, o).raw[PepId::k3_1];
  };
  const std::vector<JaffeFace> closed = {
      {"MK.AN1.125.tiff", "MK.NE1.113.tiff"}, {"NA.AN1.211.tiff", "NA.NE1.199.tiff"},
      {"YM.AN1.61.tiff", "YM.NE1.49.tiff"},   {"KL.DI1.170.tiff", "KL.NE1.155.tiff"},
      {"MK.DI1.128.tiff", "MK.NE1.113.tiff"}, {"NA.DI1.214.tiff", "NA.NE1.199.tiff"},
      {"YM.DI1.64.tiff", "YM.NE1.49.tiff"},   {"MK.SA1.119.tiff", "MK.NE1.113.tiff"},
      {"NA.SA1.205.tiff", "NA.NE1.199.tiff"}};
  const std::vector<JaffeFace> open = {
      {"KL.SU1.164.tiff", "KL.NE1.155.tiff"}, {"KM.SU1.14.tiff", "KM.NE1.1.tiff"},
      {"MK.SU1.122.tiff", "MK.NE1.113.tiff"}, {"YM.SU1.58.tiff", "YM.NE1.49.tiff"},
      {"NM.SU1.101.tiff", "NM.NE1.92.tiff"},  {"KL.SU2.165.tiff", "KL.NE1.155.tiff"},
      {"YM.SU3.60.tiff", "YM.NE1.49.tiff"}};
  double before = 0, after = 0;
  for (const JaffeFace& f : closed) {
    const FaceObservation seen = observe(f.image), ne = observe(f.neutral);
    ASSERT_TRUE(seen.has_face() && ne.has_face()) << f.image;
    ASSERT_TRUE(seen.lips_apart.has_value()) << f.image;
    const double off = measure(seen, ne, false), on = measure(seen, ne, true);
    std::printf("closed %-16s apart %.3f closed %.2f  3.1 %+.2f -> %+.2f\n", f.image.c_str(),
                seen.lips_apart->apart_hf, seen.lips_apart->closed_confidence, off, on);
    EXPECT_GE(seen.lips_apart->closed_confidence, 0.9) << f.image;
    EXPECT_LE(on, off) << f.image;
    before += off / closed.size();
    after += on / closed.size();
  }
  std::printf("closed mouths: mean 3.1 %+.2f -> %+.2f\n", before, after);
  EXPECT_LT(after, before - 0.05);
  for (const JaffeFace& f : open) {
    const FaceObservation seen = observe(f.image), ne = observe(f.neutral);
    ASSERT_TRUE(seen.has_face() && ne.has_face()) << f.image;
    ASSERT_TRUE(seen.lips_apart.has_value()) << f.image;
    const double off = measure(seen, ne, false), on = measure(seen, ne, true);
    std::printf("open   %-16s apart %.3f closed %.2f  3.1 %+.2f -> %+.2f\n", f.image.c_str(),
                seen.lips_apart->apart_hf, seen.lips_apart->closed_confidence, off, on);
    EXPECT_EQ(seen.lips_apart->closed_confidence, 0.0) << f.image;
    EXPECT_GE(seen.lips_apart->apart_hf, 0.12) << f.image;
    EXPECT_EQ(on, off) << f.image;
  }
}

}  // namespace
}  // namespace padface::tracking
