#pragma once
// The forward path of the layered model: PAD -> PEP (Eq. 3) -> FAP (Eq. 1).
//
// Pure maths on the value types of padface_core; no I/O.
// THREAD SAFETY: pure functions.

#include <array>

#include "padface/core/faps.h"
#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"

namespace padface {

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

}  // namespace padface
