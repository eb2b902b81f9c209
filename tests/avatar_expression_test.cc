// The avatar's expression synthesis (issue 14): secondary FAPs per PEP, the
// expressiveness gain, the resting face and the FAP-driven wrinkles.
//
// The sign tests state, per secondary FAP the shipped template file adds,
// which way a real face moves that point with the PEP (FACS: e.g. a smile
// raises the cheek, AU6 with AU12), and check it on the deformed avatar
// mesh (the FDP's displacement in the head frame), so a wrong MPEG-4 sign
// convention in the file fails here.
#include <cmath>
#include <map>
#include <string>
#include <tuple>
#include <utility>

#include <gtest/gtest.h>

#include "padface/core/faps.h"
#include "padface/core/model_files.h"
#include "padface/core/peps.h"
#include "padface/synth/avatar.h"
#include "padface/synth/forward.h"
#include "test_avatar.h"
#include "test_support.h"

namespace padface {
using synth::ApplyGain;
using synth::Avatar;
using synth::AvatarFaps;
using synth::AvatarFapsOfMeasured;
using synth::AvatarFrame;
using synth::CategorySignatureWeights;
using synth::PadToPeps;
using synth::SignatureWeightsOf;
using synth::ExpressionGain;
using synth::GainOf;
using synth::MeasuredGainOf;
using synth::ParseGain;
using synth::PepsToFaps;
using synth::Wrinkle;
using synth::WrinkleDepths;
using synth::kWrinkleCount;
namespace {

using test::TheAvatar;

// The direction a point moves, in the head frame (+x the face's left, +y
// up, +z forward). kMedial / kLateral: toward / away from the midline.
enum class Move { kUp, kDown, kMedial, kLateral, kForward };

// What a real face does, per (PEP family, sign of the PEP, FAP): the
// independent statement of every secondary FAP's meaning (left side; the
// right side is its mirror and is checked through the mirror test below).
struct Expect {
  const char* pep;  // the PEP code (left side for a pair)
  int sign;         // +1 / -1
  int fap;
  Move move;
  const char* why;
};
const Expect kExpected[] = {
    {"1.1L", +1, 19, Move::kUp, "brow raise lifts the upper lid"},
    {"1.1L", -1, 19, Move::kDown, "lowered brow pushes the upper lid down"},
    {"1.1L", -1, 37, Move::kMedial, "lowered brows draw together (AU4)"},
    {"1.2L", +1, 19, Move::kDown, "squeeze presses the upper lid down"},
    {"1.2L", +1, 31, Move::kDown, "corrugator pulls the inner brow down"},
    {"1.2L", +1, 33, Move::kDown, "and the brow middle a little"},
    {"1.2L", +1, 8, Move::kUp, "strong frown: the upper lip raiser (AU10) lifts the lip"},
    {"1.2L", +1, 55, Move::kUp, "strong frown: the outer upper lip lifts (AU10)"},
    {"1.2L", +1, 61, Move::kLateral, "strong frown: the nose wrinkler (AU9) flares the nose side"},
    {"1.2L", +1, 4, Move::kUp, "strong frown: the upper lip raiser (AU10) lifts the lip's middle"},
    {"1.2L", +1, 41, Move::kUp, "the nose wrinkler (AU9) pushes the cheek up"},
    {"1.3L", +1, 37, Move::kMedial, "grief brow (AU1+4) squeezes a little"},
    {"1.3L", +1, 19, Move::kUp, "the raised inner brow lifts the upper lid skin (fear: AU1+2+4+5)"},
    {"1.3L", +1, 31, Move::kUp, "the raised inner brow lifts the brow body with it"},
    {"1.3L", +1, 33, Move::kUp, "the raised inner brow lifts the brow middle with it"},
    {"1.3L", +1, 35, Move::kUp, "fear's outer brow raise (AU2)"},
    {"1.3L", +1, 6, Move::kLateral, "fear's lip stretch (AU20) pulls the corner back"},
    {"1.3L", +1, 53, Move::kLateral, "fear's lip stretch (AU20) pulls the outer corner back"},
    {"1.3L", +1, 5, Move::kUp, "fear's stretched lips (AU20) hold the lower lip's middle flat, against the opening of 3.1"},
    {"1.3L", +1, 3, Move::kUp, "fear's mouth is only slightly open (no AU26 jaw drop): the jaw is held up"},
    {"1.3L", +1, 21, Move::kUp, "fear's lower lid is tensed and drawn up (AU7; surprise's is relaxed, thirteenth round)"},
    {"1.3L", +1, 10, Move::kDown, "fear's lips part (AU25): the lower lip's side drops"},
    {"1.3L", +1, 57, Move::kDown, "fear's lips part (AU25): the outer lower lip drops"},
    {"1.3L", +1, 12, Move::kUp, "the stretch pulls the corner straight back, against its drop"},
    {"1.3L", +1, 59, Move::kUp, "the stretch pulls the outer corner straight back, against its drop"},
    {"1.3L", -1, 21, Move::kUp, "anger tightens the lower lid upward (AU7)"},
    {"1.3L", -1, 19, Move::kUp, "anger's glare holds the upper lid up under the lowered brow (AU5)"},
    {"1.3L", -1, 41, Move::kDown, "anger's slant takes back the nose wrinkler's cheek push (no AU6/9 in anger)"},
    {"1.3L", -1, 4, Move::kDown, "anger presses the lips (AU23/24): upper lip down"},
    {"1.3L", -1, 5, Move::kUp, "anger presses the lips (AU23/24): lower lip up"},
    {"1.3L", -1, 8, Move::kDown, "anger presses the lips: the upper lip's side down"},
    {"1.3L", -1, 10, Move::kUp, "anger presses the lips: the lower lip's side up"},
    {"1.3L", -1, 51, Move::kDown, "anger presses the lips: the outer upper lip down"},
    {"1.3L", -1, 52, Move::kUp, "anger presses the lips: the outer lower lip up"},
    {"1.3L", -1, 55, Move::kDown, "anger presses the lips: the outer upper lip's side down"},
    {"1.3L", -1, 57, Move::kUp, "anger presses the lips: the outer lower lip's side up"},
    {"1.3L", -1, 37, Move::kMedial, "anger squeezes the brows"},
    {"2.1L", +1, 31, Move::kUp, "widened eye lifts the brow"},
    {"2.1L", +1, 33, Move::kUp, "widened eye lifts the brow"},
    {"2.1L", +1, 35, Move::kUp, "widened eye lifts the brow"},
    {"2.1L", -1, 33, Move::kDown, "narrowed eye lowers the brow middle"},
    {"2.1L", -1, 41, Move::kUp, "narrowed eye raises the cheek (AU6)"},
    {"3.1", +1, 3, Move::kDown, "wide-open lips ride a dropped jaw"},
    {"3.2", +1, 4, Move::kUp, "smile lifts the upper lip"},
    {"3.2", +1, 6, Move::kLateral, "smile pulls the corners back"},
    {"3.2", +1, 8, Move::kUp, "smile lifts the upper lip at its sides"},
    {"3.2", +1, 21, Move::kUp, "cheek raise pushes the lower lid up"},
    {"3.2", +1, 41, Move::kUp, "smile raises the cheek (AU6)"},
    {"3.2", +1, 51, Move::kUp, "smile lifts the upper lip"},
    {"3.2", +1, 53, Move::kLateral, "smile pulls the outer corners back"},
    {"3.2", +1, 55, Move::kUp, "smile lifts the outer upper lip"},
    {"3.2", +1, 5, Move::kDown, "smile parts the lips: the lower lip drops"},
    {"3.2", +1, 10, Move::kDown, "smile parts the lips: the lower lip drops"},
    {"3.2", +1, 52, Move::kDown, "smile parts the lips: the outer lower lip drops"},
    {"3.2", +1, 57, Move::kDown, "smile parts the lips: the outer lower lip drops"},
    {"3.2", -1, 12, Move::kDown, "sad corners pull down further than smiling ones go up"},
    {"3.2", -1, 59, Move::kDown, "sad outer corners pull down"},
    {"3.2", -1, 5, Move::kUp, "chin raise pushes the lower lip up"},
    {"3.2", -1, 10, Move::kUp, "chin raise pushes the lower lip up"},
    {"3.2", -1, 18, Move::kUp, "sad mouth raises the chin (AU17)"},
    {"3.2", -1, 52, Move::kUp, "chin raise pushes the outer lower lip up"},
    {"3.2", -1, 57, Move::kUp, "chin raise pushes the outer lower lip up"},
    {"3.3", +1, 6, Move::kMedial, "pushed-out lips narrow the mouth"},
    {"3.3", +1, 53, Move::kMedial, "pushed-out lips narrow the mouth"},
    {"3.3", -1, 4, Move::kDown, "sucked-in lips press: upper lip down"},
    {"3.3", -1, 5, Move::kUp, "sucked-in lips press: lower lip up"},
    {"3.4", +1, 12, Move::kDown, "stretched lips (AU20) pull the corners down"},
    {"3.4", +1, 59, Move::kDown, "stretched lips pull the outer corners down"},
    {"4.1", +1, 4, Move::kUp, "dropped jaw: the upper lip lifts a little"},
    {"4.1", +1, 5, Move::kDown, "dropped jaw: the lower lip follows it down"},
    {"4.1", +1, 10, Move::kDown, "the lower lip follows the jaw"},
    {"4.1", +1, 51, Move::kUp, "the upper lip lifts a little"},
    {"4.1", +1, 52, Move::kDown, "the outer lower lip follows the jaw"},
    {"4.1", +1, 57, Move::kDown, "the outer lower lip follows the jaw"},
};

const Expect* FindExpect(const std::string& pep, int sign, int fap) {
  for (const Expect& e : kExpected) {
    if (pep == e.pep && sign == e.sign && fap == e.fap) return &e;
  }
  return nullptr;
}

// The FAP's own FDP displacement when only that FAP is applied at `value`.
Eigen::Vector3f FdpMotion(int fap, double value) {
  const Avatar& a = TheAvatar();
  Faps f;
  f[fap] = value;
  AvatarFrame frame = a.NeutralFrame();
  a.Deform(f, &frame);
  const std::string fdp(FapTable(fap).fdp);
  if (fap == 3) {  // the jaw: the chin 2.1
    return *a.FdpPosition(frame, "2.1") - *a.FdpPosition(a.NeutralFrame(), "2.1");
  }
  return *a.FdpPosition(frame, fdp) - *a.FdpPosition(a.NeutralFrame(), fdp);
}

bool MovesAs(const Eigen::Vector3f& d, Move m, float x_side) {
  const float eps = 0.05f;  // mm
  switch (m) {
    case Move::kUp: return d.y() > eps;
    case Move::kDown: return d.y() < -eps;
    case Move::kMedial: return d.x() * x_side < -eps;
    case Move::kLateral: return d.x() * x_side > eps;
    case Move::kForward: return d.z() > eps;
  }
  return false;
}

TEST(AvatarExpression, EverySecondaryFapMovesItsPointTheWayARealFaceDoes) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  int checked = 0;
  for (const PepInfo& info : PepTable()) {
    const std::string code(info.code);
    if (code.back() == 'R') continue;  // the right side: mirror test
    const PepFapTemplate& tp = t.by_pep[Index(info.id)];
    for (int sign : {+1, -1}) {
      for (const FapValue& f : sign > 0 ? tp.secondary_positive : tp.secondary_negative) {
        const FapInfo& fi = FapTable(f.fap);
        // Mirrored FAPs of a central PEP (3.x, 4.1): check the left one.
        if (code.back() != 'L' && fi.mirror != 0 && std::string(fi.fdp).size() > 0) {
          const Eigen::Vector3f p0 = *TheAvatar().FdpPosition(TheAvatar().NeutralFrame(),
                                                             f.fap == 3 ? "2.1" : std::string(fi.fdp));
          if (p0.x() < 0) continue;  // the right twin
        }
        SCOPED_TRACE(code + (sign > 0 ? " +1" : " -1") + " F" + std::to_string(f.fap));
        const Expect* e = FindExpect(code, sign, f.fap);
        ASSERT_NE(e, nullptr) << "secondary F" << f.fap << " of " << code
                              << " has no stated expectation in this test";
        const Eigen::Vector3f d = FdpMotion(f.fap, f.value);
        EXPECT_TRUE(MovesAs(d, e->move, 1.f))
            << e->why << ": F" << f.fap << " = " << f.value << " moves its FDP by (" << d.x() << ", "
            << d.y() << ", " << d.z() << ") mm";
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 30) << "the shipped file should carry the secondary FAPs of issue 14";
  std::printf("[ measured ] %d secondary FAPs checked for their sign\n", checked);
}

TEST(AvatarExpression, SecondariesAreMirrorSymmetric) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  auto mirror_of = [](int fap) { return FapTable(fap).mirror ? FapTable(fap).mirror : fap; };
  for (const PepInfo& info : PepTable()) {
    const PepFapTemplate& tp = t.by_pep[Index(info.id)];
    const PepFapTemplate& tm = t.by_pep[Index(info.mirror)];
    for (int side = 0; side < 2; ++side) {
      const auto& a = side ? tp.secondary_negative : tp.secondary_positive;
      const auto& b = side ? tm.secondary_negative : tm.secondary_positive;
      ASSERT_EQ(a.size(), b.size()) << info.code;
      std::map<int, double> mb;
      for (const FapValue& f : b) mb[f.fap] = f.value;
      for (const FapValue& f : a) {
        ASSERT_TRUE(mb.count(mirror_of(f.fap))) << info.code << " F" << f.fap << " has no mirror";
        EXPECT_DOUBLE_EQ(mb[mirror_of(f.fap)], f.value) << info.code << " F" << f.fap;
      }
    }
    EXPECT_EQ(t.avatar.pep_gain[Index(info.id)], t.avatar.pep_gain[Index(info.mirror)]) << info.code;
  }
}

TEST(AvatarExpression, WithoutAProfileAvatarFapsIsEquationOne) {
  PepFapTemplates t = DefaultPepFapTemplates();
  t.avatar = AvatarExpressionProfile{};
  t.has_avatar = false;
  Peps p;
  p[PepId::k3_2] = 0.6;
  p[PepId::k1_3L] = -0.4;
  p[PepId::k2_1R] = 0.3;
  const Faps a = AvatarFaps(t, p, GainOf(t), /*secondary=*/false);
  const Faps b = PepsToFaps(t, p);
  for (int n = 1; n <= kFapCount; ++n) EXPECT_DOUBLE_EQ(a[n], b[n]) << "F" << n;
}

TEST(AvatarExpression, GainScalesThePepPartAndNotTheRestingFace) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  Peps p;
  p[PepId::k3_2] = 0.5;
  p[PepId::k1_1L] = p[PepId::k1_1R] = 0.4;
  const Faps rest = AvatarFaps(t, Peps{});
  for (const FapValue& r : t.avatar.rest) EXPECT_DOUBLE_EQ(rest[r.fap], r.value);
  ExpressionGain g1 = GainOf(t), g2 = GainOf(t);
  g2.global *= 2.0;
  const Faps a = AvatarFaps(t, p, g1), b = AvatarFaps(t, p, g2);
  for (int n = 1; n <= kFapCount; ++n)
    EXPECT_NEAR(b[n] - rest[n], 2.0 * (a[n] - rest[n]), 1e-9) << "F" << n;
  // A group gain touches only its group: mouth x2 leaves the brows.
  ExpressionGain gm = GainOf(t);
  gm.group[static_cast<int>(PepGroup::kMouth)] *= 2.0;
  const Faps m = AvatarFaps(t, p, gm);
  EXPECT_DOUBLE_EQ(m[33], a[33]);
  EXPECT_NEAR(m[12] - rest[12], 2.0 * (a[12] - rest[12]), 1e-9);
}

// Measured PEPs (the raw path) are drawn with the file's measured profile:
// the global gain times "measured_group_gain" in place of group_gain; a
// --gain applies to both profiles.
TEST(AvatarExpression, MeasuredPepsUseTheMeasuredProfileAndGainAppliesToBoth) {
  PepFapTemplates t = DefaultPepFapTemplates();
  ASSERT_TRUE(t.avatar.has_measured_gain) << "the shipped file has a measured profile";
  Peps p;
  p[PepId::k1_3L] = p[PepId::k1_3R] = 0.5;
  p[PepId::k3_1] = 0.4;
  const ExpressionGain m = MeasuredGainOf(t);
  for (PepId id : {PepId::k1_3L, PepId::k3_1}) {
    const int group = static_cast<int>(GroupOf(id));
    EXPECT_DOUBLE_EQ(m.Of(id), t.avatar.gain * t.avatar.measured_group_gain[group] *
                                   t.avatar.measured_pep_gain[Index(id)]);
    EXPECT_LT(m.Of(id), GainOf(t).Of(id)) << Info(id).code;  // less exaggerated than PAD-driven
  }
  const Faps raw = AvatarFapsOfMeasured(t, p), via = AvatarFaps(t, p, m);
  for (int n = 1; n <= kFapCount; ++n) EXPECT_DOUBLE_EQ(raw[n], via[n]) << "F" << n;
  // Without the object, measured PEPs are drawn as PAD-driven ones.
  PepFapTemplates plain = t;
  plain.avatar.has_measured_gain = false;
  EXPECT_DOUBLE_EQ(MeasuredGainOf(plain).Of(PepId::k3_1), GainOf(plain).Of(PepId::k3_1));
  // --gain mouth=3 sets the mouth group of both profiles, the global of both.
  ASSERT_TRUE(ApplyGain("1.5,mouth=3", &t).ok());
  EXPECT_DOUBLE_EQ(MeasuredGainOf(t).group[static_cast<int>(PepGroup::kMouth)], 3.0);
  EXPECT_DOUBLE_EQ(GainOf(t).group[static_cast<int>(PepGroup::kMouth)], 3.0);
  EXPECT_DOUBLE_EQ(MeasuredGainOf(t).global, 1.5);
  EXPECT_DOUBLE_EQ(MeasuredGainOf(t).group[static_cast<int>(PepGroup::kBrow)],
                   DefaultPepFapTemplates().avatar.measured_group_gain[static_cast<int>(PepGroup::kBrow)]);
}

TEST(AvatarExpression, ParseGainReadsGlobalGroupsAndPepsAndNamesBadItems) {
  const ExpressionGain base;
  auto g = ParseGain("1.5,mouth=1.2,1.3=2", base);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_DOUBLE_EQ(g->global, 1.5);
  EXPECT_DOUBLE_EQ(g->group[static_cast<int>(PepGroup::kMouth)], 1.2);
  EXPECT_DOUBLE_EQ(g->pep[Index(PepId::k1_3L)], 2.0);
  EXPECT_DOUBLE_EQ(g->pep[Index(PepId::k1_3R)], 2.0);
  EXPECT_DOUBLE_EQ(g->Of(PepId::k1_3R), 1.5 * 2.0);
  EXPECT_DOUBLE_EQ(g->Of(PepId::k3_2), 1.5 * 1.2);
  for (const char* bad : {"", "0", "-1", "5", "nose=1", "mouth=x", "1.3L=2"}) {
    auto r = ParseGain(bad, base);
    EXPECT_FALSE(r.ok()) << bad;
    if (!r.ok()) {
      EXPECT_NE(r.error().message.find("--gain"), std::string::npos) << r.error().message;
    }
  }
}

TEST(AvatarExpression, TemplateFileRejectsBadSecondaryAndAvatarFields) {
  auto load = [](const std::string& patch_from, const std::string& patch_to) {
    std::string text = ToJson(DefaultPepFapTemplates());
    const auto at = text.find(patch_from);
    EXPECT_NE(at, std::string::npos) << patch_from;
    if (at != std::string::npos) text.replace(at, patch_from.size(), patch_to);
    return ParsePepFapTemplates(text, "t.json");
  };
  ASSERT_TRUE(ParsePepFapTemplates(ToJson(DefaultPepFapTemplates()), "t.json").ok());
  struct Case { const char* from; const char* to; const char* field; };
  const Case cases[] = {
      {"\"gain\": ", "\"gain\": -", "avatar.gain"},
      {"\"mouth\": ", "\"lips\": ", "avatar.group_gain.lips"},
      {"\"measured_group_gain\": {", "\"measured_group_gain\": {\"nose\": 1, ",
       "avatar.measured_group_gain.nose"},
      {"\"measured_group_gain\": {", "\"measured_group_gain\": {\"4.2\": 0, ",
       "avatar.measured_group_gain.4.2"},
      {"\"rest\": {", "\"rest\": {\"99\": 1, ", "avatar.rest.99"},
      {"\"why\": \"see", "\"whyy\": \"see", "avatar.whyy"},
      {"\"positive\": {", "\"positive\": {\"41\": 1e9, ", "secondary.positive.41"},
      {"\"negative\": {", "\"negative\": {\"0\": 1, ", "secondary.negative.0"},
      {"\"disgust\": {", "\"disgust\": {\"70\": 1, ", "avatar.signatures.disgust.70"},
      {"\"anger\": {", "\"anger\": {\"41\": 1e9, ", "avatar.signatures.anger.41"},
      {"\"signatures\": {", "\"signatures\": {\"fear\": {}, ", "avatar.signatures.fear"},
  };
  for (const Case& c : cases) {
    auto r = load(c.from, c.to);
    ASSERT_FALSE(r.ok()) << c.to;
    EXPECT_NE(r.error().message.find(c.field), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("t.json"), std::string::npos) << r.error().message;
  }
  // The round trip keeps everything.
  auto back = ParsePepFapTemplates(ToJson(DefaultPepFapTemplates()), "t.json");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(ToJson(*back), ToJson(DefaultPepFapTemplates()));
}

TEST(AvatarExpression, RestingFaceLowersTheUpperLidsOverTheIris) {
  const Avatar& a = TheAvatar();
  AvatarFrame f = a.NeutralFrame();
  a.Deform(AvatarFaps(DefaultPepFapTemplates(), Peps{}), &f);
  for (const char* lid : {"3.1", "3.2"}) {
    const float drop = a.FdpPosition(a.NeutralFrame(), lid)->y() - a.FdpPosition(f, lid)->y();
    // MPEG-4's neutral has the lids tangent to the iris; at rest they cover
    // its top 1-2 mm.
    EXPECT_GT(drop, 1.0f) << lid;
    EXPECT_LT(drop, 2.2f) << lid;
  }
}

// The avatar deformed by the shipped profile's AvatarFaps with the brow
// slant 1.3 at `slant` on both sides and the PEPs `x` and `y` at `v`.
AvatarFrame SlantFrame(double slant, PepId x, PepId y, double v) {
  Peps p;
  p[PepId::k1_3L] = p[PepId::k1_3R] = slant;
  p[x] = p[y] = v;
  AvatarFrame f = TheAvatar().NeutralFrame();
  TheAvatar().Deform(AvatarFaps(DefaultPepFapTemplates(), p), &f);
  return f;
}

// The lip press of the '\ /' brow (AU23/24) and the jaw drop are
// antagonists: with the jaw dropped (surprise) the slant adds no press, the
// lips stay open and relaxed; with the jaw about closed (anger) it presses.
TEST(AvatarExpression, ADroppedJawRelaxesTheLipPressOfTheBrowSlant) {
  const Avatar& a = TheAvatar();
  // The mouth's height, outer lip midpoints 8.1 - 8.2 in mm (the inner lips
  // of a closed mouth touch whether pressed or not).
  auto gap = [&](double slant, double jaw) {
    const AvatarFrame f = SlantFrame(slant, PepId::k4_1, PepId::k3_1, jaw);
    return a.FdpPosition(f, "8.1")->y() - a.FdpPosition(f, "8.2")->y();
  };
  const float rest = gap(0, 0);
  // The slant alone presses the lips (at the anger PAD 1.3 is about -0.2).
  EXPECT_LT(gap(-0.25, 0), rest - 1.0f);
  // With the jaw as little open as at the anger PAD (4.1, 3.1 ~0.18) too.
  EXPECT_LT(gap(-0.25, 0.18), gap(0, 0.18) - 1.0f);
  // With the jaw dropped as at the surprise PAD (~0.6) the slant changes the
  // opening by less than 0.1 mm: open relaxed lips, not pursed.
  const float open = gap(0, 0.6), open_slant = gap(-0.25, 0.6);
  EXPECT_GT(open, rest + 5.0f);
  EXPECT_NEAR(open_slant, open, 0.1f);
  std::printf("[ measured ] mouth height rest %.2f, slant %.2f, jaw 0.6 %.2f, jaw 0.6 + slant %.2f mm\n", rest,
              gap(-0.25, 0), open, open_slant);
}

// The chin raise (AU17, F18 > 0) of the corners-down PEP yields to the jaw
// drop as the lip press does (twelfth round): with the jaw about closed
// (the sad or anger PAD's ~0.15) the corners bent down raise the chin,
// with it dropped as at the surprise PAD (~0.6) they do not, and the chin
// point 2.1 goes down with the jaw by as much as without the corners.
TEST(AvatarExpression, ADroppedJawTakesTheChinRaiseOfTheCornersDown) {
  const Avatar& a = TheAvatar();
  const PepFapTemplates& t = DefaultPepFapTemplates();
  auto faps = [&](double corners, double jaw) {
    Peps p;
    p[PepId::k3_2] = corners;
    p[PepId::k4_1] = p[PepId::k3_1] = jaw;
    return AvatarFaps(t, p);
  };
  auto chin = [&](double corners, double jaw) {
    AvatarFrame f = a.NeutralFrame();
    a.Deform(faps(corners, jaw), &f);
    return a.FdpPosition(f, "2.1")->y();
  };
  EXPECT_GT(faps(-0.5, 0.15)[18], faps(0, 0.15)[18] + 100.0) << "the chin raised with the jaw about closed";
  EXPECT_NEAR(faps(-0.5, 0.6)[18], faps(0, 0.6)[18], 1e-9) << "no chin raise with the jaw dropped";
  EXPECT_NEAR(chin(-0.5, 0.6), chin(0, 0.6), 0.05f);
  std::printf("[ measured ] F18 corners -0.5 with jaw 0.15 / 0.6: %+.0f / %+.0f; chin 2.1 y with the jaw 0.6, "
              "corners 0 / -0.5: %.2f / %.2f mm\n",
              faps(-0.5, 0.15)[18], faps(-0.5, 0.6)[18], chin(0, 0.6), chin(-0.5, 0.6));
}

// The lid lift of a raised inner brow (fear's AU1+2+4+5) and the eye
// narrowing (AU6/7) are antagonists: with the eye open as at rest the '/\\'
// brow lifts the upper lid clear of the iris top and stretches the lips
// (fear); with the eye narrowed as at the sad PAD (2.1 about -0.4) it adds
// neither (heavy lids, the grief brow).
TEST(AvatarExpression, ANarrowedEyeKeepsItsLidDownUnderTheGriefBrow) {
  const Avatar& a = TheAvatar();
  // The upper lid midpoint 3.1 (left), in mm above its MPEG-4 neutral place
  // (tangent to the iris top), and the mouth's width, corner to corner.
  auto face = [&](double slant, double eye) {
    const AvatarFrame f = SlantFrame(slant, PepId::k2_1L, PepId::k2_1R, eye);
    const float lid = a.FdpPosition(f, "3.1")->y() - a.FdpPosition(a.NeutralFrame(), "3.1")->y();
    const float width = a.FdpPosition(f, "8.3")->x() - a.FdpPosition(f, "8.4")->x();
    return std::pair<float, float>(lid, width);
  };
  const auto rest = face(0, 0), fear = face(0.5, 0);
  EXPECT_LT(rest.first, -1.0f);  // at rest the lid covers the iris top
  // Eye open: the grief/fear brow lifts the lid above the iris top and
  // stretches the mouth (AU20).
  EXPECT_GT(fear.first, 0.3f);
  EXPECT_GT(fear.second, rest.second + 2.0f);
  // Eye narrowed: the same brow leaves the lid where the narrowing puts it
  // and the mouth as wide as without it.
  const auto narrowed = face(0, -0.45), grief = face(0.5, -0.45);
  EXPECT_LT(narrowed.first, rest.first - 0.5f);
  EXPECT_NEAR(grief.first, narrowed.first, 0.1f);
  EXPECT_NEAR(grief.second, narrowed.second, 0.1f);
  std::printf("[ measured ] upper lid vs MPEG-4 neutral / mouth width: rest %.2f / %.1f, '/\\' 0.5 %.2f / %.1f, "
              "narrowed %.2f / %.1f, narrowed + '/\\' %.2f / %.1f mm\n",
              rest.first, rest.second, fear.first, fear.second, narrowed.first, narrowed.second, grief.first,
              grief.second);
}

TEST(AvatarExpression, WrinklesFollowTheirFaps) {
  const Fapu& u = TheAvatar().fapu();
  const auto none = WrinkleDepths(Faps{}, u);
  for (int k = 0; k < kWrinkleCount; ++k) {
    const bool nasolabial = k == static_cast<int>(Wrinkle::kNasolabialL) ||
                            k == static_cast<int>(Wrinkle::kNasolabialR);
    if (nasolabial) EXPECT_GT(none[k], 0.f);   // a faint fold at rest
    else EXPECT_EQ(none[k], 0.f) << k;
  }
  auto depth = [&](std::initializer_list<std::pair<int, double>> faps, Wrinkle w) {
    Faps f;
    for (auto [n, v] : faps) f[n] = v;
    return WrinkleDepths(f, u)[static_cast<int>(w)];
  };
  EXPECT_GT(depth({{31, 150}, {32, 150}, {33, 150}, {34, 150}, {35, 150}, {36, 150}}, Wrinkle::kForehead), 0.3f);
  EXPECT_EQ(depth({{31, -150}, {32, -150}, {33, -150}, {34, -150}}, Wrinkle::kForehead), 0.f);
  EXPECT_GT(depth({{37, 60}, {38, 60}}, Wrinkle::kGlabella), 0.3f);
  EXPECT_GT(depth({{41, 100}}, Wrinkle::kCrowsFeetL), 0.3f);
  EXPECT_EQ(depth({{41, 100}}, Wrinkle::kCrowsFeetR), 0.f);  // the other side stays smooth
  EXPECT_GT(depth({{59, 300}}, Wrinkle::kNasolabialL), none[static_cast<int>(Wrinkle::kNasolabialL)] + 0.1f);
  EXPECT_GT(depth({{61, 60}, {62, 60}}, Wrinkle::kNose), 0.3f);
  // Lips pressed together (upper middle down, lower middle up) darken the
  // vermilion; lips drawn apart do not, nor does a press with the jaw
  // dropped (the press FAPs fade there too).
  EXPECT_GT(depth({{4, 125}, {5, 125}, {51, 125}, {52, 125}}, Wrinkle::kLipPress), 0.5f);
  EXPECT_EQ(depth({{4, -125}, {5, -125}, {51, -125}, {52, -125}}, Wrinkle::kLipPress), 0.f);
  EXPECT_EQ(depth({{3, 600}, {4, 125}, {5, 125}, {51, 125}, {52, 125}}, Wrinkle::kLipPress), 0.f);
  for (float v : WrinkleDepths(AvatarFaps(DefaultPepFapTemplates(), Peps{}), u)) {
    EXPECT_GE(v, 0.f);
    EXPECT_LE(v, 1.f);
  }
}

}  // namespace
}  // namespace padface

