// The faithful raw path (runtime/faithful_retarget.h): the avatar redraws
// the landmark displacements of a face from its own neutral, FAPU for FAPU,
// and takes from the PEPs only what 2D landmarks cannot see.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "padface/core/model_files.h"
#include "padface/runtime/faithful_retarget.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/forward.h"
#include "padface/tracking/pep_measure.h"
#include "test_avatar.h"

namespace padface::runtime {
using synth::Avatar;
using synth::AvatarFaps;
using synth::AvatarFapsOfMeasured;
using synth::Camera;
using synth::CameraOptions;
using synth::PadToPeps;
using synth::ProjectLandmarks;
namespace {

using test::TheAvatar;

const FaithfulRetargeter& TheRetargeter() {
  static const FaithfulRetargeter r = [] {
    auto x = FaithfulRetargeter::Create(TheAvatar(), DefaultPepFapTemplates());
    PADFACE_CHECK(x.ok(), "retargeter");
    return std::move(*x);
  }();
  return r;
}

Faps Rest() {
  Faps rest;
  for (const FapValue& v : DefaultPepFapTemplates().avatar.rest) rest[v.fap] += v.value;
  return rest;
}

// Landmarks of the avatar for `faps`, frontal 640x480 (pixels).
Landmarks68 Points(const Faps& faps) {
  return ProjectLandmarks(TheAvatar(), faps, Camera(CameraOptions{}));
}

// The retargeter as render --peps-of runs it (the Jacobian taken again at
// the solution twice).
const FaithfulRetargeter& TheRelinearizedRetargeter() {
  static const FaithfulRetargeter r = [] {
    FaithfulRetargetOptions o;
    o.relinearize = 2;
    auto x = FaithfulRetargeter::Create(TheAvatar(), DefaultPepFapTemplates(), o);
    PADFACE_CHECK(x.ok(), "retargeter");
    return std::move(*x);
  }();
  return r;
}

TEST(FaithfulRetarget, AFaceTheAvatarDrewIsRedrawnLandmarkForLandmark) {
  // The seven category faces of the PAD path, read as a face is read; the
  // faithful path must put the landmarks back where they were. With the
  // resting face's Jacobian alone (relinearize 0) the open mouths of
  // happy, fearful and surprised came back 6-10 px off (the lips' contact:
  // surprise's upper lip was solved 330 MNS down), so this is the
  // relinearized solve.
  const FaithfulRetargeter& rt = TheRelinearizedRetargeter();
  // The JAFFE category PADs (DESIGN.md, paper Table 6).
  for (const Pad pad : {Pad{0.03, -0.04, -0.07}, Pad{0.63, 0.40, 0.29}, Pad{-0.28, -0.12, -0.37},
                        Pad{-0.59, 0.08, 0.47}, Pad{-0.59, -0.01, 0.40}, Pad{-0.08, 0.18, -0.39},
                        Pad{0.41, 0.55, 0.19}}) {
    const Faps drawn = AvatarFaps(DefaultPepFapTemplates(), PadToPeps(DefaultPadPepModel(), pad));
    const Faps observed = rt.Read(drawn);
    const FaithfulFaps f = rt.Retarget(observed, Peps{});
    const Landmarks68 a = Points(drawn), b = Points(f.faps);
    const Landmarks68 r = Points(Rest());
    double worst = 0, moved = 0;
    // Brows, eyes and mouth; not the nose (27-35): the nose wrinkler
    // F61-F64 of the angry and disgusted faces is no observed FAP, it comes
    // from the measured PEPs (none here).
    for (int i = 17; i < kLandmarkCount; ++i) {
      if (i >= 27 && i <= 35) continue;
      worst = std::max(worst, std::hypot(a[i].x - b[i].x, a[i].y - b[i].y));
      moved = std::max(moved, std::hypot(a[i].x - r[i].x, a[i].y - r[i].y));
    }
    std::printf("PAD %s: landmarks moved up to %.2f px, redrawn within %.2f px; misfit %.4f of %.4f\n",
                FormatPad(pad).c_str(), moved, worst, f.residual_hf, f.target_hf);
    EXPECT_LT(f.residual_hf, 0.15 * f.target_hf + 1e-4) << FormatPad(pad);
    EXPECT_LT(worst, std::max(0.6, 0.2 * moved)) << FormatPad(pad);
  }
}

TEST(FaithfulRetarget, OneLipCornerRaisedStaysOnItsSide) {
  // A one-sided smile (left corner up, inner and outer), which the
  // symmetric 3.2 template cannot draw: the avatar's left corner goes up,
  // the right one stays.
  const FaithfulRetargeter& rt = TheRetargeter();
  Faps observed;
  observed[12] = 250;  // raise_l_cornerlip, MNS
  observed[59] = 250;  // raise_l_cornerlip_o
  const FaithfulFaps f = rt.Retarget(observed, Peps{});
  const Landmarks68 r = Points(Rest()), b = Points(f.faps);
  const double left_up = r[54].y - b[54].y, right_up = r[48].y - b[48].y;  // image y down
  std::printf("left corner up %.2f px, right corner up %.2f px\n", left_up, right_up);
  EXPECT_GT(left_up, 1.0);
  EXPECT_LT(std::abs(right_up), 0.2 * left_up);
}

TEST(FaithfulRetarget, TheGainScalesTheDisplacement) {
  Faps observed;
  observed[5] = -250;   // lower lip down (MNS)
  observed[19] = 150;   // left upper lid down (IRISD)
  observed[33] = 120;   // left brow middle up (ENS)
  const FaithfulFaps one = TheRetargeter().Retarget(observed, Peps{});
  FaithfulRetargetOptions o;
  o.gain = 2.0;
  auto twice = FaithfulRetargeter::Create(TheAvatar(), DefaultPepFapTemplates(), o);
  ASSERT_TRUE(twice.ok()) << twice.error().message;
  const FaithfulFaps two = twice->Retarget(observed, Peps{});
  const Landmarks68 r = Points(Rest()), a = Points(one.faps), b = Points(two.faps);
  for (int i : {57, 43, 24}) {  // lower lip, left upper lid, left brow middle (image)
    const double d1 = a[i].y - r[i].y, d2 = b[i].y - r[i].y;
    std::printf("landmark %d: %.2f px at gain 1, %.2f px at gain 2\n", i, d1, d2);
    EXPECT_GT(std::abs(d1), 0.5) << i;
    EXPECT_NEAR(d2 / d1, 2.0, 0.3) << i;
  }
}

TEST(FaithfulRetarget, WhatLandmarksCannotSeeComesFromTheMeasuredPeps) {
  Peps peps;
  peps[PepId::k3_2] = 0.6;    // smile: the cheek raise F41/F42 is a secondary
  peps[PepId::k3_3] = 0.4;    // pout: F16/F17, depth
  peps[PepId::k2_2L] = 0.3;   // gaze
  const FaithfulFaps f = TheRetargeter().Retarget(Faps{}, peps);
  const Faps pep_path = AvatarFapsOfMeasured(DefaultPepFapTemplates(), peps);
  for (int n : {16, 17, 23, 41, 42}) {
    EXPECT_NE(pep_path[n], 0.0) << "F" << n;
    EXPECT_DOUBLE_EQ(f.faps[n], pep_path[n]) << "F" << n;
  }
  // ... and at the observed FAPs the landmarks stay at rest: no corner lift
  // where the face showed none.
  const Landmarks68 r = Points(Rest()), b = Points(f.faps);
  EXPECT_LT(std::abs(b[54].y - r[54].y), 0.5);
  EXPECT_LT(std::abs(b[48].y - r[48].y), 0.5);
}

TEST(FaithfulRetarget, TheJawNeverRises) {
  Faps observed;
  observed[3] = -300;  // the chin above its neutral (a press or a detector slip)
  const FaithfulFaps f = TheRetargeter().Retarget(observed, Peps{});
  EXPECT_GE(f.faps[3], 0.0);
}

TEST(FaithfulRetarget, BadOptionsAreRefusedByName) {
  FaithfulRetargetOptions o;
  o.gain = 0;
  auto r = FaithfulRetargeter::Create(TheAvatar(), DefaultPepFapTemplates(), o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "faithful raw path: gain must be in (0, 4], got 0.000000");
  o = {};
  o.iterations = -1;
  r = FaithfulRetargeter::Create(TheAvatar(), DefaultPepFapTemplates(), o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("iterations"), std::string::npos) << r.error().message;
  o = {};
  o.relinearize = 11;
  r = FaithfulRetargeter::Create(TheAvatar(), DefaultPepFapTemplates(), o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("relinearize"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace padface::runtime
