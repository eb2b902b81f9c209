#include "padface/synth/forward.h"

#include <algorithm>
#include <cmath>

#include "padface/core/pad_pep_equation.h"
#include "padface/core/text.h"

namespace padface::synth {

double PredictPep(const PadPepCoefficients& c, const Pad& pad) { return Eq3<double>(c, pad); }

Peps PadToPeps(const PadPepModel& model, const Pad& pad) {
  Peps peps;
  for (int i = 0; i < kPepCount; ++i) peps[PepAt(i)] = Eq3Clamped<double>(model.by_pep[i], pad);
  return peps;
}

namespace {
void AddPep(const PepFapTemplate& t, double pep, Faps* faps) {
  const double key = pep * t.fmax;
  (*faps)[t.key_fap] += key;
  for (const FapAlpha& a : t.alphas) (*faps)[a.fap] += a.alpha * key;
}
}  // namespace

Faps PepsToFaps(const PepFapTemplates& templates, const Peps& peps) {
  Faps faps;
  for (int i = 0; i < kPepCount; ++i) AddPep(templates.by_pep[i], peps[PepAt(i)], &faps);
  return faps;
}

Faps PepToFaps(const PepFapTemplates& templates, PepId id, double pep) {
  Faps faps;
  AddPep(templates.by_pep[Index(id)], pep, &faps);
  return faps;
}

ExpressionGain GainOf(const PepFapTemplates& templates) {
  ExpressionGain g;
  g.global = templates.avatar.gain;
  g.group = templates.avatar.group_gain;
  g.pep = templates.avatar.pep_gain;
  return g;
}

ExpressionGain MeasuredGainOf(const PepFapTemplates& templates) {
  if (!templates.avatar.has_measured_gain) return GainOf(templates);
  ExpressionGain g;
  g.global = templates.avatar.gain;
  g.group = templates.avatar.measured_group_gain;
  g.pep = templates.avatar.measured_pep_gain;
  return g;
}

Expected<ExpressionGain> ParseGain(const std::string& text, const ExpressionGain& base) {
  ExpressionGain g = base;
  const auto items = SplitTrim(text, ',');
  if (items.empty() || (items.size() == 1 && items[0].empty()))
    return Error{"--gain: expected G or GROUP=G items (groups: brow, eye, gaze, mouth, jaw), got '" + text + "'"};
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    const std::string value = eq == std::string::npos ? item : Trim(item.substr(eq + 1));
    auto v = ParseDouble(value);
    if (!v) return Error{"--gain: bad value in '" + item + "': " + v.error().message};
    if (!(std::isfinite(*v) && *v > 0.0 && *v <= 4.0))
      return Error{"--gain: '" + item + "': a gain must be in (0, 4]"};
    if (eq == std::string::npos) {
      g.global = *v;
      continue;
    }
    const std::string name = Trim(item.substr(0, eq));
    int group = -1;
    std::vector<PepId> peps;
    if (!ParseGainKey(name, &group, &peps))
      return Error{"--gain: unknown PEP group '" + name + "' in '" + item +
                   "' (groups: brow, eye, gaze, mouth, jaw, or a PEP code without side such as 1.3)"};
    if (group >= 0) g.group[group] = *v;
    for (PepId id : peps) g.pep[Index(id)] = *v;
  }
  return g;
}

Status ApplyGain(const std::string& text, PepFapTemplates* templates) {
  if (text.empty()) return Status::Ok();
  auto g = ParseGain(text, GainOf(*templates));
  if (!g) return g.error();
  auto m = ParseGain(text, MeasuredGainOf(*templates));
  if (!m) return m.error();
  templates->avatar.gain = g->global;
  templates->avatar.group_gain = g->group;
  templates->avatar.pep_gain = g->pep;
  if (templates->avatar.has_measured_gain) {
    templates->avatar.measured_group_gain = m->group;
    templates->avatar.measured_pep_gain = m->pep;
  }
  return Status::Ok();
}