namespace padface {
namespace {

// Fear's co-activations (the lid lift, the lower lid tensed up, the
// stretched, barely open mouth) come with a clear inner brow raise, not with
// a trace of one: at the neutral PAD's '/\\' (1.3 about +0.07) the eyes and
// mouth stay as at rest; at the fear PAD's (~+0.45) the eye shows the sclera
// above the iris under a lower lid drawn up (AU5+7: fear's tense eye; the
// relaxed lower lid is surprise's, thirteenth round) and the mouth is wide
// and flat (wider than tall).
TEST(AvatarExpression, AFaintInnerBrowRaiseBringsNoFearEyesOrMouth) {
  const Avatar& a = TheAvatar();
  struct Face { float upper, lower, width, height; };
  auto face = [&](double slant) {
    const AvatarFrame f = SlantFrame(slant, PepId::k3_1, PepId::k3_1, 0.0);
    const AvatarFrame n = a.NeutralFrame();
    return Face{a.FdpPosition(f, "3.1")->y() - a.FdpPosition(n, "3.1")->y(),
                a.FdpPosition(f, "3.3")->y() - a.FdpPosition(n, "3.3")->y(),
                a.FdpPosition(f, "8.3")->x() - a.FdpPosition(f, "8.4")->x(),
                a.FdpPosition(f, "2.2")->y() - a.FdpPosition(f, "2.3")->y()};
  };
  const Face rest = face(0), faint = face(0.07), fear = face(0.45);
  EXPECT_NEAR(faint.upper, rest.upper, 0.05f);
  EXPECT_NEAR(faint.lower, rest.lower, 0.05f);
  EXPECT_NEAR(faint.width, rest.width, 0.1f);
  EXPECT_GT(fear.upper, rest.upper + 1.5f);   // the upper lid lifted
  EXPECT_GT(fear.lower, rest.lower + 0.3f);   // the lower lid tensed up (AU7)
  EXPECT_GT(fear.width, rest.width + 4.0f);   // the lips stretched
  std::printf("[ measured ] '/\\' 0 / 0.07 / 0.45: upper lid %.2f / %.2f / %.2f, lower lid %.2f / %.2f / %.2f, "
              "mouth width %.1f / %.1f / %.1f, inner lip gap %.2f / %.2f / %.2f mm\n",
              rest.upper, faint.upper, fear.upper, rest.lower, faint.lower, fear.lower, rest.width, faint.width,
              fear.width, rest.height, faint.height, fear.height);
}

// Anger's glare (eighth round): with a clear '\ /' (1.3 at the anger PAD's
// -0.20) and the eye narrowed as the anger PAD narrows it (2.1 -0.37), the
// upper lid stays higher than with the same narrowing under a flat brow; a
// trace of the slant (the happy PAD's -0.07) does not lift it (the smile
// keeps its narrowed eyes).
TEST(AvatarExpression, AClearBrowSlantDownGlaresAndATraceDoesNot) {
  const Avatar& a = TheAvatar();
  auto upper = [&](double slant) {
    const AvatarFrame f = SlantFrame(slant, PepId::k2_1L, PepId::k2_1R, -0.37);
    return a.FdpPosition(f, "3.1")->y() - a.FdpPosition(a.NeutralFrame(), "3.1")->y();
  };
  auto lid_fap = [](double slant) {  // F19 of the slant with the narrowing
    Peps p;
    p[PepId::k1_3L] = p[PepId::k1_3R] = slant;
    p[PepId::k2_1L] = p[PepId::k2_1R] = -0.37;
    return AvatarFaps(DefaultPepFapTemplates(), p)[19];
  };
  const float flat = upper(0.0), trace = upper(-0.07), anger = upper(-0.20);
  EXPECT_GT(anger, flat + 0.3f) << "the glare lifts the narrowed upper lid";
  EXPECT_NEAR(lid_fap(-0.07), lid_fap(0.0), 1e-9) << "a trace of the slant: no lift";
  EXPECT_LT(lid_fap(-0.20), lid_fap(0.0) - 50.0) << "not gated away by the narrowing";
  std::printf("[ measured ] narrowed eye (2.1 -0.37), '\\ /' 0 / -0.07 / -0.20: upper lid %.2f / %.2f / %.2f mm\n",
              flat, trace, anger);
}


// A smiling face does not glare (twelfth round): the '\ /' that the
// tracker measures on a real smile (JAFFE TM.HA: 1.3 -0.24 with 3.2 +0.34,
// the eyes narrowed 2.1 -0.3) draws the smile's face, not anger's: with a
// clear smile (3.2 +0.45, past the gate's end at +0.40) no upper lid held
// up, the cheek raise kept, the lips not pressed, no anger signature. The
// same slant without the smile still glares.
TEST(AvatarExpression, ASmileWithABrowSlantDownDoesNotGlare) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  auto faps = [&](double slant, double smile) {
    Peps p;
    p[PepId::k1_3L] = p[PepId::k1_3R] = slant;
    // The eye a trace narrowed, not enough to take the glare back
    // (AnEyeMeasuredNarrowedDoesNotGlare; was -0.30 before that rule).
    p[PepId::k2_1L] = p[PepId::k2_1R] = -0.05;
    p[PepId::k3_2] = smile;
    return AvatarFapsOfMeasured(t, p);
  };
  // The anger signature needs a strong squeeze too (1.2 +0.6).
  auto anger = [&](double slant, double smile) {
    Peps p;
    p[PepId::k1_3L] = p[PepId::k1_3R] = slant;
    p[PepId::k1_2L] = p[PepId::k1_2R] = 0.6;
    p[PepId::k3_2] = smile;
    return SignatureWeightsOf(p, true).anger;
  };
  const double w_smile = anger(-0.24, 0.45), w_slant = anger(-0.24, 0.0);
  const double w_ramp = anger(-0.24, 0.25);
  const Faps smile_slant = faps(-0.24, 0.45), smile_flat = faps(0.0, 0.45);
  const Faps slant_only = faps(-0.24, 0.0), flat_only = faps(0.0, 0.0);
  // With the smile the slant adds no lid lift and takes no cheek raise back
  // (its remaining secondaries: the lower lid up F21, the squeeze F37).
  EXPECT_NEAR(smile_slant[19], smile_flat[19], 1e-9) << "no glare on a smile";
  EXPECT_NEAR(smile_slant[41], smile_flat[41], 1e-9) << "the smile's cheek raise kept";
  EXPECT_NEAR(smile_slant[4], smile_flat[4], 1e-9) << "the smiling lips not pressed";
  EXPECT_EQ(w_smile, 0.0);
  // Between kSmileGlareFrom and kSmileGlareFull (0.10, 0.40) it fades.
  EXPECT_GT(w_ramp, 0.0);
  EXPECT_LT(w_ramp, w_slant);
  // Without it the glare is there (AClearBrowSlantDownGlaresAndATraceDoesNot).
  EXPECT_LT(slant_only[19], flat_only[19] - 50.0) << "the upper lid held up";
  EXPECT_LT(slant_only[41], flat_only[41]) << "the cheek raise taken back";
  EXPECT_GT(w_slant, 0.5);
  std::printf("[ measured ] '\\ /' -0.24 with / without the smile 3.2 +0.45: F19 %+.0f / %+.0f "
              "(flat brow %+.0f / %+.0f), F41 %+.0f / %+.0f, anger signature %.2f / %.2f\n",
              smile_slant[19], slant_only[19], smile_flat[19], flat_only[19], smile_slant[41], slant_only[41],
              w_smile, w_slant);
}

// Thirteenth round of the raw path: on measured PEPs the eye's opening is
// measured (2.1), so anger's glare (the '\ /' brow's upper lid lift) yields
// to an eye measured narrowed, per eye; PEPs from PAD keep it.
TEST(AvatarExpression, AnEyeMeasuredNarrowedDoesNotGlare) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  auto faps = [&](double slant, double left_eye, double right_eye, bool measured) {
    Peps p;
    p[PepId::k1_3L] = p[PepId::k1_3R] = slant;
    p[PepId::k2_1L] = left_eye;
    p[PepId::k2_1R] = right_eye;
    return measured ? AvatarFapsOfMeasured(t, p) : AvatarFaps(t, p);
  };
  // An open eye (2.1 0) glares under a clear '\ /' (the lid held up).
  const Faps open_slant = faps(-0.5, 0.0, 0.0, true), open_flat = faps(0.0, 0.0, 0.0, true);
  EXPECT_LT(open_slant[19], open_flat[19] - 100.0) << "the glare on an open eye";
  EXPECT_LT(open_slant[20], open_flat[20] - 100.0);
  // The left eye measured narrowed (2.1L -0.5), the right one open: the left
  // lid is the measured one (no lift), the right still glares.
  const Faps mixed_slant = faps(-0.5, -0.5, 0.0, true), mixed_flat = faps(0.0, -0.5, 0.0, true);
  EXPECT_NEAR(mixed_slant[19], mixed_flat[19], 1e-9) << "no glare on the narrowed eye";
  EXPECT_GT(mixed_slant[19], open_flat[19] + 50.0) << "the narrowed lid drawn down";
  EXPECT_LT(mixed_slant[20], mixed_flat[20] - 100.0) << "the open eye keeps its glare";
  // The glare's other value (the cheek raise taken back, F41) stays.
  EXPECT_LT(mixed_slant[41], mixed_flat[41]) << "the cheek take-back is not the lid's";
  // Half-way (2.1 -0.25, between kNarrowGlareFrom and kNarrowGlareFull) it fades.
  const Faps half_slant = faps(-0.5, -0.25, -0.25, true), half_flat = faps(0.0, -0.25, -0.25, true);
  const double lift_open = open_flat[19] - open_slant[19], lift_half = half_flat[19] - half_slant[19];
  EXPECT_GT(lift_half, 0.0);
  EXPECT_LT(lift_half, lift_open);
  // PEPs from PAD glare whatever their 2.1 (the anger PAD narrows the eye).
  const Faps pad_slant = faps(-0.5, -0.5, -0.5, false), pad_flat = faps(0.0, -0.5, -0.5, false);
  EXPECT_LT(pad_slant[19], pad_flat[19] - 100.0) << "the PAD path keeps anger's glare";
  std::printf("[ measured ] '\\ /' -0.5: glare lift of F19 %.0f (eye open), %.0f (2.1 -0.25), %.0f "
              "(2.1 -0.5); PAD path %.0f\n",
              lift_open, lift_half, mixed_flat[19] - mixed_slant[19], pad_flat[19] - pad_slant[19]);
}

