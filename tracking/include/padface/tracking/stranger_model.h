#pragma once
// The learned stranger neutral: a linear-Gaussian shape model of head-frame
// landmarks (schema "padface.stranger_neutral", models/stranger_neutral.json)
// that separates who the face is from what it is doing.
//
// WHAT IT REPRESENTS. A face shape x (the 68 landmarks in the head frame of
// pep_measure.h: origin between the eye centres, unit = eye-centre distance,
// flattened to 136 numbers x0 y0 x1 y1 ...) is modelled as
//     x = mu + i + e + n,
//   i ~ N(0, C_id)   identity: the person's neutral minus the mean neutral,
//                    learned from the neutral faces of many people;
//   e ~ N(0, C_ex)   expression: the displacement from that person's own
//                    neutral, learned from expressive-minus-neutral pairs
//                    (zero-mean: a face may be neutral or any expression);
//   n ~ N(0, s^2 I)  landmark noise (the spread of one person's neutral
//                    photos around their mean, floored at the detector's
//                    error on a new face: StrangerTrainOptions).
// C_id and C_ex are stored as principal components (136-vectors with their
// variances) plus an isotropic remainder. The person's neutral given the
// mean xbar of frames carrying n_eff independent expressions is the
// posterior mean of mu + i (the fit with the expression part regularised):
//     neutral = mu + C_id (C_id + C_ex / n_eff + s^2 I)^-1 (xbar - mu).
// One frame is n_eff = 1. The expression part of a frame relative to a
// neutral, e = x - neutral, has the energy (1/K) sum_k (u_k . e)^2 /
// (lambda_k + s^2) over the K expression components (u_k, lambda_k): about 1
// for a typical expression, near 0 for a calm face.
// THREAD SAFETY: a StrangerNeutralModel is an immutable value once made.

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "padface/core/landmarks.h"
#include "padface/core/status.h"

namespace padface::tracking {

constexpr int kShapeDims = 2 * kLandmarkCount;  // 136

// One principal direction of a covariance: a unit 136-vector and its variance.
struct ShapeComponent {
  std::vector<double> direction;  // kShapeDims, unit length
  double variance = 0;            // > 0, head-frame units^2
};

// A covariance as components plus variance_floor * I.
struct ShapeCovariance {
  std::vector<ShapeComponent> components;
  double variance_floor = 0;  // > 0
};

// One expression category of the mixture expression prior: its mean
// displacement from the person's neutral (kShapeDims; the neutral category's
// is zero) and its prior weight (> 0).
struct ExpressionCategory {
  std::string name;
  double weight = 1.0;
  std::vector<double> mean;
};

// One category's reading of a face (StrangerNeutralModel::NeutralHypotheses):
// the neutral the face implies if it shows that category, and how likely the
// shape makes the category.
struct NeutralHypothesis {
  std::string category;
  double log_posterior = 0;  // log P(category | shape), normalised over the categories
  Landmarks68 neutral_hf{};
};

// NeutralUncertainty's defaults: the components explaining this much of
// the posterior's trace, at most this many.
inline constexpr double kNeutralUncertaintyKept = 0.99;
inline constexpr int kNeutralUncertaintyMaxComponents = 40;

struct StrangerNeutralModel {
  std::string description;
  Landmarks68 mean_hf{};
  ShapeCovariance identity;
  ShapeCovariance expression;
  // Optional: the expression prior as a mixture over categories (ANG, ...,
  // NEU), e | k ~ N(m_k, C_w), with C_w the pooled within-category spread
  // (`within`). When present, PredictNeutral conditions the expression part
  // on the category: neutral = mu + C_id S^-1 (xbar - mu - sum_k r_k m_k),
  // S = C_id + C_w / n_eff + s^2 I, r_k the posterior probability of category
  // k given xbar (weight_k N(xbar - mu - m_k; 0, S)), and NeutralUncertainty
  // uses C_w for C_ex. Empty: the single zero-mean Gaussian C_ex (above).
  std::vector<ExpressionCategory> categories;
  ShapeCovariance within;
  // How far the mixture is trusted, lambda in [0, 1] (with categories only):
  // the expected category mean taken off is lambda sum_k r_k m_k, and the
  // expression spread in S (and in NeutralUncertainty) is
  // lambda C_w + (1 - lambda) C_ex. 1: the mixture as above; 0: the single
  // Gaussian C_ex (the categories only weigh nothing). Files without the
  // field mean 1 (the mixture as first shipped).
  double mixture_strength = 1.0;
  // PredictNeutral / NeutralHypotheses read the face and its mirror image
  // (MirrorShape) and average the two, mirrored back: a model learned from
  // unmirrored faces is not exactly mirror-symmetric, the average is (README
  // "Unseen faces", sixth round). NeutralEstimator applies it to stills only
  // (NeutralEstimator::Observe). Files without the field: false.
  bool mirror_average = false;
  double noise_sd = 0;  // > 0, head-frame units
  // What it was learned from, e.g. {"london: 102 neutral, 102 expressive", ...}.
  std::vector<std::string> sources;

