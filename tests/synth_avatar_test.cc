// Geometry tests of the avatar (no GL): neutral, exact FAP motion at the
// FDPs, mirror symmetry, lips and lids never passing through each other,
// finite at the range limits, landmark projection.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "padface/core/model_files.h"
#include "padface/core/peps.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/forward.h"
#include "test_avatar.h"

namespace padface {
using synth::Avatar;
using synth::AvatarFrame;
using synth::AvatarOptions;
using synth::Camera;
using synth::CameraOptions;
using synth::MeshPart;
using synth::PartId;
using synth::PepsToFaps;
using synth::ProjectLandmarks;
using synth::kPartCount;
namespace {

using test::TheAvatar;

using Eigen::Vector3f;

// Tolerances (mm unless stated).
constexpr float kExactMm = 2e-3f;        // "exactly": float rounding of ~100 mm coordinates
constexpr float kSymmetryMm = 2e-3f;     // mirrored FAPs give mirrored meshes
constexpr double kProjectionRel = 0.02;  // projected gap vs pinhole prediction

Vector3f DirOf(const FapInfo& f) {
  return Vector3f(f.direction[0], f.direction[1], f.direction[2]);
}

AvatarFrame DeformWith(const Faps& faps) {
  const Avatar& a = TheAvatar();
  AvatarFrame f = a.NeutralFrame();
  a.Deform(faps, &f);
  return f;
}

TEST(AvatarMesh, FapuMeasuredFromNeutralFdpsArePlausible) {
  const Fapu& u = TheAvatar().fapu();
  EXPECT_NEAR(u.es * 1024, 64.0, 0.5);  // pupils 64 mm apart by design
  EXPECT_NEAR(u.mw * 1024, 52.0, 2.5);
  EXPECT_GT(u.irisd * 1024, 9.0);
  EXPECT_LT(u.irisd * 1024, 15.0);
  EXPECT_GT(u.ens * 1024, 35.0);
  EXPECT_LT(u.ens * 1024, 55.0);
  EXPECT_GT(u.mns * 1024, 12.0);
  EXPECT_LT(u.mns * 1024, 24.0);
  EXPECT_DOUBLE_EQ(u.au, 1e-5);
}

TEST(AvatarMesh, EveryFdpDrivenByATemplateFapIsAVertex) {
  const Avatar& a = TheAvatar();
  for (const PepInfo& p : PepTable()) {
    for (int fap : p.group) {
      if (fap == 0) continue;
      const std::string fdp(FapTable(fap).fdp);
      EXPECT_TRUE(a.FdpPosition(a.NeutralFrame(), fdp).has_value()) << "FDP " << fdp;
    }
  }
  for (const char* n : {"2.1", "2.10", "3.7", "3.8", "3.11", "3.12", "5.1", "5.2", "5.3", "5.4",
                        "9.1", "9.2", "9.3", "9.15", "8.3", "8.4"})
    EXPECT_TRUE(a.FdpVertex(n).has_value()) << n;
}

TEST(AvatarMesh, NeutralIsSymmetricAndLipsTouch) {
  const Avatar& a = TheAvatar();
  const MeshPart& head = a.part(PartId::kHead);
  float worst = 0.f;
  for (size_t v = 0; v < head.positions.size(); ++v) {
    const Vector3f p = head.positions[v];
    const Vector3f q = head.positions[a.MirrorVertex(static_cast<int>(v))];
    worst = std::max(worst, (Vector3f(-p.x(), p.y(), p.z()) - q).norm());
  }
  EXPECT_LT(worst, kSymmetryMm);
  // Closed mouth: 2.2 and 2.3 coincide; open eyes: 3.1 above 3.3.
  const AvatarFrame f = a.NeutralFrame();
  EXPECT_NEAR((*a.FdpPosition(f, "2.2") - *a.FdpPosition(f, "2.3")).norm(), 0.f, 1e-4f);
  EXPECT_GT(a.FdpPosition(f, "3.1")->y(), a.FdpPosition(f, "3.3")->y() + 8.f);
}

TEST(AvatarDeform, ZeroFapsGiveTheNeutralMesh) {
  const Avatar& a = TheAvatar();
  const AvatarFrame f = DeformWith(Faps{});
  const MeshPart& head = a.part(PartId::kHead);
  ASSERT_EQ(f.head_positions.size(), head.positions.size());
  for (size_t v = 0; v < head.positions.size(); ++v) {
    ASSERT_EQ(f.head_positions[v], head.positions[v]) << "vertex " << v;
    ASSERT_NEAR((f.head_normals[v] - head.normals[v]).norm(), 0.f, 1e-5f) << "vertex " << v;
  }
  const AvatarFrame n = a.NeutralFrame();
  for (int k = 0; k < kPartCount; ++k)
    EXPECT_TRUE(f.part_transforms[k].matrix().isApprox(n.part_transforms[k].matrix(), 1e-6f)) << k;
}

// The FAPs of the avatar whose FDP is a head vertex and that translate it.
std::vector<int> TranslationFapsWithFdp() {
  std::vector<int> out;
  for (int n = 3; n <= kFapCount; ++n) {
    const FapInfo& f = FapTable(n);
    if (f.motion != FapMotion::kTranslation) continue;
    if (n >= 27 && n <= 28) continue;  // eyeball thrust: tested with the pupils
    if (!TheAvatar().FdpVertex(f.fdp)) continue;
    out.push_back(n);
  }
  return out;
}

TEST(AvatarDeform, EachFapMovesItsFdpByValueTimesFapuAlongItsDirection) {
  const Avatar& a = TheAvatar();
  const std::vector<int> faps = TranslationFapsWithFdp();
  // All FAPs of the 18 PEP templates that translate must be among them.
  for (const PepInfo& p : PepTable()) {
    for (int n : p.group) {
      if (n != 0 && FapTable(n).motion == FapMotion::kTranslation) {
        EXPECT_NE(std::find(faps.begin(), faps.end(), n), faps.end()) << "F" << n;
      }
    }
  }
  const AvatarFrame neutral = a.NeutralFrame();
  int checked = 0;
  for (int n : faps) {
    const FapInfo& info = FapTable(n);
    for (double value : {-400.0, -150.0, 150.0, 400.0}) {
      if (!info.bidirectional && value < 0 && n != 3) continue;
      Faps f;
      f[n] = value;
      const AvatarFrame out = DeformWith(f);
      const Vector3f d = *a.FdpPosition(out, info.fdp) - *a.FdpPosition(neutral, info.fdp);
      const Vector3f expected =
          static_cast<float>(value * a.fapu().Unit(info.unit)) * DirOf(info);
      if (n >= 19 && n <= 22) {
        // Lids: exact in x and y; z slides over the eyeball.
        EXPECT_NEAR(d.x(), expected.x(), kExactMm) << "F" << n << " = " << value;
        EXPECT_NEAR(d.y(), expected.y(), kExactMm) << "F" << n << " = " << value;
        EXPECT_LT(std::abs(d.z()), 0.6f * std::abs(expected.y()) + 0.5f) << "F" << n;
      } else {
        EXPECT_NEAR((d - expected).norm(), 0.f, kExactMm)
            << "F" << n << " (" << info.name << ") = " << value << ": moved (" << d.transpose()
            << "), expected (" << expected.transpose() << ")";
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 150);
}

TEST(AvatarDeform, AFapLeavesTheOtherSkinFdpsInPlace) {
  const Avatar& a = TheAvatar();
  const AvatarFrame neutral = a.NeutralFrame();
  // Brows, cheeks, nose and opening lip FAPs (negative values part the lips,
  // so no contact correction is involved).
  const std::vector<std::pair<int, double>> cases = {
      {31, 300}, {33, 300}, {35, -300}, {37, 200}, {39, 300}, {41, 300}, {61, 200},
      {63, 200}, {5, -600}, {4, -300}, {10, -500}, {12, 300}, {6, 200}, {51, -300},
      {52, -600}, {53, 200}, {59, -200}, {18, 200}};
  const std::vector<std::string> fdps = {"2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9",
                                         "2.10", "4.1", "4.2", "4.3", "4.4", "4.5", "4.6", "5.1",
                                         "5.2", "5.3", "5.4", "8.1", "8.2", "8.3", "8.4", "8.5",
                                         "8.6", "8.7", "8.8", "9.1", "9.2", "9.3", "3.1", "3.3"};
  for (const auto& [n, value] : cases) {
    Faps f;
    f[n] = value;
    const AvatarFrame out = DeformWith(f);
    for (const std::string& fdp : fdps) {
      if (fdp == FapTable(n).fdp) continue;
      const float moved = (*a.FdpPosition(out, fdp) - *a.FdpPosition(neutral, fdp)).norm();
      EXPECT_LT(moved, kExactMm) << "F" << n << " moved FDP " << fdp << " by " << moved;
    }
  }
}

TEST(AvatarDeform, JawOpensAsARotationWithChinStraightDown) {
  const Avatar& a = TheAvatar();
  Faps f;
  f[3] = 800;
  const AvatarFrame out = DeformWith(f);
  const AvatarFrame n = a.NeutralFrame();
  const Vector3f d = *a.FdpPosition(out, "2.1") - *a.FdpPosition(n, "2.1");
  EXPECT_NEAR(d.y(), -800 * a.fapu().mns, kExactMm);
  EXPECT_NEAR(d.z(), 0.f, kExactMm);
  // The jaw rotates: the front of the chin tilts back relative to the chin
  // bottom (a translation would keep their offset).
  const Vector3f boss0 = *a.FdpPosition(n, "2.10"), boss1 = *a.FdpPosition(out, "2.10");
  EXPECT_GT(std::abs((boss1 - boss0).y() - d.y()), 0.3f);
  // Lip FDPs do not ride with the jaw (MPEG-4: open_jaw does not set the lip opening).
  EXPECT_LT((*a.FdpPosition(out, "2.3") - *a.FdpPosition(n, "2.3")).norm(), kExactMm);
}

TEST(AvatarDeform, EyeballsAndHeadRotateByValueTimesAu) {
  const Avatar& a = TheAvatar();
  for (int n : {23, 24, 25, 26}) {
    Faps f;
    f[n] = 20000;  // 0.2 rad
    const AvatarFrame out = DeformWith(f);
    const int eye = (n == 23 || n == 25) ? 0 : 1;
    const std::string pupil = eye == 0 ? "3.5" : "3.6";
    const Vector3f g = (*a.FdpPosition(out, pupil) - a.eye_centre(eye)).normalized();
    EXPECT_NEAR(std::acos(std::clamp(g.z(), -1.f, 1.f)), 0.2f, 1e-4f) << "F" << n;
    if (n <= 24) {
      EXPECT_GT(g.x(), 0.1f) << "F" << n << " > 0 looks toward the face's left";
    } else {
      EXPECT_LT(g.y(), -0.1f) << "F" << n << " > 0 looks down";
    }
  }
  for (int n : {27, 28}) {  // eyeball thrust: the pupil moves forward by value x ES
    Faps f;
    f[n] = 200;
    const std::string pupil = n == 27 ? "3.5" : "3.6";
    const Vector3f d = *a.FdpPosition(DeformWith(f), pupil) - *a.FdpPosition(a.NeutralFrame(), pupil);
    EXPECT_NEAR((d - Vector3f(0, 0, 200 * a.fapu().es)).norm(), 0.f, kExactMm) << "F" << n;
  }
  {
    Faps f;
    f[29] = 300;  // pupil dilation
    EXPECT_GT(DeformWith(f).pupil_scale_l, 1.2f);
    EXPECT_EQ(DeformWith(f).pupil_scale_r, 1.f);
  }
  for (int n : {48, 49, 50}) {
    Faps f;
    f[n] = 15000;
    const AvatarFrame out = DeformWith(f);
    const Vector3f piv = a.head_pivot();
    const Vector3f p0 = *a.FdpPosition(a.NeutralFrame(), "9.3") - piv;
    const Vector3f p1 = *a.FdpPosition(out, "9.3") - piv;
    EXPECT_NEAR(p0.norm(), p1.norm(), 1e-3f);
    const Vector3f axis = DirOf(FapTable(n));
    const Vector3f q0 = p0 - p0.dot(axis) * axis, q1 = p1 - p1.dot(axis) * axis;
    const float ang = std::atan2(q0.cross(q1).dot(axis), q0.dot(q1));
    EXPECT_NEAR(ang, 0.15f, 1e-3f) << "F" << n;
  }
}

// Value of the mirror FAP that mirrors `value` of FAP n.
double MirrorValue(int n, double value) {
  const FapInfo& f = FapTable(n);
  const FapInfo& m = FapTable(f.mirror);
  Vector3f d = DirOf(f), dm = DirOf(m);
  // Reflection x -> -x: vectors flip x; axes (pseudo-vectors) flip y and z.
  const Vector3f refl = f.motion == FapMotion::kRotation ? Vector3f(d.x(), -d.y(), -d.z())
                                                         : Vector3f(-d.x(), d.y(), d.z());
  return refl.dot(dm) > 0 ? value : -value;
}

TEST(AvatarDeform, MirroredFapsGiveMirroredMeshes) {
  const Avatar& a = TheAvatar();
  float worst = 0.f;
  int pairs = 0;
  for (int n = 3; n <= kFapCount; ++n) {
    const FapInfo& info = FapTable(n);
    if (info.mirror == 0 || info.mirror < n || info.motion == FapMotion::kOther) continue;
    if (n >= 65) continue;  // no ears to move
    Faps f, g;
    f[n] = 350;
    g[info.mirror] = MirrorValue(n, 350);
    const AvatarFrame fa = DeformWith(f), ga = DeformWith(g);
    float w = 0.f;
    for (size_t v = 0; v < fa.head_positions.size(); ++v) {
      const Vector3f p = fa.head_positions[v];
      const Vector3f q = ga.head_positions[a.MirrorVertex(static_cast<int>(v))];
      w = std::max(w, (Vector3f(-p.x(), p.y(), p.z()) - q).norm());
    }
    EXPECT_LT(w, kSymmetryMm) << "F" << n << " vs F" << info.mirror;
    worst = std::max(worst, w);
    ++pairs;
  }
  EXPECT_GE(pairs, 20);
  std::printf("[ measured ] worst mirror-symmetry error over %d FAP pairs: %.2g mm\n", pairs, worst);
}

// All inner-lip (and lid-margin) pairs: upper at or above lower.
float WorstOverlap(const AvatarFrame& f, const std::vector<std::array<int, 2>>& pairs) {
  float worst = -1e9f;
  for (const auto& p : pairs)
    worst = std::max(worst, f.head_positions[p[1]].y() - f.head_positions[p[0]].y());
  return worst;
}

TEST(AvatarDeform, InnerUpperLipStaysAboveInnerLowerLipForAllMouthPeps) {
  const Avatar& a = TheAvatar();
  const PepFapTemplates& t = DefaultPepFapTemplates();
  const PepId mouth[] = {PepId::k3_1, PepId::k3_2, PepId::k3_3, PepId::k3_4, PepId::k4_1,
                         PepId::k4_2};
  float worst = -1e9f;
  int cases = 0;
  for (PepId p1 : mouth) {
    for (PepId p2 : mouth) {
      for (int i = -10; i <= 10; i += 2) {
        for (int j = -10; j <= 10; j += 5) {
          Peps peps;
          peps[p1] = i / 10.0;
          peps[p2] = (p1 == p2) ? i / 10.0 : j / 10.0;
          const AvatarFrame f = DeformWith(PepsToFaps(t, peps));
          const float o = WorstOverlap(f, a.lip_pairs());
          worst = std::max(worst, o);
          ASSERT_LE(o, 1e-4f) << Info(p1).code << "=" << peps[p1] << " " << Info(p2).code << "="
                              << peps[p2];
          ASSERT_GE(a.FdpPosition(f, "2.2")->y(), a.FdpPosition(f, "2.3")->y() - 1e-4f);
          ++cases;
        }
      }
    }
  }
  // Raw FAPs that push the lips together hard.
  for (double v : {300.0, 900.0, 1800.0}) {
    Faps f;
    f[5] = v;
    f[4] = v / 2;
    f[3] = -v / 2;
    EXPECT_LE(WorstOverlap(DeformWith(f), a.lip_pairs()), 1e-4f) << v;
  }
  std::printf("[ measured ] %d mouth PEP cases, worst lower-above-upper %.2g mm (<= 0: none)\n",
              cases, worst);
}

// The mouth cavity of `f` (its part transform applied to its mesh).
std::vector<Vector3f> CavityVertices(const AvatarFrame& f) {
  const Avatar& a = TheAvatar();
  const auto& t = f.part_transforms[static_cast<int>(PartId::kMouth)];
  std::vector<Vector3f> out;
  for (const Vector3f& v : a.part(PartId::kMouth).positions) out.push_back(t * v);
  return out;
}

// How many head triangles of `f` the ray from `o` toward -z crosses
// (Moller-Trumbore): odd inside the closed skin, even outside it.
int CrossingsBehind(const AvatarFrame& f, const Vector3f& o) {
  const auto& idx = TheAvatar().part(PartId::kHead).indices;
  const auto& p = f.head_positions;
  const Vector3f d(0, 0, -1);
  int n = 0;
  for (size_t t = 0; t + 2 < idx.size(); t += 3) {
    const Vector3f& v0 = p[idx[t]];
    const Vector3f e1 = p[idx[t + 1]] - v0, e2 = p[idx[t + 2]] - v0;
    const Vector3f h = d.cross(e2);
    const float det = e1.dot(h);
    if (std::abs(det) < 1e-9f) continue;
    const Vector3f s = o - v0;
    const float u = s.dot(h) / det;
    if (u < 0.f || u > 1.f) continue;
    const Vector3f q = s.cross(e1);
    const float v = d.dot(q) / det;
    if (v < 0.f || u + v > 1.f) continue;
    if (e2.dot(q) / det > 0.f) ++n;
  }
  return n;
}

// Whether the lips of `f` are parted outside the cavity's front silhouette
// (the ellipse of its x / y half-axes, mapped by its part transform): the
// worst normalised radius of the parted lips' vertices (> 1: outside).
float WorstOpenLipRadius(const AvatarFrame& f) {
  const Avatar& a = TheAvatar();
  const auto inv = f.part_transforms[static_cast<int>(PartId::kMouth)].inverse();
  const Vector3f c = a.mouth_cavity_centre(), ax = a.mouth_cavity_axes();
  float worst = 0.f;
  for (const auto& pr : a.lip_pairs()) {
    const Vector3f& u = f.head_positions[pr[0]];
    const Vector3f& l = f.head_positions[pr[1]];
    if (u.y() - l.y() <= 0.2f) continue;
    for (const Vector3f& q : {u, l}) {
      const Vector3f r = inv * q;
      const float dx = (r.x() - c.x()) / ax.x(), dy = (r.y() - c.y()) / ax.y();
      worst = std::max(worst, std::sqrt(dx * dx + dy * dy));
    }
  }
  return worst;
}

// Seventeenth round of the raw path: a wide smile parted the lips outside
// the rigid cavity (the background seen at the mouth's corners). The cavity
// now widens to take the parted lips in, stays behind the lips (never
// nearer the viewer than the parted lips' innermost points) and inside the
// skin, and is left as built while the lips part within it.
TEST(AvatarDeform, MouthCavityCoversTheWideSmileAndStaysBehindTheLipsInsideTheHead) {
  const Avatar& a = TheAvatar();
  const PepFapTemplates& t = DefaultPepFapTemplates();
  // As built for the neutral, the category faces and a slightly open mouth.
  EXPECT_TRUE(DeformWith(Faps{}).part_transforms[static_cast<int>(PartId::kMouth)].isApprox(
      Eigen::Affine3f::Identity()));
  {
    Peps open;
    open[PepId::k3_1] = 0.3;
    const AvatarFrame f = DeformWith(synth::AvatarFaps(t, open));
    EXPECT_TRUE(f.part_transforms[static_cast<int>(PartId::kMouth)].isApprox(Eigen::Affine3f::Identity()));
    EXPECT_LE(WorstOpenLipRadius(f), 1.f);
  }
  struct Case { const char* what; Faps faps; };
  std::vector<Case> cases;
  for (const Pad& pad : {Pad{0.63, 0.40, 0.29}, Pad{0.8, 0.4, 0.3}, Pad{0.41, 0.55, 0.19}, Pad{-0.08, 0.18, -0.39}})
    cases.push_back({"pad", synth::AvatarFaps(t, synth::PadToPeps(DefaultPadPepModel(), pad))});
  {
    Peps smile;  // a measured wide smile (JAFFE KM.HA's 3.2 / 3.4)
    smile[PepId::k3_2] = 1.0;
    smile[PepId::k3_4] = 1.0;
    cases.push_back({"measured 3.2=1 3.4=1", synth::AvatarFapsOfMeasured(t, smile)});
  }
  bool widened = false;
  for (const Case& c : cases) {
    const AvatarFrame f = DeformWith(c.faps);
    const auto& tr = f.part_transforms[static_cast<int>(PartId::kMouth)];
    widened = widened || !tr.isApprox(Eigen::Affine3f::Identity());
    // Covers: every parted lip vertex within the cavity's silhouette.
    EXPECT_LE(WorstOpenLipRadius(f), 1.f) << c.what;
    // Behind the lips: no cavity vertex nearer the viewer than the parted
    // lips' innermost point.
    float lips_back = 1e9f;
    for (const auto& pr : a.lip_pairs())
      if (f.head_positions[pr[0]].y() - f.head_positions[pr[1]].y() > 0.2f)
        lips_back = std::min({lips_back, f.head_positions[pr[0]].z(), f.head_positions[pr[1]].z()});
    float cavity_front = -1e9f;
    const std::vector<Vector3f> cav = CavityVertices(f);
    for (const Vector3f& v : cav) cavity_front = std::max(cavity_front, v.z());
    EXPECT_LT(cavity_front, lips_back) << c.what;
    // Inside the skin: a ray from each cavity vertex toward the back of the
    // head crosses the skin an odd number of times.
    int outside = 0;
    // (Off the mesh's midline and grid lines by a few microns: a ray along
    // a shared edge would count it twice.)
    for (const Vector3f& v : cav) outside += CrossingsBehind(f, v + Vector3f(0.0037f, 0.0021f, 0.f)) % 2 == 0;
    EXPECT_EQ(outside, 0) << c.what << ": cavity vertices outside the skin";
    std::printf("[ measured ] %s: cavity x%.2f y%.2f z%.2f, open lips' radius %.2f, front %.1f mm behind "
                "the lips' innermost, %d of %zu vertices outside the skin\n",
                c.what, tr.linear()(0, 0), tr.linear()(1, 1), tr.linear()(2, 2), WorstOpenLipRadius(f),
                lips_back - cavity_front, outside, cav.size());
  }
  EXPECT_TRUE(widened) << "no case parted the lips outside the cavity as built";
}

TEST(AvatarDeform, UpperLidStaysAboveLowerLidForAllEyePeps) {
  const Avatar& a = TheAvatar();
  const PepFapTemplates& t = DefaultPepFapTemplates();
  for (int i = -10; i <= 10; ++i) {
    Peps peps;
    peps[PepId::k2_1L] = i / 10.0;
    peps[PepId::k2_1R] = -i / 10.0;
    const AvatarFrame f = DeformWith(PepsToFaps(t, peps));
    EXPECT_LE(WorstOverlap(f, a.lid_pairs_l()), 1e-4f) << i;
    EXPECT_LE(WorstOverlap(f, a.lid_pairs_r()), 1e-4f) << i;
  }
  Faps f;
  f[19] = 1600;  // past closed: the upper lid pushes the lower one down
  f[21] = 500;
  EXPECT_LE(WorstOverlap(DeformWith(f), a.lid_pairs_l()), 1e-4f);
  // Closing the upper lid by one IRISD closes the eye at its centre.
  Faps c;
  c[19] = 1024;
  const AvatarFrame cf = DeformWith(c);
  EXPECT_NEAR(a.FdpPosition(cf, "3.1")->y(), a.FdpPosition(cf, "3.3")->y(), 1e-3f);
}

bool AllFinite(const AvatarFrame& f) {
  for (size_t v = 0; v < f.head_positions.size(); ++v)
    if (!f.head_positions[v].allFinite() || !f.head_normals[v].allFinite()) return false;
  for (const auto& t : f.part_transforms)
    if (!t.matrix().allFinite()) return false;
  return std::isfinite(f.pupil_scale_l) && std::isfinite(f.pupil_scale_r);
}

TEST(AvatarDeform, NoNanAtTheRangeLimits) {
  for (int n = 1; n <= kFapCount; ++n) {
    const double limit = FapTable(n).unit == FapuKind::kAu ? 160000.0 : 1860.0;
    for (double v : {-limit, limit}) {
      Faps f;
      f[n] = v;
      ASSERT_TRUE(AllFinite(DeformWith(f))) << "F" << n << " = " << v;
    }
  }
  Faps all;
  for (int n = 1; n <= kFapCount; ++n) all[n] = FapTable(n).unit == FapuKind::kAu ? 160000 : 1860;
  EXPECT_TRUE(AllFinite(DeformWith(all)));
  Faps nan;
  nan[5] = std::nan("");
  nan[33] = INFINITY;
  EXPECT_TRUE(AllFinite(DeformWith(nan)));
  // Random PEP vectors at and inside the unit box.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pick(-2, 2);
  const PepFapTemplates& t = DefaultPepFapTemplates();
  for (int k = 0; k < 60; ++k) {
    Peps p;
    for (double& v : p.values()) v = pick(rng) / 2.0;
    ASSERT_TRUE(AllFinite(DeformWith(PepsToFaps(t, p)))) << "case " << k;
  }
}

TEST(AvatarProjection, FrontalLandmarksAreSymmetricAndOrdered) {
  const Avatar& a = TheAvatar();
  const Camera cam{CameraOptions{}};
  const Landmarks68 lm = ProjectLandmarks(a, Faps{}, cam);
  const double cx = cam.options().width / 2.0;
  // Mirror pairs of the iBUG layout.
  const int pairs[][2] = {{0, 16}, {4, 12}, {8, 8}, {17, 26}, {19, 24}, {21, 22}, {31, 35},
                          {36, 45}, {39, 42}, {48, 54}, {51, 51}, {57, 57}, {60, 64}, {62, 62}};
  for (const auto& p : pairs) {
    EXPECT_NEAR(lm[p[0]].x - cx, cx - lm[p[1]].x, 1e-3) << p[0] << "/" << p[1];
    EXPECT_NEAR(lm[p[0]].y, lm[p[1]].y, 1e-3) << p[0] << "/" << p[1];
  }
  // Subject's right appears on the image left; y grows downward.
  EXPECT_LT(lm[36].x, lm[45].x);
  EXPECT_LT(lm[48].x, lm[54].x);
  EXPECT_LT(lm[19].y, lm[37].y);
  EXPECT_LT(lm[37].y, lm[30].y);
  EXPECT_LT(lm[30].y, lm[51].y);
  EXPECT_LT(lm[51].y, lm[57].y);
  EXPECT_LT(lm[57].y, lm[8].y);
  for (const Point2& p : lm) {
    EXPECT_GT(p.x, 0);
    EXPECT_LT(p.x, cam.options().width);
    EXPECT_GT(p.y, 0);
    EXPECT_LT(p.y, cam.options().height);
  }
}

TEST(AvatarProjection, MouthOpenFapWidensTheProjectedInnerLipGapAsPredicted) {
  const Avatar& a = TheAvatar();
  const CameraOptions co;
  const Camera cam(co);
  const double focal_px = co.height / 2.0 / std::tan(co.fov_y_deg * M_PI / 360.0);
  const double depth = cam.eye_position_world().z() - a.FdpPosition(a.NeutralFrame(), "2.3")->z();
  for (double v : {-200.0, -500.0, -900.0}) {
    Faps f;
    f[5] = v;
    const Landmarks68 lm0 = ProjectLandmarks(a, Faps{}, cam);
    const Landmarks68 lm1 = ProjectLandmarks(a, f, cam);
    const double gap0 = lm0[66].y - lm0[62].y, gap1 = lm1[66].y - lm1[62].y;
    const double expected_px = -v * a.fapu().mns * focal_px / depth;
    EXPECT_NEAR(gap0, 0.0, 1e-6);
    EXPECT_NEAR(gap1, expected_px, kProjectionRel * expected_px) << "F5 = " << v;
    EXPECT_NEAR(lm1[62].y, lm0[62].y, 1e-3);  // the upper lip stays
  }
  // A yaw pose toward the avatar's left moves the nose tip to the image right.
  CameraOptions yawed = co;
  yawed.yaw_deg = 20;
  const Landmarks68 ly = ProjectLandmarks(a, Faps{}, Camera(yawed));
  const Landmarks68 l0 = ProjectLandmarks(a, Faps{}, cam);
  EXPECT_GT(ly[30].x, l0[30].x + 10);
}

// For each PEP that 2D landmarks observe, its key FAP moves the landmark of
// its FDP in the image by Fmax x FAPU (pinhole scale at that depth): what the
// tracker's PEP measurement will read back.
TEST(AvatarProjection, KeyFapOfEachObservablePepMovesItsLandmarkAsPredicted) {
  const Avatar& a = TheAvatar();
  const PepFapTemplates& t = DefaultPepFapTemplates();
  const CameraOptions co;
  const Camera cam(co);
  const double focal_px = co.height / 2.0 / std::tan(co.fov_y_deg * M_PI / 360.0);
  struct Case { PepId pep; int landmark; const char* fdp; };
  const Case cases[] = {{PepId::k1_1L, 24, "4.3"}, {PepId::k1_1R, 19, "4.4"},
                        {PepId::k1_2L, 22, "4.1"}, {PepId::k1_2R, 21, "4.2"},
                        {PepId::k3_1, 66, "2.3"},  {PepId::k3_2, 64, "2.4"},
                        {PepId::k3_4, 64, "2.4"},  {PepId::k4_1, 8, "2.1"},
                        {PepId::k4_2, 8, "2.1"}};
  const Landmarks68 lm0 = ProjectLandmarks(a, Faps{}, cam);
  for (const Case& c : cases) {
    Peps p;
    p[c.pep] = 0.7;
    Faps only_key;  // the key FAP alone (the template's other FAPs move other FDPs)
    const int key = Info(c.pep).key_fap;
    only_key[key] = PepsToFaps(t, p)[key];
    const FapInfo& f = FapTable(key);
    ASSERT_EQ(std::string(f.fdp), c.fdp);
    const Landmarks68 lm1 = ProjectLandmarks(a, only_key, cam);
    const double depth = cam.eye_position_world().z() - a.FdpPosition(a.NeutralFrame(), c.fdp)->z();
    const double mm = only_key[key] * a.fapu().Unit(f.unit);
    const double ex = mm * f.direction[0] * focal_px / depth;
    const double ey = -mm * f.direction[1] * focal_px / depth;  // image y is down
    const double dx = lm1[c.landmark].x - lm0[c.landmark].x, dy = lm1[c.landmark].y - lm0[c.landmark].y;
    const double tol = 0.04 * std::hypot(ex, ey) + 0.05;  // perspective of the z change
    EXPECT_NEAR(dx, ex, tol) << Info(c.pep).code << " landmark " << c.landmark;
    EXPECT_NEAR(dy, ey, tol) << Info(c.pep).code << " landmark " << c.landmark;
    EXPECT_GT(std::hypot(dx, dy), 1.0) << Info(c.pep).code << " must be visible in 2D";
  }
}

TEST(AvatarOptionsTest, InvalidOptionsAreRejectedWithAMessage) {
  AvatarOptions o;
  o.columns = 95;
  auto r = Avatar::Build(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("columns"), std::string::npos);
  o = AvatarOptions{};
  o.iris_radius_mm = 20;
  EXPECT_FALSE(Avatar::Build(o).ok());
}

}  // namespace
}  // namespace padface