// Eighteenth round of the raw path: a measured knit (1.2 > 0) is drawn with
// its own factor of the measured profile (measured_group_gain "1.2": the PAD
// path's squeeze), except under the '/\' brow of grief and fear, where the
// factor yields to fear's onset and the brow group's gain alone draws it.
// PEPs from PAD keep their gain.
TEST(AvatarExpression, AMeasuredKnitIsDrawnWholeUnlessTheBrowIsGriefs) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  const int k12 = Index(PepId::k1_2L);
  ASSERT_GT(t.avatar.measured_pep_gain[k12], 1.0) << "the shipped measured profile draws the knit up";
  PepFapTemplates plain = t;  // the same profile without the knit's own factor
  plain.avatar.measured_pep_gain[k12] = plain.avatar.measured_pep_gain[Index(PepId::k1_2R)] = 1.0;
  // The knit's own share of F37 / F38 (the inner brows toward the midline):
  // with it minus without it, at a brow slant `slant`.
  auto knit = [](const PepFapTemplates& tt, double slant, bool measured, int fap, double squeeze = 0.5) {
    Peps with, without;
    with[PepId::k1_3L] = with[PepId::k1_3R] = without[PepId::k1_3L] = without[PepId::k1_3R] = slant;
    with[PepId::k1_2L] = with[PepId::k1_2R] = squeeze;
    const Faps a = measured ? AvatarFapsOfMeasured(tt, with) : AvatarFaps(tt, with);
    const Faps b = measured ? AvatarFapsOfMeasured(tt, without) : AvatarFaps(tt, without);
    return a[fap] - b[fap];
  };
  const double ratio_flat = knit(t, 0.0, true, 37) / knit(plain, 0.0, true, 37);
  const double ratio_glare = knit(t, -0.3, true, 37) / knit(plain, -0.3, true, 37);
  const double ratio_grief = knit(t, 0.5, true, 37) / knit(plain, 0.5, true, 37);
  const double ratio_half = knit(t, 0.3, true, 37) / knit(plain, 0.3, true, 37);
  EXPECT_GT(knit(t, 0.0, true, 37), 0.0) << "the knit draws the inner brows together";
  EXPECT_NEAR(ratio_flat, t.avatar.measured_pep_gain[k12], 1e-9) << "whole on a flat brow";
  EXPECT_NEAR(ratio_glare, t.avatar.measured_pep_gain[k12], 1e-9) << "whole under the '\\ /' brow";
  EXPECT_NEAR(ratio_grief, 1.0, 1e-9) << "the brow group's alone under the grief brow";
  EXPECT_GT(ratio_half, 1.0);
  EXPECT_LT(ratio_half, ratio_flat) << "between, it fades";
  EXPECT_NEAR(knit(t, 0.0, true, 38), knit(t, 0.0, true, 37), 1e-9) << "both sides alike";
  // Brows drawn apart (1.2 < 0) are no knit: the brow group's gain, at any slant.
  for (double slant : {0.0, -0.3, 0.5}) {
    EXPECT_LT(knit(t, slant, true, 37, -0.5), 0.0) << "apart moves the inner brows outward";
    EXPECT_NEAR(knit(t, slant, true, 37, -0.5) / knit(plain, slant, true, 37, -0.5), 1.0, 1e-9)
        << "brows apart at slant " << slant;
  }
  // A per-PEP gain below the group's (--gain 1.2=0.5 on the measured profile)
  // is kept as given, grief brow or not: only a factor above the group's fades.
  PepFapTemplates low = t;
  low.avatar.measured_pep_gain[k12] = low.avatar.measured_pep_gain[Index(PepId::k1_2R)] = 0.5;
  for (double slant : {0.0, 0.5})
    EXPECT_NEAR(knit(low, slant, true, 37) / knit(plain, slant, true, 37), 0.5, 1e-9) << slant;
  // On the mesh: the inner brows (4.1, 4.2) closer together with the factor.
  const Avatar& a = TheAvatar();
  auto inner_gap = [&](const PepFapTemplates& tt) {
    Peps p;
    p[PepId::k1_2L] = p[PepId::k1_2R] = 0.5;
    AvatarFrame f = a.NeutralFrame();
    a.Deform(AvatarFapsOfMeasured(tt, p), &f);
    return a.FdpPosition(f, "4.1")->x() - a.FdpPosition(f, "4.2")->x();
  };
  const float gap0 = a.FdpPosition(a.NeutralFrame(), "4.1")->x() - a.FdpPosition(a.NeutralFrame(), "4.2")->x();
  EXPECT_LT(std::abs(inner_gap(t)), std::abs(inner_gap(plain)) - 0.5f) << "at least 0.5 mm more knit";
  EXPECT_LT(std::abs(inner_gap(plain)), std::abs(gap0));
  // PEPs from PAD do not use the measured profile.
  for (double slant : {0.0, 0.5})
    EXPECT_DOUBLE_EQ(knit(t, slant, false, 37), knit(plain, slant, false, 37));
  std::printf("[ measured ] knit 1.2 +0.5: inner brows %.1f mm apart (%.1f without the factor, %.1f at "
              "rest); factor %.2f flat, %.2f at 1.3 +0.3, %.2f at +0.5\n",
              std::abs(inner_gap(t)), std::abs(inner_gap(plain)), std::abs(gap0), ratio_flat, ratio_half,
              ratio_grief);
}

