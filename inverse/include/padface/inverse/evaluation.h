#pragma once
// Subject-disjoint accuracy of the inverse (DESIGN.md section 4, "Inverse
// accuracy"): for each subject, the PAD -> PEP model is trained on the other
// subjects only (TrainWithPaperProtocol, so its residual_sd comes from
// validation within them), and the PAD of the held-out subject's images is
// estimated from their measured PEPs (PadEstimator, per image, no temporal
// prior). Reported against the images' PAD labels:
//  - Pearson correlation of estimated and labelled P, A and D;
//  - nearest-category accuracy: the Table 6 category (core kJaffe
//    vocabulary) nearest to the estimate equals the intended expression;
//  - calibration: the fraction of labels inside the estimate's +-1 sigma and
//    +-2 sigma interval, per dimension (near 68% and 95% when the sigmas are
//    honest).
// The prior of each estimate is the estimator's prior toward neutral, or one
// built from the training subjects' labels only: their PAD distribution as
// one Gaussian, or as a mixture with one Gaussian per expression category
// (LabelMixturePrior). The training's pad_misfit_sd is then measured with the
// same kind of prior (built from the other folds' labels).
// Optionally the quadratic coefficients are fitted with a ridge (FitPep),
// chosen per held-out subject by a nested leave-one-subject-out over the
// training subjects only (ChooseQuadraticRidge), so the figure stays a test
// figure.
// THREAD SAFETY: pure function.

#include <array>
#include <map>
#include <string>
#include <vector>

#include "padface/inverse/estimator.h"
#include "padface/inverse/fit.h"

namespace padface::inverse {

struct HeldOutEstimate {
  size_t sample = 0;     // index into the samples
  PadEstimate estimate;  // PAD, sigmas, residual, nearest word
  std::string nearest_category;  // in the JAFFE vocabulary
  // Under the category prior (kLabelMixture, not the joint read): every
  // component's part of the estimate (PadEstimator::EstimateMixture), in
  // the model's category_prior order; empty otherwise.
  std::vector<MixtureComponentEstimate> components;
  std::vector<std::string> component_categories;  // their labels (CategoryPriorComponent::category)
  size_t winner = 0;  // the component whose minimum is the estimate
};

struct SubjectDisjointResult {
  std::array<double, 3> correlation{};   // P, A, D
  double category_accuracy = 0;          // over all images
  std::array<double, 3> within_1sigma{};  // per dimension
  std::array<double, 3> within_2sigma{};
  std::vector<HeldOutEstimate> estimates;  // one per sample, in sample order
  // confusion[intended][estimated], categories in Table 6 order
  // (ANG DIS FEAR HAP NEU SAD SUR).
  std::array<std::array<int, 7>, 7> confusion{};
  // The ridge used for each held-out subject (0 without ridge candidates).
  std::map<std::string, double> ridge_by_subject;
};

enum class EvaluationPrior {
  kNeutral,        // the estimator's prior toward neutral
  kLabelGaussian,  // LabelGaussianPrior of the training samples
  kLabelMixture,   // LabelMixturePrior of the training samples
};

// The joint read of a no-neutral image (docs/history/unseen-faces.md, sixth round):
// one hypothesis per expression category of the stranger shape model, the
// image's PEPs measured against the neutral that category implies and the
// shape's log posterior of the category, aligned with the samples.
struct JointHypotheses {
  std::string category;  // canonical (CanonicalCategory)
  std::vector<PepObservation> observations;
  std::vector<double> log_posterior;
};

struct SubjectDisjointOptions {
  EvaluationPrior prior = EvaluationPrior::kNeutral;
  // Non-empty (prior kLabelMixture only): each held-out image is read under
  // every hypothesis h whose category the PAD category prior has: PAD fitted
  // to h's PEPs under that category's Gaussian alone, scored by the fit's
  // objective (PEP residuals + the category's prior term, -log w_k + 1/2
  // log|Sigma_k|) minus joint_shape_weight x h's shape log posterior; the
  // estimate is the best-scoring hypothesis's PAD (joint_soft: the
  // score-weighted mean), its sigmas the score-weighted spread of the
  // hypotheses about it plus their own.
  std::vector<JointHypotheses> joint;
  double joint_shape_weight = 1.0;
  bool joint_soft = false;
  // Ridge on the quadratic coefficients (FitPep): empty, none; one value,
  // that ridge; several, ChooseQuadraticRidge per held-out subject on its
  // training subjects.
  std::vector<double> ridge_candidates;
  // Train every held-out subject's model with category PEP offsets
  // (TrainWithPaperProtocol's category_pep_offsets, from the training
  // subjects only); used by the category prior (kLabelMixture). (The nested
  // ridge choice, ChooseQuadraticRidge, trains without them.)
  bool category_pep_offsets = false;
  // A poser s times as strong (an amplitude test; 1: as measured): each
  // held-out observation becomes observation + (s - 1) x the sample's own
  // PEPs (PadPepSample::peps, measured against the person's neutral),
  // clamped to [-1, 1] as a measurement is (confidences unchanged). With
  // the database's own PEPs as the observations that is s x the PEPs; with
  // observations measured otherwise (a stranger's neutral) the expression
  // is scaled and the neutral's error kept. Training is untouched. Needs
  // > 0; not with joint.
  double test_pep_scale = 1.0;
};

// N(mean, covariance + 1e-4 I) of the samples' PAD labels (>= 2 samples).
PadPrior LabelGaussianPrior(const std::vector<PadPepSample>& samples);
// One component per expression label of the samples (ordered by label):
// weight = its share of the samples, mean and covariance (+ 1e-4 I) of its
// PAD labels (a label with one sample: covariance 1e-4 I). Needs >= 1 sample.
PadPriorMixture LabelMixturePrior(const std::vector<PadPepSample>& samples);

// The estimate of `obs` by `estimator` under `prior`, built from `train`'s
// labels for the label priors.
PadEstimate EstimateWithPrior(const PadEstimator& estimator, const PepObservation& obs,
                              EvaluationPrior prior, const std::vector<PadPepSample>& train);

// The nested choice of the ridge on the quadratic coefficients: for each
// candidate (>= 0), leave one subject of `samples` out at a time, train on the
// others (TrainWithPaperProtocol with that ridge), estimate the left-out
// subject's images from `observations` under `prior` (built from the others'
// labels); the score is the mean over P, A and D of the Pearson correlation
// of the pooled estimates with the labels. Returns the candidate with the
// highest score (the first of equal ones) and every score, in candidate
// order. Needs >= 3 subjects and at least one candidate.
struct RidgeChoice {
  double ridge = 0.0;
  std::vector<double> scores;
};
Expected<RidgeChoice> ChooseQuadraticRidge(const std::vector<PadPepSample>& samples,
                                           const std::vector<PepObservation>& observations,
                                           ModelOrder order, const EstimatorOptions& estimator_options,
                                           EvaluationPrior prior, const std::vector<double>& candidates);

// `observations[i]` are the measured PEPs (with confidences) of samples[i];
// samples need subject and label. Fails when a subject cannot be held out
// (the others do not support the protocol) or the sizes differ.
Expected<SubjectDisjointResult> EvaluateSubjectDisjoint(
    const std::vector<PadPepSample>& samples, const std::vector<PepObservation>& observations,
    ModelOrder order, const EstimatorOptions& estimator_options,
    const SubjectDisjointOptions& options = {});

}  // namespace padface::inverse