  // neutral = mu + C_id (C_id + C_ex / n_eff + s^2 I)^-1 (xbar - mu);
  // requires n_eff >= 1 (checked). See the file comment.
  Landmarks68 PredictNeutral(const Landmarks68& mean_shape_hf, double n_eff = 1.0) const;
  // The joint read's hypotheses (docs/history/unseen-faces.md, sixth round): for
  // each category k of the mixture, neutral_k = mu + C_id S^-1 (xbar - mu -
  // m_k), S = C_id + C_w / n_eff + s^2 I (the category's own spread, not
  // tempered), with log P(k | xbar) from weight_k N(xbar - mu - m_k; 0, S).
  // Empty without categories. Requires n_eff >= 1 (checked).
  std::vector<NeutralHypothesis> NeutralHypotheses(const Landmarks68& mean_shape_hf,
                                                   double n_eff = 1.0) const;
  // NeutralHypotheses without mirror_average.
  std::vector<NeutralHypothesis> HypothesesOne(const Landmarks68& mean_shape_hf, double n_eff) const;
  // PredictNeutral without mirror_average.
  Landmarks68 PredictOne(const Landmarks68& mean_shape_hf, double n_eff = 1.0) const;
  // How uncertain that neutral is: the posterior covariance of mu + i given
  // the frames, C_id - C_id (C_id + C_ex / n_eff + s^2 I)^-1 C_id (it does
  // not depend on the shapes), as its principal components, largest first,
  // until `kept` of its trace is explained (at most max_components).
  // Identity-ambiguous directions (e.g. brow slant, mouth-corner height:
  // people differ in them as much as expressions move them) keep most of
  // their identity variance; rigid ones (eye corners, nose) almost none.
  // Requires n_eff >= 1, kept in (0, 1], max_components >= 1 (checked).
  std::vector<ShapeComponent> NeutralUncertainty(
      double n_eff = 1.0, double kept = kNeutralUncertaintyKept,
      int max_components = kNeutralUncertaintyMaxComponents) const;
  // The expression energy of `shape_hf` relative to `neutral_hf` (above).
  double ExpressionEnergy(const Landmarks68& shape_hf, const Landmarks68& neutral_hf) const;
  // The same for many shapes (one factorisation).
  std::vector<double> ExpressionEnergies(const std::vector<Landmarks68>& shapes_hf,
                                         const Landmarks68& neutral_hf) const;
};

// The clip neutral (issue 13, thirteenth round: `analyze`'s two-pass read):
// the model's posterior of the one identity behind all of a clip's frames,
// each frame its own expression. The model per frame t (head frame, d_t =
// x_t - mu):
//     d_t = i + o_t + a + b_t + n,
//   i    the identity, N(0, C_id), shared by every frame;
//   o_t  the frame's category offset, lambda sum_k r_tk m_k (the tempered
//        mixture's, r_tk the frame's category responsibilities given the
//        identity so far; zero without categories);
//   a    the part of the expression the whole clip holds (a smile kept
//        throughout), shared; b_t the part that changes from look to look.
//        Along each principal direction u_j of the expression spread E of
//        PredictOne (those whose variance l_j exceeds the landmark noise
//        s^2: elsewhere the clip cannot tell its frames apart, and they are
//        taken as shared, no gain claimed), l_j splits into rho_j l_j shared
//        and (1 - rho_j) l_j per look, 1 - rho_j the clip's own frame-to-
//        frame variance along u_j (less s^2) over l_j, clamped to [0, 1];
//   b_t  heavy tailed (a Student-t expression, nu degrees of freedom): a
//        frame of expression energy E_t (ExpressionEnergy, K components)
//        about the current neutral weighs w_t = (nu + K) / (nu + K E_t), so
//        calm frames weigh more and expressive ones less;
//   n    landmark noise s^2 I, not averaged over frames (the floor is a new
//        face's systematic detector error).
// Given the weights and offsets the identity is linear-Gaussian: with ybar
// the w-weighted mean of d_t - o_t and W = max(1, min(T, (T / N) sum w_t))
// effective independent looks (T = the looks the clip's duration holds, N
// frames), the clip-mean expression's covariance is
// Sigma = E + sum_j (g_j - 1) l_j u_j u_j', g_j = rho_j + (1 - rho_j) / W, and
//     neutral = mu + C_id S^-1 ybar,  cov = C_id - C_id S^-1 C_id,
//     S = C_id + Sigma + s^2 I.
// Two hypotheses about the shared part, mixed by their evidence N(ybar; 0,
// S): H1 as above, and H0 "the clip holds no expression" (a = 0: every
// direction per look, g_j = 1 / W), of prior probability the neutral
// category's share of the mixture's weights (0 without categories); the
// neutral is the posterior-weighted mean of the two, its covariance their
// mixture's (within plus between). So a calm clip converges to the
// person's own neutral and one held smile stays a single-frame read.
// The weights, offsets, shared fractions and the hypotheses' posterior are
// re-estimated given that neutral until it moves less than `tolerance`
// (alternating, from the single-frame prediction of the frames' median).
// One frame, or a clip holding one expression (rho = 1) with H0 unlikely,
// gives the single-frame posterior (NeutralUncertainty(1)); varied frames
// shrink it where they vary.
struct ClipNeutralOptions {
  double looks = 1;            // T >= 1: independent looks in the clip
  double student_nu = 4;       // > 0: the expression's degrees of freedom
  int max_iterations = 30;     // >= 1
  double tolerance = 1e-7;     // RMS landmark move (head-frame units) to stop
};
struct ClipNeutralPosterior {
  Landmarks68 neutral_hf{};
  // The posterior covariance of the neutral, as NeutralUncertainty's
  // components (kNeutralUncertaintyKept, kNeutralUncertaintyMaxComponents).
  std::vector<ShapeComponent> uncertainty;
  double effective_looks = 1;       // W
  std::vector<double> shared;       // rho_j per expression direction u_j (H1)
  double mean_weight = 1;           // mean w_t
  double held_neutral = 0;          // the posterior probability of H0
  int iterations = 0;
};

// A StrangerNeutralModel with its dense 136 x 136 matrices made once: C_id,
// the expression spread and the factorisation of C_id + spread + s^2 I
// (n_eff = 1), which the model's own PredictOne / NeutralUncertainty rebuild
// from the components at every call (the causal neutral re-estimates up to
// every frame: docs/history/speed.md, session 13). The same
// operations in the same order, so the same bits as the model's methods
// (tests/stranger_neutral_test.cc). NeutralUncertainty(1) is computed once,
// on first use.
// THREAD SAFETY: immutable once made (the one-time result is guarded by a
// once flag): one solver may be shared by any number of threads.
class StrangerNeutralSolver {
 public:
  explicit StrangerNeutralSolver(std::shared_ptr<const StrangerNeutralModel> model);
  ~StrangerNeutralSolver();
  StrangerNeutralSolver(const StrangerNeutralSolver&) = delete;
  StrangerNeutralSolver& operator=(const StrangerNeutralSolver&) = delete;