// Seventeenth round of the raw path: for measured PEPs a smile (3.2 > 0)
// takes back the '/\' brow's fear co-activations (the upper lid lift, AU5,
// and the lips stretched and parted, AU20/25), as it takes back the '\ /'
// brow's glare; the brow itself stays; PEPs from PAD keep them.
TEST(AvatarExpression, ASmilingFaceMeasuredDoesNotStare) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  auto faps = [&](double slant, double smile, bool measured) {
    Peps p;
    p[PepId::k1_3L] = p[PepId::k1_3R] = slant;
    p[PepId::k3_2] = smile;
    return measured ? AvatarFapsOfMeasured(t, p) : AvatarFaps(t, p);
  };
  // Without a smile the clear '/\' (0.8) lifts the upper lids (fear's stare).
  const double lift_alone = faps(0.0, 0.0, true)[19] - faps(0.8, 0.0, true)[19];
  EXPECT_GT(lift_alone, 100.0) << "fear's lid lift without a smile";
  // With a clear smile (3.2 +1, MK.HA's) no lift and no fear stretch of the
  // corners (F6, a '/\' secondary) beyond the smile's own.
  const Faps smile_slant = faps(0.8, 1.0, true), smile_flat = faps(0.0, 1.0, true);
  EXPECT_NEAR(smile_slant[19], smile_flat[19], 1e-9) << "no stare over a smile";
  EXPECT_NEAR(smile_slant[20], smile_flat[20], 1e-9);
  EXPECT_NEAR(smile_slant[6], smile_flat[6], 1e-9) << "no fear stretch over a smile";
  // The brow's own raise stays (F31, the inner brow).
  EXPECT_GT(smile_slant[31], smile_flat[31] + 10.0) << "the inner brow still drawn raised";
  // A faint smile (3.2 +0.25, inside kSmileGlareFrom..Full) keeps part of it.
  const double lift_half = faps(0.0, 0.25, true)[19] - faps(0.8, 0.25, true)[19];
  EXPECT_GT(lift_half, 0.0);
  EXPECT_LT(lift_half, lift_alone);
  // PEPs from PAD keep the stare whatever their 3.2.
  const double lift_pad = faps(0.0, 1.0, false)[19] - faps(0.8, 1.0, false)[19];
  EXPECT_GT(lift_pad, 100.0) << "the PAD path keeps fear's lid lift";
  std::printf("[ measured ] '/\\' +0.8: lid lift of F19 %.0f without a smile, %.0f with 3.2 +0.25, "
              "%.0f with +1 (measured), %.0f with +1 from PAD\n",
              lift_alone, lift_half, faps(0.0, 1.0, true)[19] - faps(0.8, 1.0, true)[19], lift_pad);
}