namespace {
// The lip press and the jaw drop are antagonists (a real face cannot press
// its lips with the jaw dropped): AvatarFaps scales the secondary FAPs that
// close or narrow the mouth (upper lip down, lower lip up, corners in) by
// Yield(F3, ...), F3 the jaw opening of all the other FAPs: 1 up to
// kPressFullBelowJaw, falling smoothly to 0 at kPressGoneAboveJaw (MNS; with
// the shipped gain 2.0 profile the anger PAD opens the jaw ~200, surprise
// ~690). models/README.md "secondary FAPs".
constexpr double kPressFullBelowJaw = 250.0;
constexpr double kPressGoneAboveJaw = 550.0;
// The lid lift that comes with a raised brow (F19 / F20 < 0: the brow raise
// 1.1 and the '/\' of 1.3) and the eye narrowing (AU6/7: the upper lid
// drawn down by 2.1 < 0 and the brow lowering) are antagonists: the lifting
// secondaries fade as the upper lid of that eye is drawn down by everything
// else beyond the resting face (IRISD; with the shipped profile the neutral
// PAD draws it down ~50, fear ~20, sad ~240, anger ~350). The same holds for
// the other fear co-activations of the '/\' brow (1.3 > 0, its non-brow
// secondaries: the lips stretched and parted, AU20/25): the inner brow raise
// with wide eyes is fear (AU1+2+4+5+20), with narrowed eyes grief (AU1+4
// with AU6/7). So a sad face keeps its heavy lids and closed mouth, and a
// fearful one (eye not narrowed) shows the sclera above the iris and the
// stretched mouth.
constexpr double kLidLiftFullBelowClose = 90.0;
constexpr double kLidLiftGoneAboveClose = 200.0;
// The fear co-activations of the '/\' brow (its gated secondaries above:
// the lid lift, the lower lid drop, the stretched, barely open mouth) come
// with a clear inner brow raise, not with a trace of one: they set in from
// 1.3 = kFearOnsetFrom and are whole from kFearOnsetFull (the mean of
// 1.3L and 1.3R, before the gain). The fear PAD has 1.3 +0.48 / +0.40
// (whole), the neutral PAD +0.07 (none: the resting face keeps its lids and
// mouth), the closed loop's sad track pose (-0.18, 0.03, -0.14) +0.37 /
// +0.28 (mostly).
constexpr double kFearOnsetFrom = 0.20;
constexpr double kFearOnsetFull = 0.40;
// The glare of anger (eighth round): the '\ /' brow's upper lid raise (1.3
// < 0, F19 / F20 < 0 in its secondaries: AU5 with AU4+7, the upper lid held
// up under the lowered brow while the lower lid tightens) and its cheek
// drawn back down (F41 / F42 < 0: no AU6/9 in anger, so no crow's feet) are
// not gated by the eye narrowing, which they come with, but set in with a
// clear '\ /':
// from -1.3 = kGlareOnsetFrom, whole from kGlareOnsetFull (the mean of 1.3L
// and 1.3R, before the gain). The anger PAD has 1.3 -0.20 / -0.20 (whole),
// the disgust PAD -0.01 / -0.05 and the happy one -0.07 / -0.06 (none).
constexpr double kGlareOnsetFrom = 0.10;
constexpr double kGlareOnsetFull = 0.18;
// A smiling face does not glare (twelfth round): the cheek raise and the
// lip corners pulled up (AU6+12) exclude anger's read of the '\ /' brow
// (AU4+5+7 with the lips pressed, AU23/24): on a real smile the tracker
// measures a '\ /' from the brow's tail drawn down by the orbicularis
// (AU6; JAFFE TM.HA: 1.3 -0.24 with 3.2 +0.34), and the avatar drew the
// glare (upper lid held up, cheek raise taken back) and the lip press on a
// smiling mouth. So the '\ /' brow's anger secondaries (the glare values
// and the mouth-closing ones) and the anger signature yield to the corners
// raised: whole up to 3.2 = kSmileGlareFrom, gone from kSmileGlareFull
// (before the gain; smoothstep; the span keeps the anger signature as
// smooth in PEPs). Only for PEPs measured on a face: Eq. 3 raises the
// corners at the hostile corner of PAD too (3.2 +0.39, 1.3 -0.43, 1.2 +0.76
// at P -1, D +0.9), where there is no smile to take the glare back, so PEPs
// from PAD keep anger's read whatever their 3.2
// (AvatarExpression.AHostilePadKeepsItsGlare).
constexpr double kSmileGlareFrom = 0.10;
constexpr double kSmileGlareFull = 0.40;
// A narrowed eye does not glare (thirteenth round of the raw path): on
// PEPs measured on a face the eye's opening is measured itself (2.1, from
// the lids' landmarks), and anger's glare (the '\ /' brow's upper lid lift,
// F19 / F20 < 0, AU5) on an eye measured narrowed (AU7, 2.1 < 0) draws a
// lid the face does not have: on the JAFFE AN faces the tracker measures
// 2.1 -0.2 to -0.8 under a '\ /' of -0.2 to -1.0, and the glare drew the
// eyes wide open (the whole iris, read as surprise or fear). So for
// measured PEPs the glare's lid lift of each eye yields to that eye's
// measured narrowing: whole down to 2.1 = -kNarrowGlareFrom, gone at
// -kNarrowGlareFull (before the gain; smoothstep). PEPs from PAD keep it
// (Eq. 3 narrows the eye at the anger PAD, 2.1 -0.27, where the glare is
// anger's AU5 the PAD path otherwise lacks).
constexpr double kNarrowGlareFrom = 0.10;
constexpr double kNarrowGlareFull = 0.40;
// A smiling face does not stare (seventeenth round of the raw path): the
// same exclusion as the glare's above, for the '/\' brow. On a real smile
// the tracker can measure an inner brow raise too (JAFFE MK.HA: 1.3 +0.85
// with 3.2 +1.00), and the avatar drew the '/\' brow's fear co-activations
// under the smile (the upper lid lifted off the iris, AU5, and the lips
// stretched and parted, AU20/25): eyes staring over a grin, which face-api
// read as fear. The cheek raise and the corners pulled up (AU6+12) exclude
// fear's AU5+20, so for measured PEPs those gated secondaries (GatingEye)
// are also scaled by SmileKeepsNoGlare (whole up to 3.2 = kSmileGlareFrom,
// gone from kSmileGlareFull); the brow's own FAPs stay. PEPs from PAD keep
// them (the fear PAD has 3.2 -0.25), so no category render moves.
// The PAD path's glare holds the upper lid at the iris top, not above it
// (seventeenth round): at the template's F19 / F20 -280 (the value the
// measured path keeps, where the lid lift yields to the measured opening
// above) the anger PAD's face bared the sclera above the iris, surprise's
// AU5 cue, and face-api read the angry render as surprise at four of six
// conditions; in anger the lowered brow (AU4) presses the lid fold down on
// the raised lid. So for PEPs from PAD the glare's lid lift is drawn at
// kPadGlareLid of its template value (-280 -> -180 at 1.3 = -1).
constexpr double kPadGlareLid = 180.0 / 280.0;
// A smile's corners go up and back (AU12), not straight out (AU20, fear's
// stretch; thirteenth round): Eq. 3 gives the happy PAD a stretch 3.4 of
// +0.68 beside its corners up 3.2 +0.72, because on real smiles the
// tracker measures AU12's own lateral pull as 3.4 too, and 3.2's template
// already pulls the corners back (F6 / F7, F53 / F54 +40). Drawn at the
// gain, the two together stretched the smile into a wide, thin grimace that
// @vladmandic/human read as neutral at four of six conditions. So with a
// smile a positive 3.4 is drawn at Eq. 3's own amplitude, not exaggerated:
// its gain g goes to min(g, 1) with the smile's onset (0 up to 3.2 =
// kSmileGlareFrom, 1 from kSmileGlareFull, smoothstep, before the gain; at
// the shipped profile's 2.0 that is half). Fear (3.2 -0.25) and every other
// category PAD keep their stretch; at --gain 1 nothing changes.
double SmileStretchGain(double g, double smile_onset) {
  return g + (std::min(g, 1.0) - g) * smile_onset;
}
// The measured knit is anger's and disgust's, not grief's (eighteenth round
// of the raw path): the measured profile draws the brows squeezed (1.2 > 0,
// AU4's corrugator pull) with their own factor (measured_group_gain "1.2",
// 2.1667 x the brow group's 0.6: the PAD path's 2.6 at the global 2.0),
// where the fourth round's brow group of 0.6 had drawn it at under half the
// PAD path's: on the JAFFE AN / DI faces the knit is the cue that both
// classifiers read as anger, and face-api read none of the twelve faces it
// calls angry as angry on the avatar. Under the '/\' brow (grief / fear,
// AU1+4, whose own secondaries already squeeze, F37) the same knit at that
// strength turned human's sad faces to fear, so the factor above the
// group's yields to fear's onset of the slant (kFearOnsetFrom / Full): whole
// for a flat or '\ /' brow, the group's alone from a mean 1.3 of +0.4.
// Only the knit (pep > 0) gets the factor: brows drawn apart (1.2 < 0, frequent
// in measured data and no anger cue) keep the brow group's gain. Only the
// part of the factor above the group's yields, so a per-PEP gain below the
// group's (`--gain 1.2=G`) is kept as given under any brow.
// Measured PEPs only; PEPs from PAD keep their gain.
double MeasuredSqueezeGain(const ExpressionGain& gain, PepId id, double pep, double fear_onset) {
  const double group = gain.global * gain.group[static_cast<int>(GroupOf(id))];
  const double own = gain.Of(id);
  if (!(pep > 0.0)) return std::min(own, group);
  return std::min(own, group) + std::max(own - group, 0.0) * (1.0 - fear_onset);
}

// The category signatures of a strong brow squeeze (tenth round; the
// template file's avatar.signatures, models/README.md): anger and disgust
// are 0.11 apart in PAD and Eq. 3 gives both the same squeeze 1.2 (+0.52 /
// +0.57); what tells them apart in the PEPs is the slant 1.3 (anger '\ /'
// -0.20, disgust -0.03). The squeeze's strength s = max(0, mean 1.2 -
// kSignatureSqueezeFrom) / kSignatureSqueezeSpan, at most 1 (0 for the
// neutral PAD's +0.02, 0.21 for the sad PAD's +0.24, which the
// responsibility below takes out, 0.93 for disgust, 0.82 for anger) times a soft responsibility of the mean slant t
// with a fixed width kSignatureSlantWidth (logistic sigma):
//   disgust: sigma((t - kSlantAngerDisgust) / w) * sigma((kSlantDisgustGrief - t) / w)
//   anger:   sigma((kSlantAngerDisgust - t) / w)
// kSlantAngerDisgust is the midpoint of the two PADs' slants; the second
// factor of disgust keeps the grief / fear brow ('/\', sad +0.57, fear +0.44,
// the closed loop's sad pose +0.33 and the Figure 8 word Angry +0.20, which
// with the edge at 0.30 got disgust's raised lip) out of it. Both weights are smooth (Lipschitz: 1 / kSignatureSqueezeSpan in
// 1.2, s / (4 w) in 1.3), so a small PAD step moves them little (test
// AvatarExpression.SignaturesChangeSmoothlyWithPad).
constexpr double kSignatureSqueezeFrom = 0.15;
constexpr double kSignatureSqueezeSpan = 0.45;
constexpr double kSlantAngerDisgust = -0.115;
constexpr double kSlantDisgustGrief = 0.12;
constexpr double kSignatureSlantWidth = 0.05;

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
double Finite(double v) { return std::isfinite(v) ? v : 0.0; }

// 1 up to `full_below`, falling smoothly (smoothstep) to 0 at `gone_above`.
double Yield(double v, double full_below, double gone_above) {
  const double t = std::clamp((v - full_below) / (gone_above - full_below), 0.0, 1.0);
  return 1.0 - t * t * (3.0 - 2.0 * t);
}

// 0 up to `from`, rising smoothly (smoothstep) to 1 at `full`.
double Onset(double v, double from, double full) { return 1.0 - Yield(v, from, full); }

// A secondary FAP value that closes or narrows the mouth: the upper lip
// down (F4, F8, F9, F51, F55, F56 > 0), the lower lip up (F5, F10, F11, F52,
// F57, F58 > 0), a corner drawn in (F6, F7, F53, F54 < 0) or the chin
// raised (F18 > 0: AU17 pushes the lower lip up; twelfth round: the chin
// raise of the corners-down PEP and anger's signature stayed whole on a
// dropped jaw, which cannot raise its chin).
bool ClosesTheMouth(const FapValue& f) {
  switch (f.fap) {
    case 18:
      return f.value > 0;
    case 4: case 8: case 9: case 51: case 55: case 56:
    case 5: case 10: case 11: case 52: case 57: case 58:
      return f.value > 0;
    case 6: case 7: case 53: case 54:
      return f.value < 0;
    default:
      return false;
  }
}

// The eye (0 left, 1 right) whose narrowing gates secondary `f` of PEP
// `id` at the PEP's sign, or -1: a lifted upper lid (F19, F20 < 0) and the
// non-brow secondaries of the '/\' brow (1.3 > 0).
int GatingEye(PepId id, bool positive, const FapValue& f) {
  // The upper lid raised with anger's '\ /' (1.3 < 0: AU5 with AU4+7, the
  // glare) is not a brow raise's lift: it comes with the narrowing, so it
  // is not gated by it (kLidLiftFullBelowClose above).
  const bool slant = id == PepId::k1_3L || id == PepId::k1_3R;
  if (!positive && slant && (f.fap == 19 || f.fap == 20) && f.value < 0) return -1;
  if ((f.fap == 19 || f.fap == 20) && f.value < 0) return f.fap == 19 ? 0 : 1;
  const bool brow = f.fap >= 31 && f.fap <= 38;
  if (positive && !brow && id == PepId::k1_3L) return 0;
  if (positive && !brow && id == PepId::k1_3R) return 1;
  return -1;
}

// 1 without a smile, 0 with a clear one (kSmileGlareFrom above).
double SmileKeepsNoGlare(const Peps& peps) {
  return Yield(Finite(peps[PepId::k3_2]), kSmileGlareFrom, kSmileGlareFull);
}
}  // namespace