  const StrangerNeutralModel& model() const { return *model_; }
  // As the model's methods of the same names (requirements checked alike).
  Landmarks68 PredictNeutral(const Landmarks68& mean_shape_hf, double n_eff = 1.0) const;
  Landmarks68 PredictOne(const Landmarks68& mean_shape_hf, double n_eff = 1.0) const;
  std::vector<ShapeComponent> NeutralUncertainty(
      double n_eff = 1.0, double kept = kNeutralUncertaintyKept,
      int max_components = kNeutralUncertaintyMaxComponents) const;
  // The clip neutral of `frames_hf` (not empty; see ClipNeutralOptions).
  // Checks its options.
  ClipNeutralPosterior ClipPosterior(const std::vector<Landmarks68>& frames_hf,
                                     const ClipNeutralOptions& options = {}) const;

 private:
  struct Impl;
  std::shared_ptr<const StrangerNeutralModel> model_;
  std::unique_ptr<const Impl> impl_;
  mutable std::once_flag uncertainty_1_once_;
  mutable std::vector<ShapeComponent> uncertainty_1_;  // NeutralUncertainty(1) with the defaults
};

// A face shape for training: which collection and person it is, whether it
// is that person's neutral, and for an expressive one its category (the
// expression prior weights every category equally, so that a collection of
// many smiles does not make "expression" mean "smile").
struct ShapeSample {
  std::string set;       // e.g. "jaffe", "london"
  std::string subject;   // unique within the set
  std::string name;      // image name, for messages
  bool neutral = false;
  std::string category;  // expressive: the category (e.g. "HAP"); ignored for neutral
  Landmarks68 landmarks_hf{};
};

struct StrangerTrainOptions {
  // Principal components kept: until this share of the variance is
  // explained, at most max_components; the rest is the isotropic floor.
  double variance_kept = 0.98;
  int max_identity_components = 30;
  int max_expression_components = 24;
  // Lower bound of the landmark noise (head-frame units). The repeated
  // neutrals measure only how one person's photos of one session spread
  // (0.0083 on London + Canada); a new face from another camera, resolution
  // and detector run is off the model by more (dlib's landmarks on a
  // 360-line video, low-resolution photos, a shape the linear model does not
  // span), and a noise too small makes the prediction take that error for
  // identity or expression. 0.02 (about 1 px at 50 px between the eye
  // centres) from the no-neutral figures of docs/history/unseen-faces.md, third
  // round (sweep 0.0083-0.025 on JAFFE, London and CREMA-D).
  double min_noise_sd = 0.02;
  // Weight of the neutral category in the expression prior relative to one
  // expressive category (1: a face is neutral as often as each expression).
  double neutral_category_weight = 1.0;
  // Also learn the category mixture expression prior (categories, within).
  // On by default since the fifth round: models/stranger_neutral.json is the
  // tempered mixture (strength below; docs/history/unseen-faces.md, fifth round);
  // false trains the single Gaussian of rounds 1-4.
  bool category_mixture = true;
  // The mixture's strength written to the model (mixture_strength above), in
  // [0, 1]. 0.25: of 0.25 / 0.5 / 0.75 / 1 on the no-neutral figures (README,
  // "Unseen faces", fourth round), the one that won JAFFE, London and
  // CREMA-D together; 1 reads JAFFE best but loses CREMA-D and London.
  double mixture_strength = 0.25;
  // Write mirror_average = true into the model: the neutral read from the
  // face and from its mirror image, averaged (docs/history/unseen-faces.md, sixth
  // round: JAFFE no-neutral P 0.76 -> 0.81 with the category prior).
  bool mirror_average = true;
};

// Learns the model from `samples`: per person (set + subject) the mean of
// their neutral shapes is their neutral; identity = the spread of those
// neutrals; expression = every expressive shape of a person with a neutral
// minus that neutral; noise = the RMS spread of a person's repeated neutral
// shapes around their mean (floored). Needs >= 10 persons with a neutral and
// >= 10 expressive shapes of such persons; fails naming what is short.
Expected<StrangerNeutralModel> TrainStrangerNeutral(const std::vector<ShapeSample>& samples,
                                                    const StrangerTrainOptions& options = {});

// The head-frame shape mirrored left to right: x -> -x, iBUG-68 left/right
// points swapped.
Landmarks68 MirrorShape(const Landmarks68& shape_hf);

// Versioned JSON; every malformed field named.
Expected<StrangerNeutralModel> ParseStrangerNeutralModel(const std::string& json_text,
                                                         const std::string& origin);
Expected<StrangerNeutralModel> LoadStrangerNeutralModel(const std::string& path);
std::string ToJson(const StrangerNeutralModel& model);
// models/stranger_neutral.json, compiled in.
const StrangerNeutralModel& DefaultStrangerNeutralModel();

// Shape samples as CSV (set, subject, image, neutral, category, x0, y0, ...,
// x67, y67), the cache `padface neutral shapes` writes and `padface neutral
// train` reads.
std::string FormatShapeSamplesCsv(const std::vector<ShapeSample>& samples);
Expected<std::vector<ShapeSample>> ParseShapeSamplesCsv(const std::string& text,
                                                        const std::string& origin);

}  // namespace padface::tracking