// Seventeenth round: the PAD path's glare holds the upper lid at the iris
// top, not above it (kPadGlareLid = 180 / 280 of the template's F19 / F20
// -280): the whole lift bared the sclera above the iris on the anger PAD's
// face, surprise's cue. The measured path keeps the whole value (its lift
// yields to the measured opening instead), so the same PEPs and gain give
// the PAD path 180 / 280 of the measured path's lift, and the anger PAD's
// face still glares.
TEST(AvatarExpression, ThePadPathsGlareHoldsTheLidAtTheIrisTop) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  const ExpressionGain gain = GainOf(t);
  Peps slant, flat;
  slant[PepId::k1_3L] = slant[PepId::k1_3R] = -0.5;
  auto lift = [&](bool measured, int fap) {
    return AvatarFaps(t, flat, gain, true, measured)[fap] - AvatarFaps(t, slant, gain, true, measured)[fap];
  };
  for (int fap : {19, 20}) {
    const double measured = lift(true, fap), from_pad = lift(false, fap);
    EXPECT_GT(measured, 100.0) << "F" << fap << ": the measured path's glare on an open eye";
    EXPECT_GT(from_pad, 0.0) << "F" << fap << ": the PAD path still lifts the lid";
    EXPECT_NEAR(from_pad / measured, 180.0 / 280.0, 1e-9) << "F" << fap;
  }
  // The anger PAD's own face: the lid lifted by the glare, less than the
  // whole template value would.
  const Peps anger = PadToPeps(DefaultPadPepModel(), Pad{-0.59, 0.08, 0.47});
  Peps anger_flat = anger;
  anger_flat[PepId::k1_3L] = anger_flat[PepId::k1_3R] = 0.0;
  const double pad_lift = AvatarFaps(t, anger_flat)[19] - AvatarFaps(t, anger)[19];
  EXPECT_GT(pad_lift, 50.0) << "the angry face glares";
  std::printf("[ pad glare ] '\\ /' -0.5: F19 lift %.0f measured path, %.0f PAD path; anger PAD %.0f\n",
              lift(true, 19), lift(false, 19), pad_lift);
}

