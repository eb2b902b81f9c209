#pragma once
// The forward path of the layered model: PAD -> PEP (Eq. 3) -> FAP (Eq. 1).
//
// Pure maths on the value types of padface_core; no I/O.
// THREAD SAFETY: pure functions.

#include <array>
#include <string>

#include "padface/core/faps.h"
#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"
#include "padface/core/status.h"

namespace padface::synth {

// Eq. 3 of the paper, unclamped:
//   PEP_i = a_i . [P^2, A^2, D^2] + b_i . [P, A, D] + d_i
double PredictPep(const PadPepCoefficients& c, const Pad& pad);

// All 18 PEPs for `pad`, each clamped to [-1, 1].
Peps PadToPeps(const PadPepModel& model, const Pad& pad);

// Eq. 1 of the paper for every PEP, contributions of different PEPs summed:
//   F_key += PEP * fmax,  F_j += alpha_j * PEP * fmax
// (1.1 and 1.3 both drive F31/F33/F35; 3.1 and 4.1 both move the jaw region
// on the avatar). PEP values are used as given (not clamped).
Faps PepsToFaps(const PepFapTemplates& templates, const Peps& peps);

// The FAPs that PEP `id` alone produces at value `pep`.
Faps PepToFaps(const PepFapTemplates& templates, PepId id, double pep);

// How expressive the avatar is: the profile of the template file
// (templates.avatar), optionally overridden by `--gain`.
struct ExpressionGain {
  double global = 1.0;                                   // > 0
  std::array<double, kPepGroupCount> group{1.0, 1.0, 1.0, 1.0, 1.0};  // > 0
  std::array<double, kPepCount> pep = AvatarExpressionProfile{}.pep_gain;  // > 0
  double Of(PepId id) const {
    return global * group[static_cast<int>(GroupOf(id))] * pep[Index(id)];
  }
};
// The template file's gain (identity when it has no "avatar" object).
ExpressionGain GainOf(const PepFapTemplates& templates);
// The gain for PEPs measured on a face (the raw path): the global gain with
// the file's "measured_group_gain" factors; GainOf when it has none. PEPs
// predicted from PAD by Eq. 3 are shrunk toward the mean (a least-squares
// fit), measured ones are not, so the raw path needs less of the
// exaggeration that makes PAD-driven faces readable (models/README.md).
ExpressionGain MeasuredGainOf(const PepFapTemplates& templates);
// Parses --gain: "G" (the global gain) and/or "KEY=G" items separated by
// commas, KEY a group (brow, eye, gaze, mouth, jaw) or a PEP code without
// side (1.3, 3.2), e.g. "1.5", "mouth=1.2,brow=1.4", "1.3,1.3=2"; applied on
// top of `base` (each item replaces base's value for what it names).
// Each gain in (0, 4]; errors name the offending item.
Expected<ExpressionGain> ParseGain(const std::string& text, const ExpressionGain& base);

// --gain TEXT applied to the template file's profile (templates->avatar), so
// that every AvatarFaps(templates, ...) afterwards uses it; the same items
// are applied on top of the measured profile (MeasuredGainOf). Empty text:
// no change.
Status ApplyGain(const std::string& text, PepFapTemplates* templates);

// How much of the template file's category signatures (avatar.signatures)
// the avatar draws for `peps` (tenth round of issue 14): each is the brow
// squeeze's strength (mean 1.2 beyond 0.15, per 0.45) times a soft
// responsibility of the mean brow slant 1.3 (logistic, width 0.04; anger
// with '\ /', disgust with a flat brow, neither with the grief / fear '/\').
// Smooth in the PEPs, so in PAD. Before the gain (AvatarFaps multiplies by
// the squeeze's gain). Non-finite PEPs count as 0.
struct CategorySignatureWeights {
  double disgust = 0.0;
  double anger = 0.0;
};
// `measured`: the PEPs were measured on a face (the raw path), where a smile
// takes back anger's read of a '\ /' brow (forward.cc, kSmileGlareFrom); PEPs
// from PAD (Eq. 3) keep it, since there the model's corners can rise on a
// hostile PAD (3.2 +0.39 at P -1, D +0.9) without any smile.
CategorySignatureWeights SignatureWeightsOf(const Peps& peps, bool measured = false);

// The avatar's FAPs for `peps`: the resting face (templates.avatar.rest)
// plus, per PEP, gain.Of(PEP) x (its Eq. 1 FAPs + its secondary FAPs for the
// PEP's sign, scaled by |PEP|). With no "avatar" object, no secondaries and
// gain 1 this is PepsToFaps. `secondary` = false leaves the secondaries out.
// `measured` as in SignatureWeightsOf.
Faps AvatarFaps(const PepFapTemplates& templates, const Peps& peps, const ExpressionGain& gain,
                bool secondary = true, bool measured = false);
// As above with the template file's own gain.
Faps AvatarFaps(const PepFapTemplates& templates, const Peps& peps);
// As above for PEPs measured on a face, with MeasuredGainOf(templates) and
// `measured` set.
Faps AvatarFapsOfMeasured(const PepFapTemplates& templates, const Peps& peps);

}  // namespace padface::synth
