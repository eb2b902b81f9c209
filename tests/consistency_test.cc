// Consistency of the avatar and the tracker: PEPs drawn on the avatar
// (PEP -> FAP -> mesh -> 68 projected landmarks) are read back by the
// tracker's PEP measurement (landmarks -> FDPs -> FAPs -> PEPs), for the
// PEPs that 2D points observe. This is what makes "the PEPs we measure" and
// "the PEPs we draw" the same quantities.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "padface/core/model_files.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/forward.h"
#include "padface/tracking/pep_measure.h"
#include "test_avatar.h"

namespace padface {
using synth::Avatar;
using synth::Camera;
using synth::CameraOptions;
using synth::PadToPeps;
using synth::PepsToFaps;
using synth::ProjectLandmarks;
using tracking::MeasurePeps;
using tracking::NeutralFaceFromPixels;
using tracking::PepMeasurement;
namespace {

using test::TheAvatar;

// Per PEP, the largest error |measured - drawn| allowed for a single PEP
// drawn at |value| <= 0.6 on the frontal avatar (measured: worst 0.014, for
// 3.2; mean 0.003). The measurement is exact for landmarks moved by the
// templates themselves; the avatar differs by perspective and by the lip and
// lid contact that moves points the templates do not.
constexpr double kSinglePepTolerance = 0.03;
constexpr double kMeanTolerance = 0.01;

TEST(AvatarTrackerConsistency, DrawnPepsAreReadBack) {
  const Avatar& avatar = TheAvatar();
  const Camera camera{CameraOptions{}};
  const PepFapTemplates& templates = DefaultPepFapTemplates();
  const Landmarks68 neutral_px = ProjectLandmarks(avatar, Faps{}, camera);
  auto neutral = NeutralFaceFromPixels(neutral_px);
  ASSERT_TRUE(neutral.ok()) << neutral.error().message;
  const PepId observed[] = {PepId::k1_1L, PepId::k1_1R, PepId::k1_2L, PepId::k1_2R, PepId::k1_3L,
                            PepId::k1_3R, PepId::k2_1L, PepId::k2_1R, PepId::k3_1,  PepId::k3_2,
                            PepId::k3_4,  PepId::k4_1,  PepId::k4_2};
  double sum = 0;
  int n = 0;
  for (PepId id : observed) {
    double worst = 0;
    for (double v : {-0.6, -0.3, 0.3, 0.6}) {
      if (id == PepId::k3_1 && v < 0) continue;  // lips already touch: "closing" presses them
      if (id == PepId::k4_1 && v < 0) continue;  // F3 is unidirectional: the jaw cannot rise
      Peps drawn;
      drawn[id] = v;
      const Landmarks68 px = ProjectLandmarks(avatar, PepsToFaps(templates, drawn), camera);
      const PepMeasurement m = MeasurePeps(px, *neutral, templates);
      const double err = std::abs(m.raw[id] - v);
      worst = std::max(worst, err);
      sum += err;
      ++n;
      EXPECT_LT(err, kSinglePepTolerance) << Info(id).code << " drawn " << v << " read " << m.raw[id];
      EXPECT_EQ(std::signbit(m.raw[id]), std::signbit(v)) << Info(id).code << " drawn " << v;
    }
    std::printf("  PEP %-4s worst |read - drawn| %.3f\n", std::string(Info(id).code).c_str(), worst);
  }
  std::printf("mean |read - drawn| over %d single-PEP renders: %.3f\n", n, sum / n);
  EXPECT_LT(sum / n, kMeanTolerance);
}

// The avatar's own path (issue 14, twelfth round): AvatarFaps with the
// template file's resting face and expressiveness profile, secondaries off,
// read against the resting face, gives each PEP times the gain the profile
// gives it (ExpressionGain::Of): the FAP -> mesh scale holds through the
// rest and the gain, so the closed loop's PEP-by-PEP table
// (scripts/loop-peps.sh, its "prim" column) can blame what differs on the
// secondaries or the tracker, not on the mesh. Drawn at |gain x PEP| = 0.3
// and 0.6 (the profile's 1.3 has gain 5.2, its 3.1 1.12). One known
// exception, measured here rather than hidden: the eyelids (2.1). The
// avatar moves its lids in the FAPU of the MPEG-4 neutral (IRISD0 = the
// iris diameter: lids tangent to the iris), the tracker measures them in
// the IRISD of the neutral it is given, here the resting face, whose upper
// lids cover the top of the iris; so 2.1 reads larger than drawn by exactly
// IRISD0 / IRISD(rest) (1.27 with the shipped rest), which the test computes
// from the two faces' landmarks and expects.
constexpr double kLidScaleTolerance = 0.03;
TEST(AvatarTrackerConsistency, TheAvatarsGainScalesTheReadPeps) {
  const Avatar& avatar = TheAvatar();
  const Camera camera{CameraOptions{}};
  const PepFapTemplates& templates = DefaultPepFapTemplates();
  const synth::ExpressionGain gain = synth::GainOf(templates);
  const Faps rest = synth::AvatarFaps(templates, Peps{}, gain, false);
  auto neutral = NeutralFaceFromPixels(ProjectLandmarks(avatar, rest, camera));
  ASSERT_TRUE(neutral.ok()) << neutral.error().message;
  auto mpeg4 = NeutralFaceFromPixels(ProjectLandmarks(avatar, Faps{}, camera));
  ASSERT_TRUE(mpeg4.ok()) << mpeg4.error().message;
  const double lid_scale = mpeg4->fapu.irisd / neutral->fapu.irisd;
  std::printf("IRISD of the MPEG-4 neutral / of the resting face: %.3f\n", lid_scale);
  EXPECT_GT(lid_scale, 1.0) << "the resting upper lids cover the iris top, so the rest face's IRISD is smaller";
  const PepId observed[] = {PepId::k1_1L, PepId::k1_1R, PepId::k1_2L, PepId::k1_2R, PepId::k1_3L,
                            PepId::k1_3R, PepId::k2_1L, PepId::k2_1R, PepId::k3_1,  PepId::k3_2,
                            PepId::k3_4,  PepId::k4_1,  PepId::k4_2};
  double worst_all = 0;
  for (PepId id : observed) {
    const double g = gain.Of(id);
    ASSERT_GT(g, 0.0) << Info(id).code;
    EXPECT_NE(g, 1.0) << Info(id).code << ": the profile should scale it (the test would not see the gain)";
    double worst = 0;
    for (double target : {-0.6, -0.3, 0.3, 0.6}) {
      if (id == PepId::k3_1 && target < 0) continue;  // lips already touch
      if (id == PepId::k4_1 && target < 0) continue;  // F3 is unidirectional
      Peps drawn;
      drawn[id] = target / g;
      const Landmarks68 px = ProjectLandmarks(avatar, synth::AvatarFaps(templates, drawn, gain, false), camera);
      const PepMeasurement m = MeasurePeps(px, *neutral, templates);
      const bool lid = id == PepId::k2_1L || id == PepId::k2_1R;
      const double expected = lid ? target * lid_scale : target;
      const double err = std::abs(m.raw[id] - expected);
      worst = std::max(worst, err);
      EXPECT_LT(err, lid ? kLidScaleTolerance : kSinglePepTolerance)
          << Info(id).code << " PEP " << drawn[id] << " x gain " << g << " = " << target << ", read "
          << m.raw[id] << " (expected " << expected << ")";
    }
    worst_all = std::max(worst_all, worst);
    std::printf("  PEP %-4s gain %.2f worst |read - expected| %.3f\n", std::string(Info(id).code).c_str(), g,
                worst);
  }
  std::printf("worst over the avatar's gain path: %.3f\n", worst_all);
}

TEST(AvatarTrackerConsistency, ForwardPathExpressionsAreReadBack) {
  const Avatar& avatar = TheAvatar();
  const Camera camera{CameraOptions{}};
  const Landmarks68 neutral_px = ProjectLandmarks(avatar, Faps{}, camera);
  auto neutral = NeutralFaceFromPixels(neutral_px);
  ASSERT_TRUE(neutral.ok());
  for (const Pad pad : {Pad{0.55, 0.24, 0.28}, Pad{-0.40, 0.22, 0.12}, Pad{0.34, 0.34, 0.04}}) {
    Peps drawn = PadToPeps(DefaultPadPepModel(), pad);
    // Unobservable in 2D landmarks: gaze (no pupils here) and the lip pout.
    for (PepId id : {PepId::k2_2L, PepId::k2_2R, PepId::k2_3L, PepId::k2_3R, PepId::k3_3}) drawn[id] = 0;
    const Landmarks68 px = ProjectLandmarks(avatar, PepsToFaps(DefaultPepFapTemplates(), drawn), camera);
    const PepMeasurement m = MeasurePeps(px, *neutral, DefaultPepFapTemplates());
    double worst = 0;
    for (PepId id : PaperPeps()) worst = std::max(worst, std::abs(m.raw[id] - drawn[id]));
    std::printf("PAD %s: worst |read - drawn| over the paper's 12 PEPs %.3f\n", FormatPad(pad).c_str(), worst);
    EXPECT_LT(worst, kSinglePepTolerance) << FormatPad(pad);  // measured <= 0.016
  }
}

}  // namespace
}  // namespace padface