// PEPs from PAD keep anger's read whatever their 3.2: at the hostile corner
// Eq. 3 raises the corners (3.2 about +0.4) on a '\ /' squeezed brow, and
// that is no smile; measured PEPs of the same values would take it back.
TEST(AvatarExpression, AHostilePadKeepsItsGlare) {
  const Peps hostile = PadToPeps(DefaultPadPepModel(), Pad{-1.0, 0.0, 0.9});
  ASSERT_GT(hostile[PepId::k3_2], 0.3) << "the model's corners rise here (the case this guards)";
  const double from_pad = SignatureWeightsOf(hostile).anger;
  const double if_measured = SignatureWeightsOf(hostile, true).anger;
  EXPECT_GT(from_pad, 0.5);
  EXPECT_LT(if_measured, 0.1 * from_pad);
  const PepFapTemplates& t = DefaultPepFapTemplates();
  Peps no_slant = hostile;
  no_slant[PepId::k1_3L] = no_slant[PepId::k1_3R] = 0.0;
  // The glare (F19 held up) is drawn for the PAD-driven face.
  EXPECT_LT(AvatarFaps(t, hostile)[19], AvatarFaps(t, no_slant)[19] - 20.0);
}

// A smile's corners go up and back, not straight out (thirteenth round): a
// positive stretch 3.4 beside clear corners up (3.2 from +0.40) is drawn at
// Eq. 3's amplitude (gain min(g, 1): half at the shipped 2.0), so the
// smile's corners move out half as far for it; a
// stretch without a smile (or with the corners down: fear's 3.2 -0.25) is
// drawn whole. Measured on the mesh: the left corner 8.4's lateral motion
// that the stretch adds.
TEST(AvatarExpression, ASmileTakesHalfItsStretchBack) {
  const Avatar& a = TheAvatar();
  const PepFapTemplates& t = DefaultPepFapTemplates();
  auto corner_x = [&](double smile, double stretch) {
    Peps p;
    p[PepId::k3_2] = smile;
    p[PepId::k3_4] = stretch;
    AvatarFrame f = a.NeutralFrame();
    a.Deform(AvatarFaps(t, p), &f);
    return a.FdpPosition(f, "8.4")->x() - a.FdpPosition(a.NeutralFrame(), "8.4")->x();
  };
  const float alone = corner_x(0.0, 0.6) - corner_x(0.0, 0.0);
  const float fear = corner_x(-0.25, 0.6) - corner_x(-0.25, 0.0);
  const float faint = corner_x(0.05, 0.6) - corner_x(0.05, 0.0);
  const float smiling = corner_x(0.6, 0.6) - corner_x(0.6, 0.0);
  ASSERT_GT(std::abs(alone), 2.0f) << "the stretch alone moves the corner out";
  EXPECT_NEAR(fear, alone, 0.02f * std::abs(alone));
  EXPECT_NEAR(faint, alone, 0.02f * std::abs(alone));
  EXPECT_NEAR(smiling / alone, 0.5f, 0.05f);
  // Both profiles: measured PEPs (the raw path) take it back too.
  Peps m;
  m[PepId::k3_2] = 0.6;
  m[PepId::k3_4] = 0.6;
  Peps m0 = m;
  m0[PepId::k3_4] = 0.0;
  Peps n;
  n[PepId::k3_4] = 0.6;
  EXPECT_NEAR((AvatarFapsOfMeasured(t, m)[6] - AvatarFapsOfMeasured(t, m0)[6]) /
                  (AvatarFapsOfMeasured(t, n)[6] - AvatarFapsOfMeasured(t, Peps{})[6]),
              0.5, 1e-9);
  // The take-back is of the exaggeration only: at --gain 1 (3.4 drawn at
  // Eq. 3's amplitude) a smile keeps its whole stretch.
  PepFapTemplates t1 = t;
  ASSERT_TRUE(ApplyGain("1", &t1).ok());
  ASSERT_DOUBLE_EQ(GainOf(t1).Of(PepId::k3_4), 1.0);
  EXPECT_NEAR((AvatarFaps(t1, m)[6] - AvatarFaps(t1, m0)[6]) / (AvatarFaps(t1, n)[6] - AvatarFaps(t1, Peps{})[6]),
              1.0, 1e-9);
  std::printf("[ measured ] the stretch 3.4 +0.6 moves the corner %.2f mm alone, %.2f with 3.2 -0.25, "
              "%.2f with 3.2 +0.6\n", alone, fear, smiling);
}

