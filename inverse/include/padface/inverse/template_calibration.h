#pragma once
// Calibrating the PEP-to-FAP templates (Eq. 1) from a database's observed
// FAPs, where 2D landmarks observe them.
//
// For a PEP whose key FAP k is observed (a column F<k> of the database, in
// the subject's FAPU):
//   fmax = sign(hand fmax) * quantile_q(|F_k|) over the expressive (non-NE)
//          images, so that ordinary expressions use [-1, 1] without
//          saturating (q = 0.95 by default: 5% of expressive images exceed 1);
//   alpha_j = sum F_j F_k / sum F_k^2 (least squares through the origin) for
//          each observed non-key FAP j of the group, clamped to [-1, 1].
// PEPs that share FAPs (1.1 and 1.3 both move F31/F33/F35 on each side):
// 1.1 (the brow raise, which carries most of the variance) is calibrated
// first; 1.3 (the slant) is calibrated on what remains after projecting each
// image's brow FAP vector off 1.1's calibrated direction, so that its alphas
// describe the tilt rather than the raise.
// Left/right pairs are calibrated once on both sides pooled (the right
// side's FAPs read through their mirrors), so the templates stay symmetric.
// Kept by hand (`keep_hand`): PEPs whose key FAP the database does not hold,
// and those a still-photo database does not exercise: by default 2.2/2.3
// (gaze: JAFFE looks straight ahead), 3.3 (lip depth: not visible in 2D) and
// 4.2 (sideways jaw: not posed in JAFFE).
// THREAD SAFETY: pure functions.

#include <string>
#include <vector>

#include "padface/core/csv.h"
#include "padface/core/model_files.h"

namespace padface::inverse {

struct CalibrationOptions {
  double quantile = 0.95;  // of |key FAP| over expressive images -> |fmax|
  std::vector<std::string> keep_hand = {"2.2L", "2.2R", "2.3L", "2.3R", "3.3", "4.2"};
  // Fewer expressive images than this with a finite key FAP: keep hand.
  int min_images = 20;
};

struct CalibrationResult {
  PepFapTemplates templates;
  std::vector<std::string> notes;  // one line per PEP: what was calibrated or kept
};

Expected<CalibrationResult> CalibrateTemplates(const CsvTable& database,
                                               const PepFapTemplates& hand,
                                               const CalibrationOptions& options);

}  // namespace padface::inverse