CategorySignatureWeights SignatureWeightsOf(const Peps& peps, bool measured) {
  const double squeeze = 0.5 * (Finite(peps[PepId::k1_2L]) + Finite(peps[PepId::k1_2R]));
  const double slant = 0.5 * (Finite(peps[PepId::k1_3L]) + Finite(peps[PepId::k1_3R]));
  const double s = std::clamp((squeeze - kSignatureSqueezeFrom) / kSignatureSqueezeSpan, 0.0, 1.0);
  CategorySignatureWeights w;
  w.disgust = s * Sigmoid((slant - kSlantAngerDisgust) / kSignatureSlantWidth) *
              Sigmoid((kSlantDisgustGrief - slant) / kSignatureSlantWidth);
  w.anger = s * Sigmoid((kSlantAngerDisgust - slant) / kSignatureSlantWidth) *
            (measured ? SmileKeepsNoGlare(peps) : 1.0);
  return w;
}

Faps AvatarFaps(const PepFapTemplates& templates, const Peps& peps, const ExpressionGain& gain,
                bool secondary, bool measured) {
  Faps faps, closing, rest;
  Faps by_eye[2];  // the secondaries the eye narrowing gates (GatingEye)
  for (const FapValue& r : templates.avatar.rest) rest[r.fap] += r.value;
  faps = rest;
  // One onset for both sides (from the mean '/\' of the two brows), so that
  // the PAD model's small left/right differences of 1.3 do not become one
  // wide eye and one resting eye.
  const double slant = 0.5 * ((std::isfinite(peps[PepId::k1_3L]) ? peps[PepId::k1_3L] : 0.0) +
                              (std::isfinite(peps[PepId::k1_3R]) ? peps[PepId::k1_3R] : 0.0));
  const double fear_onset = Onset(slant, kFearOnsetFrom, kFearOnsetFull);
  const double anger_onset = Onset(-slant, kGlareOnsetFrom, kGlareOnsetFull);
  const double smile_yield = SmileKeepsNoGlare(peps);  // 1: no smile, 0: a clear one
  const double no_smile = measured ? smile_yield : 1.0;
  // Per eye (0 left, 1 right): the glare's lid lift kept by the measured
  // opening (kNarrowGlareFrom above); 1 for PEPs from PAD.
  double open_keeps_glare[2] = {1.0, 1.0};
  if (measured) {
    open_keeps_glare[0] = Yield(-Finite(peps[PepId::k2_1L]), kNarrowGlareFrom, kNarrowGlareFull);
    open_keeps_glare[1] = Yield(-Finite(peps[PepId::k2_1R]), kNarrowGlareFrom, kNarrowGlareFull);
  }
  const double smile_onset = 1.0 - smile_yield;  // Onset of 3.2 over the same span
  // The squeeze's gain (1.2 L / R): for measured PEPs MeasuredSqueezeGain,
  // for its FAPs, secondaries and the category signatures below alike.
  const auto squeeze_gain = [&](PepId id) {
    return measured ? MeasuredSqueezeGain(gain, id, Finite(peps[id]), fear_onset) : gain.Of(id);
  };
  for (int i = 0; i < kPepCount; ++i) {
    const PepId id = PepAt(i);
    const double pep = peps[id];
    if (!std::isfinite(pep) || pep == 0.0) continue;
    const bool squeeze = id == PepId::k1_2L || id == PepId::k1_2R;
    const double g = id == PepId::k3_4 && pep > 0 ? SmileStretchGain(gain.Of(id), smile_onset)
                     : squeeze                    ? squeeze_gain(id)
                                                  : gain.Of(id);
    const PepFapTemplate& t = templates.by_pep[i];
    AddPep(t, g * pep, &faps);
    if (!secondary) continue;
    const auto& sec = pep > 0 ? t.secondary_positive : t.secondary_negative;
    const bool fear_brow = pep > 0 && (id == PepId::k1_3L || id == PepId::k1_3R);
    const bool anger_brow = pep < 0 && (id == PepId::k1_3L || id == PepId::k1_3R);
    // ... and for measured PEPs they yield to a smile ("A smiling face does
    // not stare" above).
    const double onset = fear_brow ? fear_onset * no_smile : 1.0;
    for (const FapValue& f : sec) {
      const int eye = GatingEye(id, pep > 0, f);
      const bool glare = anger_brow && (f.fap == 19 || f.fap == 20 || f.fap == 41 || f.fap == 42) && f.value < 0;
      const bool closes = ClosesTheMouth(f);
      Faps& to = eye >= 0 ? by_eye[eye] : closes ? closing : faps;
      // The '\ /' brow's anger read (glare, lip press) yields to a smile.
      const double smile = anger_brow && (glare || closes) ? no_smile : 1.0;
      // ... and its lid lift to the eye measured narrowed (on PEPs from PAD:
      // held to the iris top, kPadGlareLid).
      const double narrowed = glare && (f.fap == 19 || f.fap == 20)
                                  ? (measured ? open_keeps_glare[f.fap == 19 ? 0 : 1] : kPadGlareLid)
                                  : 1.0;
      to[f.fap] += g * std::abs(pep) * f.value * smile * narrowed *
                   (eye >= 0 ? onset : glare ? anger_onset : 1.0);
    }
  }
  // The category signatures of the squeeze (SignatureWeightsOf), at the
  // squeeze's own gain (as its secondaries): the mouth-closing values among
  // them yield to the jaw as the other secondaries do.
  if (secondary) {
    const CategorySignatureWeights w = SignatureWeightsOf(peps, measured);
    const double g = 0.5 * (squeeze_gain(PepId::k1_2L) + squeeze_gain(PepId::k1_2R));
    auto add = [&](const std::vector<FapValue>& sig, double weight) {
      if (weight == 0.0) return;
      for (const FapValue& f : sig) (ClosesTheMouth(f) ? closing : faps)[f.fap] += g * weight * f.value;
    };
    add(templates.avatar.disgust_signature, w.disgust);
    add(templates.avatar.anger_signature, w.anger);
  }
  // The lip press / narrowing and the jaw drop are antagonists: the closing
  // secondaries fade out as the jaw opens (F3 of everything else).
  const double keep = Yield(faps[3], kPressFullBelowJaw, kPressGoneAboveJaw);
  for (int n = 1; n <= kFapCount; ++n) faps[n] += keep * closing[n];
  // The lid lift and the fear co-activations of a raised brow yield to the
  // eye narrowing, per eye (F19 / F20 of everything else).
  for (int eye = 0; eye < 2; ++eye) {
    const int lid = eye == 0 ? 19 : 20;
    const double k = Yield(faps[lid] - rest[lid], kLidLiftFullBelowClose, kLidLiftGoneAboveClose);
    for (int n = 1; n <= kFapCount; ++n) faps[n] += k * by_eye[eye][n];
  }
  return faps;
}

Faps AvatarFaps(const PepFapTemplates& templates, const Peps& peps) {
  return AvatarFaps(templates, peps, GainOf(templates));
}

Faps AvatarFapsOfMeasured(const PepFapTemplates& templates, const Peps& peps) {
  return AvatarFaps(templates, peps, MeasuredGainOf(templates), true, true);
}

}  // namespace padface::synth