// The category signatures of the squeeze (tenth round: avatar.signatures in
// the template file): what a real face moves for disgust and for anger
// (FACS prototypes), per FAP; the left side and central FAPs (the right side
// by the mirror check below).
struct SignatureExpect {
  const char* category;  // "disgust" / "anger"
  int fap;
  Move move;
  const char* why;
};
const SignatureExpect kSignatureExpected[] = {
    {"disgust", 4, Move::kUp, "the upper lip raiser (AU10) lifts the upper lip's middle"},
    {"disgust", 51, Move::kUp, "AU10 lifts the outer upper lip's middle"},
    {"disgust", 8, Move::kUp, "AU10 lifts the upper lip's side (the upper teeth show)"},
    {"disgust", 55, Move::kUp, "AU10 lifts the outer upper lip's side"},
    {"disgust", 5, Move::kDown, "the lower lip depressor (AU16) draws the lower lip's middle down"},
    {"disgust", 52, Move::kDown, "AU16 draws the outer lower lip down"},
    {"disgust", 10, Move::kDown, "AU16 draws the lower lip's side down"},
    {"disgust", 57, Move::kDown, "AU16 draws the outer lower lip's side down"},
    {"disgust", 16, Move::kForward, "the depressed lower lip is pushed out (AU16/17)"},
    {"disgust", 12, Move::kDown, "disgust's corners are drawn down (AU15)"},
    {"disgust", 59, Move::kDown, "disgust's outer corners are drawn down (AU15)"},
    {"disgust", 61, Move::kLateral, "the nose wrinkler (AU9) flares the nose side"},
    {"disgust", 63, Move::kUp, "the nose wrinkler (AU9) lifts the nose tip a little"},
    {"disgust", 37, Move::kLateral, "disgust's brows are lowered, less squeezed than anger's"},
    {"disgust", 31, Move::kUp, "disgust's inner brow is lowered less than anger's (the knit, oblique brow of the JAFFE DI faces)"},
    {"disgust", 33, Move::kUp, "and the brow middle a little"},
    {"disgust", 41, Move::kUp, "the nose wrinkler pushes the cheek up (the eye narrowed from below)"},
    {"disgust", 21, Move::kUp, "the raised cheek pushes the lower lid up"},
    {"anger", 37, Move::kMedial, "anger draws the brows together harder (AU4)"},
    {"anger", 61, Move::kMedial, "no nose wrinkler in anger: the squeeze's nose flare is taken back"},
    {"anger", 4, Move::kDown, "no upper-lip raiser in anger: the lip's middle stays down (AU23/24)"},
    {"anger", 8, Move::kDown, "no upper-lip raiser in anger: the lip's side stays down"},
    {"anger", 55, Move::kDown, "no upper-lip raiser in anger: the outer lip's side stays down"},
    {"anger", 18, Move::kUp, "anger's chin raiser (AU17, with the lip presser AU24) pushes the chin up"},
    {"anger", 5, Move::kUp, "the raised chin pushes the lower lip's middle up into the upper lip"},
    {"anger", 10, Move::kUp, "and the lower lip's side"},
    {"anger", 52, Move::kUp, "and the outer lower lip's middle"},
    {"anger", 57, Move::kUp, "and the outer lower lip's side"},
    {"anger", 12, Move::kDown, "the pressed lips bow over the raised chin: the corner below the middle"},
    {"anger", 59, Move::kDown, "and the outer corner"},
};

TEST(AvatarExpression, EverySignatureFapMovesItsPointTheWayARealFaceDoes) {
  const AvatarExpressionProfile& av = DefaultPepFapTemplates().avatar;
  ASSERT_FALSE(av.disgust_signature.empty()) << "the shipped file has a disgust signature";
  ASSERT_FALSE(av.anger_signature.empty()) << "the shipped file has an anger signature";
  int checked = 0;
  for (const char* cat : {"disgust", "anger"}) {
    const auto& sig = std::string(cat) == "disgust" ? av.disgust_signature : av.anger_signature;
    for (const FapValue& f : sig) {
      const FapInfo& fi = FapTable(f.fap);
      if (fi.mirror != 0) {  // a left/right pair: check the left one
        const Eigen::Vector3f p0 = *TheAvatar().FdpPosition(TheAvatar().NeutralFrame(), std::string(fi.fdp));
        if (p0.x() < 0) continue;
      }
      SCOPED_TRACE(std::string(cat) + " F" + std::to_string(f.fap));
      const SignatureExpect* e = nullptr;
      for (const SignatureExpect& x : kSignatureExpected)
        if (std::string(cat) == x.category && x.fap == f.fap) e = &x;
      ASSERT_NE(e, nullptr) << cat << " F" << f.fap << " has no stated expectation in this test";
      const Eigen::Vector3f d = FdpMotion(f.fap, f.value);
      EXPECT_TRUE(MovesAs(d, e->move, 1.f)) << e->why << ": F" << f.fap << " = " << f.value
                                            << " moves its FDP by (" << d.x() << ", " << d.y() << ", "
                                            << d.z() << ") mm";
      ++checked;
    }
    // Left and right mirror each other.
    std::map<int, double> m;
    for (const FapValue& f : sig) m[f.fap] = f.value;
    for (const FapValue& f : sig) {
      const int twin = FapTable(f.fap).mirror ? FapTable(f.fap).mirror : f.fap;
      ASSERT_TRUE(m.count(twin)) << cat << " F" << f.fap << " has no mirror";
      EXPECT_DOUBLE_EQ(m[twin], f.value) << cat << " F" << f.fap;
    }
  }
  std::printf("[ measured ] %d signature FAPs checked for their sign\n", checked);
}

