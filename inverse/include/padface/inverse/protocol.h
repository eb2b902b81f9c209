#pragma once
// The paper's evaluation protocol for the PAD -> PEP model (section 6.1):
//  - a test set of `test_per_subject` images per subject, each of a
//    different intended expression, drawn at random with a fixed seed;
//  - the other images in k folds, each covering every subject;
//  - per fold, the model trained on the other k-1 folds and validated on
//    this one: per PEP the Pearson correlation of measured and predicted
//    PEP; min / max / average over the folds;
//  - the fold model "with the average fitting performance among all the 10
//    iterations" (the one whose mean correlation is closest to the mean over
//    folds) evaluated on the test set.
// THREAD SAFETY: pure functions.

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "padface/core/model_files.h"
#include "padface/inverse/estimator.h"
#include "padface/inverse/fit.h"

namespace padface::inverse {

struct SplitOptions {
  int test_per_subject = 2;  // images per subject in the test set (paper: 2)
  int folds = 10;            // validation folds (paper: 10)
  uint64_t seed = 2007;      // drives every random choice; reported
};

struct PaperSplit {
  std::vector<size_t> test;                // indices into the samples
  std::vector<std::vector<size_t>> folds;  // the others, by fold
};

// Requires every sample to have a subject and a label. Fails when a subject
// has fewer than `test_per_subject` distinct expressions or too few images
// for the folds.
Expected<PaperSplit> MakePaperSplit(const std::vector<PadPepSample>& samples,
                                    const SplitOptions& options);

struct CorrelationStats {
  double min = 0, max = 0, avg = 0;  // over folds (NaN folds skipped)
  double test = 0;                   // of the selected model on the test set
  int valid_folds = 0;               // folds where the correlation exists
};

struct ProtocolResult {
  ModelOrder order = ModelOrder::kQuadratic;
  std::array<CorrelationStats, kPepCount> per_pep;
  int selected_fold = -1;  // whose model was evaluated on the test set
  // Per PEP, RMS of validation residuals pooled over all folds.
  std::array<double, kPepCount> validation_residual_sd{};
  PadPepModel selected_model;  // the selected fold's model
};

// Runs the protocol above. `peps_for_selection` are the PEPs whose mean
// correlation picks the fold model (the paper's 12 by default). Every fit uses
// `quadratic_ridge` (FitPep; 0: plain least squares as in the paper).
Expected<ProtocolResult> RunPaperProtocol(const std::vector<PadPepSample>& samples,
                                          const PaperSplit& split, ModelOrder order,
                                          const std::vector<PepId>& peps_for_selection,
                                          double quadratic_ridge = 0.0);

// The whole training recipe of `padface train`: the paper's split, the
// protocol for the chosen order and, on the same split, for the other order
// (the paper's first- vs second-order comparison), and the model to ship:
// fitted on every sample, each PEP's residual_sd taken from validation
// (floored at 1e-3) as its weight for the inverse, and the model's misfit in
// PAD (pad_misfit_sd) from inverting each validation fold with the model of
// the other folds. With labelled samples the model also gets the category
// prior (CategoryPriorOf all samples) and its misfit (category_prior_misfit_sd,
// the same inversion under the other folds' category prior). Every quadratic fit (folds, misfit folds, the shipped
// model) uses `quadratic_ridge` (FitPep; 0: none).
struct TrainingResult {
  PaperSplit split;
  ProtocolResult main;         // the requested order
  ProtocolResult other_order;  // the other order, same split
  PadPepModel model;           // to ship (description left empty)
};
// misfit_inverse: how a validation image is inverted for pad_misfit_sd, given
// the estimator of the other folds' model, the image's PEPs (confidence 1)
// and the other folds' samples (e.g. for a prior from their labels); empty:
// Estimate under the neutral prior. category_pep_offsets: the model's
// category prior also gets its PEP offsets (SetCategoryPepOffsets, from
// `samples`); its category_prior_misfit_sd is measured without them (as the
// stranger path reads, EstimatorOptions::use_category_pep_offsets off), so a
// model with offsets differs from one without in the offsets only.
using MisfitInverse = std::function<PadEstimate(const PadEstimator&, const PepObservation&,
                                                const std::vector<PadPepSample>&)>;
Expected<TrainingResult> TrainWithPaperProtocol(const std::vector<PadPepSample>& samples,
                                                ModelOrder order, const SplitOptions& split,
                                                double quadratic_ridge = 0.0,
                                                const MisfitInverse& misfit_inverse = {},
                                                bool category_pep_offsets = false);

// The category prior of labelled samples: one component per label (ordered by
// label), weight = its share of the samples, mean and covariance (n - 1
// denominator, + 1e-4 I; a label with one sample: 1e-4 I) of its PAD labels.
// Empty when any sample has no label.
std::vector<CategoryPriorComponent> CategoryPriorOf(const std::vector<PadPepSample>& samples);

// Category PEP offsets (TrainWithPaperProtocol's category_pep_offsets): sets
// each component of model->category_prior, per PEP, to the offset o whose
// clamped prediction matches the category's mean PEP over the samples
// labelled with it: mean clamp(f(label PAD) + o) = mean PEP under model's
// coefficients (Eq. 3; mean(PEP - f(label PAD)) where nothing reaches the
// clamp), as the inverse uses it (clamp(f(x) + o)); zero for a category with
// no sample. Eq. 3 has no
// cross terms and is fitted to every category at once, so categories that lie
// close in PAD (anger and disgust, 0.11 apart) but differ in the face get
// nearly the same predicted PEPs; the offsets give the category prior's
// components their own PEP signature (docs/history/unseen-faces.md, eighth round).
void SetCategoryPepOffsets(const std::vector<PadPepSample>& samples, PadPepModel* model);

// Mean of the non-NaN values (NaN when none).
double MeanIgnoringNan(const std::vector<double>& v);

}  // namespace padface::inverse
