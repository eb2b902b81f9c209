#pragma once
// Training the PAD-to-PEP model (Eq. 3) and the helpers of the paper's
// evaluation protocol (section 6.1): least squares per PEP, grouped k-fold
// splits and Pearson correlation.
//
// THREAD SAFETY: pure functions.

#include <cstdint>
#include <string>
#include <vector>

#include "padface/core/csv.h"
#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"
#include "padface/core/status.h"

namespace padface::inverse {

// One row of a (PAD, PEP) table: the pseudo expression database, or any
// other labelled collection.
struct PadPepSample {
  std::string name;     // image or row name
  std::string subject;  // for subject-aware splits; may be empty
  std::string label;    // intended expression; may be empty
  Pad pad;
  Peps peps;
};

enum class ModelOrder { kLinear = 1, kQuadratic = 2 };

// Least-squares fit of one PEP: minimises sum_n (PEP_n - f(PAD_n))^2 with
// f = a.[P^2,A^2,D^2] + b.[P,A,D] + d (kQuadratic, 7 unknowns) or
// f = b.[P,A,D] + d (kLinear, 4 unknowns, a = 0). residual_sd is the RMS of
// the in-sample residual. Fails when the rows cannot determine the
// coefficients (too few rows, or PADs that are collinear).
// quadratic_ridge (kQuadratic only; >= 0): adds the Tikhonov penalty
// quadratic_ridge * N * |a|^2 (N rows), shrinking the quadratic coefficients
// toward 0 (labels that cluster at a few category points determine them
// poorly); 0 is plain least squares, +infinity the linear fit.
Expected<PadPepCoefficients> FitPep(const std::vector<Pad>& pads,
                                    const std::vector<double>& pep,
                                    ModelOrder order, double quadratic_ridge = 0.0);

// FitPep for each of the 18 PEPs (same quadratic_ridge for all); residual_sd
// is floored at `min_residual_sd` (> 0) so that a PEP the rows never move
// keeps a finite weight in the inverse.
Expected<PadPepModel> FitPadPepModel(const std::vector<PadPepSample>& samples,
                                     ModelOrder order, double min_residual_sd,
                                     double quadratic_ridge = 0.0);

// Pearson correlation of x and y (same size >= 2). NaN when either has zero
// variance.
double PearsonCorrelation(const std::vector<double>& x, const std::vector<double>& y);

// Splits the indices 0..groups.size()-1 into k folds such that every fold
// holds at least one row of every group: each group's rows are shuffled
// (seeded, reproducible on every platform) and dealt round-robin to the
// folds, starting at a seeded fold. Fails when a group has fewer than k rows.
Expected<std::vector<std::vector<size_t>>> GroupedKFold(
    const std::vector<std::string>& groups, int k, uint64_t seed);

// A deterministic Fisher-Yates shuffle driven by std::mt19937_64 (whose
// output sequence the C++ standard fixes), unlike std::shuffle.
void SeededShuffle(std::vector<size_t>* v, uint64_t seed);

// Reads samples from a CSV with columns P, A, D and one column per PEP code
// (1.1L ... 4.2); optional columns name/image, subject, expression/label.
// Other columns are ignored.
Expected<std::vector<PadPepSample>> ReadPadPepSamples(const std::string& path);
// The same from a parsed table (messages name table.origin()).
Expected<std::vector<PadPepSample>> SamplesFromTable(const CsvTable& table);

}  // namespace padface::inverse