// Which category PAD draws which signature: disgust's mostly for the
// disgust PAD, anger's for the anger PAD, neither for the other five (the
// squeeze is weak there, or the brow is the grief / fear '/\').
TEST(AvatarExpression, TheSignaturesGoToTheirCategoriesOnly) {
  struct Cat { const char* name; Pad pad; };
  const Cat cats[] = {{"neutral", {0.03, -0.04, -0.07}}, {"happy", {0.63, 0.40, 0.29}},
                      {"sad", {-0.28, -0.12, -0.37}},    {"angry", {-0.59, 0.08, 0.47}},
                      {"disgusted", {-0.59, -0.01, 0.40}}, {"fearful", {-0.08, 0.18, -0.39}},
                      {"surprised", {0.41, 0.55, 0.19}}};
  for (const Cat& c : cats) {
    const CategorySignatureWeights w = SignatureWeightsOf(PadToPeps(DefaultPadPepModel(), c.pad));
    std::printf("[ measured ] %-9s signature weights: disgust %.3f, anger %.3f\n", c.name, w.disgust, w.anger);
    const std::string n = c.name;
    if (n == "disgusted") {
      EXPECT_GT(w.disgust, 0.7);
      EXPECT_LT(w.anger, 0.15);
    } else if (n == "angry") {
      EXPECT_GT(w.anger, 0.6);
      EXPECT_LT(w.disgust, 0.15);
    } else {
      EXPECT_LT(w.disgust, 0.01) << n;
      EXPECT_LT(w.anger, 0.01) << n;
    }
  }
  // The neutral PAD draws exactly the face it drew without signatures.
  PepFapTemplates none = DefaultPepFapTemplates();
  none.avatar.disgust_signature.clear();
  none.avatar.anger_signature.clear();
  const Peps zero = PadToPeps(DefaultPadPepModel(), Pad{0, 0, 0});
  const Faps a = AvatarFaps(DefaultPepFapTemplates(), zero), b = AvatarFaps(none, zero);
  for (int n = 1; n <= kFapCount; ++n) EXPECT_DOUBLE_EQ(a[n], b[n]) << "F" << n;
}

// On the mesh: the disgusted face's upper lip is raised and its nose
// wrinkled, the angry face's lips are not raised and its brows are closer;
// the same PEPs measured on a face (the raw path) draw the same difference:
// a strong squeeze with a flat brow gives disgust's raised lip, with a clear
// '\ /' anger's pressed one.
TEST(AvatarExpression, AFlatBrowSqueezeRaisesTheUpperLipAndTheSlantPressesIt) {
  const Avatar& a = TheAvatar();
  const PepFapTemplates& t = DefaultPepFapTemplates();
  PepFapTemplates none = t;
  none.avatar.disgust_signature.clear();
  none.avatar.anger_signature.clear();
  struct Look { float lip, nose, brows; };
  auto look = [&](const PepFapTemplates& tp, const Peps& p, bool measured) {
    AvatarFrame f = a.NeutralFrame();
    a.Deform(measured ? AvatarFapsOfMeasured(tp, p) : AvatarFaps(tp, p), &f);
    return Look{a.FdpPosition(f, "8.5")->y(), a.FdpPosition(f, "9.1")->x() - a.FdpPosition(f, "9.2")->x(),
                a.FdpPosition(f, "4.1")->x() - a.FdpPosition(f, "4.2")->x()};
  };
  const Peps dis = PadToPeps(DefaultPadPepModel(), Pad{-0.59, -0.01, 0.40});
  const Peps ang = PadToPeps(DefaultPadPepModel(), Pad{-0.59, 0.08, 0.47});
  const Look d = look(t, dis, false), g = look(t, ang, false);
  const Look d0 = look(none, dis, false), g0 = look(none, ang, false);
  EXPECT_GT(d.lip, d0.lip + 0.8f) << "disgust's upper lip raised further (AU10)";
  EXPECT_GT(d.nose, d0.nose + 0.3f) << "disgust's nose wrinkled wider (AU9)";
  EXPECT_LT(g.lip, g0.lip - 0.3f) << "anger's upper lip not raised";
  EXPECT_LT(g.brows, g0.brows - 0.2f) << "anger's brows drawn closer";
  EXPECT_GT(d.lip - g.lip, 2.0f * std::abs(d0.lip - g0.lip)) << "the two told apart more than before";
  // Measured PEPs: a strong squeeze, flat brow vs a clear '\ /'.
  Peps flat, slanted;
  flat[PepId::k1_2L] = flat[PepId::k1_2R] = slanted[PepId::k1_2L] = slanted[PepId::k1_2R] = 0.7;
  slanted[PepId::k1_3L] = slanted[PepId::k1_3R] = -0.35;
  const Look mf = look(t, flat, true), ms = look(t, slanted, true);
  const Look mf0 = look(none, flat, true), ms0 = look(none, slanted, true);
  EXPECT_GT(mf.lip, mf0.lip + 0.3f) << "measured flat squeeze: disgust's lip raise";
  EXPECT_LT(ms.lip, ms0.lip - 0.1f) << "measured squeeze with '\\ /': anger's lip";
  std::printf("[ measured ] upper lip (8.5 y) disgusted %.2f (%.2f without signatures), angry %.2f (%.2f); "
              "nose width %.2f (%.2f) / %.2f (%.2f); brow gap %.2f (%.2f) / %.2f (%.2f) mm\n",
              d.lip, d0.lip, g.lip, g0.lip, d.nose, d0.nose, g.nose, g0.nose, d.brows, d0.brows, g.brows,
              g0.brows);
}

// A PAD step of 0.01 (in P, A or D, from every point of a 0.1 grid over
// [-1, 1]^3) changes each signature weight by at most 0.2 and the
// signatures' FAPs (the avatar's FAPs with them minus without them) by at
// most 1.5 mm of their FDP's motion (FAP units times the avatar's FAPU;
// angles left out) at the default gain: about as much as Eq. 1 itself moves
// (printed beside it; measured 0.17 and 1.25 mm, steepest at the PAD cube's
// corner where Eq. 3's 1.3 changes 4x faster than between anger and
// disgust). The whole avatar's figure is printed too: the older onsets (the
// glare, fear's) are steeper.
TEST(AvatarExpression, SignaturesChangeSmoothlyWithPad) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  PepFapTemplates none = t;
  none.avatar.disgust_signature.clear();
  none.avatar.anger_signature.clear();
  const PadPepModel& m = DefaultPadPepModel();
  auto sig = [&](const Peps& p) {
    Faps a = AvatarFaps(t, p);
    const Faps b = AvatarFaps(none, p);
    for (int n = 1; n <= kFapCount; ++n) a[n] -= b[n];
    return a;
  };
  double max_w = 0, max_sig = 0, max_all = 0, max_eq1 = 0;
  int worst_fap = 0, eq1_fap = 0, eq1_axis = 0;
  Pad worst{}, eq1_at{};
  const double step = 0.01;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j)
      for (int k = -10; k <= 10; ++k) {
        const Pad p0{0.1 * i, 0.1 * j, 0.1 * k};
        const Peps e0 = PadToPeps(m, p0);
        const CategorySignatureWeights w0 = SignatureWeightsOf(e0);
        const Faps s0 = sig(e0), a0 = AvatarFaps(t, e0), q0 = AvatarFaps(t, e0, GainOf(t), false);
        for (int axis = 0; axis < 3; ++axis) {
          Pad p1 = p0;
          double& c = axis == 0 ? p1.p : axis == 1 ? p1.a : p1.d;
          c += c + step > 1.0 ? -step : step;
          const Peps e1 = PadToPeps(m, p1);
          const CategorySignatureWeights w1 = SignatureWeightsOf(e1);
          max_w = std::max({max_w, std::abs(w1.disgust - w0.disgust), std::abs(w1.anger - w0.anger)});
          const Faps s1 = sig(e1), a1 = AvatarFaps(t, e1), q1 = AvatarFaps(t, e1, GainOf(t), false);
          for (int n = 1; n <= kFapCount; ++n) {
            const FapuKind unit = FapTable(n).unit;
            if (unit == FapuKind::kAu || unit == FapuKind::kNone) continue;  // angles: not in mm
            const double mm = TheAvatar().fapu().Unit(unit);
            if (mm * std::abs(s1[n] - s0[n]) > max_sig) {
              max_sig = mm * std::abs(s1[n] - s0[n]);
              worst_fap = n;
              worst = p0;
            }
            max_all = std::max(max_all, mm * std::abs(a1[n] - a0[n]));
            if (mm * std::abs(q1[n] - q0[n]) > max_eq1) {
              max_eq1 = mm * std::abs(q1[n] - q0[n]);
              eq1_fap = n;
              eq1_at = p0;
              eq1_axis = axis;
            }
          }
        }
      }
  EXPECT_LE(max_w, 0.2);
  EXPECT_LE(max_sig, 1.5) << "F" << worst_fap << " near PAD " << worst.p << " " << worst.a << " " << worst.d;
  std::printf("[ measured ] per 0.01 PAD: signature weight <= %.3f, signature FAPs <= %.2f mm (F%d near %.1f %.1f %.1f); "
              "all avatar FAPs <= %.2f, Eq. 1 with the gain alone <= %.2f mm\n",
              max_w, max_sig, worst_fap, worst.p, worst.a, worst.d, max_all, max_eq1);
  std::printf("[ measured ] Eq. 1's steepest: F%d near %.1f %.1f %.1f along axis %d\n", eq1_fap, eq1_at.p, eq1_at.a,
              eq1_at.d, eq1_axis);
}

}  // namespace
}  // namespace padface
