#pragma once
// The neutral face every PEP is measured against, in three modes:
//   kGiven       a subject's neutral images (a database, `--neutral`), or the
//                result of a calibration window;
//   kCalibrating live use: "hold still, neutral" between BeginCalibration and
//                EndCalibration, which then switches to kGiven;
//   kStranger    nothing given: the neutral is estimated from the face seen
//                so far and a population prior (NeutralFacePrior), per head-
//                frame coordinate k:
//                  neutral_k = mu_k + g_k (m_k - mu_k),
//                  g_k = s_id_k^2 / (s_id_k^2 + s_expr_k^2 / n_eff),
//                where m_k is the median of the person's observed shapes,
//                mu_k the population mean shape vertically fitted to the
//                person's rigid landmarks (AlignRigid: face proportions),
//                s_id_k the spread of neutral faces across people that
//                remains after that fit (identity), s_expr_k the spread of expressive
//                faces around their own neutral, and n_eff = 1 +
//                observed_seconds / expression_time_constant_s the number of
//                effectively independent expressions seen. Rigid parts of the
//                face (eye corners, nose, face outline: small s_expr) take the
//                person's own shape at once; parts that expressions move
//                (mouth, brows, lids) stay near the population until a long
//                session has shown enough expressions for their median to be
//                neutral. A clip that holds one expression therefore does not
//                become "neutral" (the running-median failure), and the
//                person's identity (face proportions) is not read as an
//                expression (the population-average failure).
//   kStranger with a learned model (NeutralEstimator::Learned, the default
//                of the commands: StrangerNeutralModel, stranger_model.h):
//                the identity / expression shape model predicts the neutral
//                from the samples seen so far: a first neutral from their
//                median (as from one frame), then the calm_fraction of the
//                samples of least expression energy E relative to it, their
//                median xbar with n_eff = 1 + calm_seconds /
//                learned_time_constant_s, calm_seconds = the observed time
//                those samples stand for, each weighted exp(-E /
//                calm_energy): seconds of calm face make the person's own
//                shape the neutral, an expression held for long does not.
//                One frame (a still) is the single-frame prediction. The
//                two-pass offline reads use this estimator's state at the
//                clip's end (ClipEndState, CalmFramesNeutral: `analyze`'s
//                default since issue 13's fourteenth round) or
//                ClipPosteriorNeutral (the model's posterior given every
//                sample, the thirteenth round; `--clip-posterior`).
// Memory is bounded: at most max_samples shapes are kept; when full, every
// other one is dropped and the sampling interval doubles.
// Time is an input; Reset() returns to the initial mode.
// THREAD SAFETY: one thread per estimator.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "padface/core/landmarks.h"
#include "padface/core/status.h"
#include "padface/tracking/head_pose.h"
#include "padface/tracking/pep_measure.h"
#include "padface/tracking/stranger_model.h"

namespace padface::tracking {

// Population statistics of neutral faces in the head frame (schema
// "padface.neutral_face", models/neutral_face.json).
struct NeutralFacePrior {
  std::string description;
  Landmarks68 mean_hf{};
  std::array<Point2, kLandmarkCount> sd_identity{};    // per coordinate, > 0
  std::array<Point2, kLandmarkCount> sd_expression{};  // per coordinate, > 0
};
Expected<NeutralFacePrior> ParseNeutralFacePrior(const std::string& json_text,
                                                 const std::string& origin);
Expected<NeutralFacePrior> LoadNeutralFacePrior(const std::string& path);
std::string ToJson(const NeutralFacePrior& prior);
// The prior shipped in models/neutral_face.json, compiled in.
const NeutralFacePrior& DefaultNeutralFacePrior();

// The landmarks the estimator treats as identity-only (they do not move with
// expression): upper face outline 0, 1, 15, 16; nose 27-35; eye corners 36,
// 39, 42, 45.
const std::vector<int>& RigidLandmarks();
// The population shape stretched to a person's face proportions: the least-
// squares vertical scaling y' = a y about the eye line (head frame; x is
// fixed by the eye centres) taking the nose landmarks (27-35) of `from` onto those of `to`,
// applied to every landmark of `from`.
Landmarks68 AlignRigid(const Landmarks68& from, const Landmarks68& to);

// A person's neutral face as a profile file (`padface calibrate`, accepted by
// --neutral): schema "padface.neutral_profile", version 1, with the head-frame
// landmarks, the pupils when known, the pose it was seen in and where it came
// from. The FAPU are recomputed on load.
std::string NeutralProfileJson(const NeutralFace& face, const std::string& source);
Expected<NeutralFace> ParseNeutralProfile(const std::string& json_text, const std::string& origin);
Expected<NeutralFace> LoadNeutralProfile(const std::string& path);

// kGiven: the person's own neutral (images, a profile, a neutral clip, a
// finished calibration); kEstimated: a fixed neutral estimated from the
// clip itself (`analyze --two-pass`), used as a given one but not the
// person's own; kStranger: the learned stranger neutral, adapting.
enum class NeutralMode { kGiven, kCalibrating, kStranger, kEstimated };
const char* NeutralModeName(NeutralMode m);

struct StrangerNeutralOptions {
  double sample_interval_s = 0.1;             // one shape kept per interval (initially)
  int max_samples = 600;                      // bounded memory
  double expression_time_constant_s = 10.0;   // see the file comment (n_eff)
  double identity_sd_scale = 1.5;             // widens the prior's identity spread
  double max_abs_yaw_rad = 0.35;              // frames turned further are not used
  double max_abs_pitch_rad = 0.35;
  double min_confidence = 0.5;                // tracker confidence needed to use a frame
  // NeutralFace::confidence of a stranger's neutral (its pupils are the
  // median observed pupils: the usual gaze is taken as straight ahead).
  double neutral_confidence = 0.7;
  // Learned model only (see the file comment): the share of the samples of
  // least expression energy the neutral is taken from (1: all; measured on
  // the CREMA-D clips, smaller shares follow speech and read the happy clip
  // as unhappy), the seconds of calm face per independent look at the
  // person, and the expression energy that counts as calm (weight 1/e).
  double calm_fraction = 1.0;
  double learned_time_constant_s = 0.25;
  double calm_energy = 0.5;  // expression energy (stranger_model.h) of a "calm" face
  // Learned model only: the neutral carries the model's posterior
  // uncertainty (NeutralFace::uncertainty_hf, StrangerNeutralModel::
  // NeutralUncertainty at the current n_eff), so that the PEPs it leaves
  // ambiguous count as noisy measurements (pep_measure.h).
  bool neutral_uncertainty = true;
  // Learned model, ClipPosteriorNeutral only: the degrees of freedom of the
  // Student-t expression (ClipNeutralOptions::student_nu).
  double clip_student_nu = ClipNeutralOptions{}.student_nu;
};

class NeutralEstimator {
 public:
  static NeutralEstimator Given(NeutralFace face);
  // As Given, reporting NeutralMode::kEstimated.
  static NeutralEstimator Estimated(NeutralFace face);
  static NeutralEstimator Stranger(NeutralFacePrior prior, const StrangerNeutralOptions& o = {});
  static NeutralEstimator Learned(std::shared_ptr<const StrangerNeutralModel> model,
                                  const StrangerNeutralOptions& o = {});
  // The same with the model's solver made beforehand (shared by estimators).
  static NeutralEstimator Learned(std::shared_ptr<const StrangerNeutralSolver> solver,
                                  const StrangerNeutralOptions& o = {});
  // Learned(DefaultStrangerNeutralModel()): the commands' stranger default.
  static NeutralEstimator DefaultStranger(const StrangerNeutralOptions& o = {});

  // Starts collecting a calibration window (any mode); observations until
  // EndCalibration form the neutral. EndCalibration fails (and restores the
  // previous mode) with fewer than 3 usable frames.
  void BeginCalibration(double timestamp_s);
  Status EndCalibration(double timestamp_s);

  // Feeds one tracked frame (head-frame landmarks, isotropic, as from
  // ToHeadFrame). Frames with low confidence or a turned head are skipped.
  // `still`: the frame is a still image read alone (a photo, `db build`):
  // a learned model's mirror average (StrangerNeutralModel::mirror_average)
  // applies to stills only; video frames (not refined by the tracker's
  // mirrored predictions) are read without it (docs/history/unseen-faces.md, sixth
  // round: with it CREMA-D's neutral clip reads SAD).
  void Observe(double timestamp_s, const Landmarks68& landmarks_hf,
               const std::optional<PupilPair>& pupils_hf, const std::optional<HeadPose>& pose,
               double confidence, bool still = false);

  // The current neutral; nullopt while unknown (stranger before any usable
  // frame, or a calibration that has not produced one).
  const std::optional<NeutralFace>& Current() const { return current_; }
  NeutralMode mode() const { return mode_; }
  int samples() const { return static_cast<int>(samples_.size()); }
  // Learned model: the seconds of calm face behind the current neutral.
  double calm_seconds() const { return calm_seconds_; }
  // What `analyze`'s two-pass read (issue 13, fourteenth round) asks of the
  // causal estimator after it has seen the whole clip: its samples and each
  // one's own expression energy, from which runtime's
  // ClipShowsCalmAndExpressiveFace decides whether the clip showed calm face
  // and expression, and CalmFramesNeutral takes the calm ones. (The
  // estimate given every sample, its calm seconds and n_eff, are not asked:
  // where half a clip smiles that neutral takes in the smile; they were
  // rebuilt here once and read by no one.) Outside the stranger mode or
  // without a learned model: no energies.
  struct CausalState {
    int samples = 0;
    // Learned model: each sample's expression energy relative to its own
    // single-frame neutral (PredictOne at n_eff 1): how far the model reads
    // that one frame as an expression, whatever the clip's other frames.
    std::vector<double> own_energies;
  };
  CausalState ClipEndState() const;
  // Learned model: the neutral from the samples whose own expression energy
  // (CausalState::own_energies) is at most `max_own_energy`: the single-
  // frame prediction from their median at n_eff = 1 + their seconds /
  // learned_time_constant_s, with its uncertainty there. nullopt without a
  // learned model or without such a sample. `n_eff` (optional) gets it.
  // `own_energies` (optional): ClipEndState's, for the same samples, not
  // computed again.
  std::optional<NeutralFace> CalmFramesNeutral(double max_own_energy, double* n_eff = nullptr,
                                               const std::vector<double>* own_energies = nullptr) const;
  // The clip neutral (`analyze`'s two-pass read, issue 13's thirteenth
  // round): StrangerNeutralSolver::ClipPosterior of every sample kept so far
  // (the frames Observe used: tracked, near frontal), with looks = 1 +
  // observed seconds / learned_time_constant_s, as a stranger's neutral
  // face (the samples' pupils and pose, neutral_confidence) carrying the
  // posterior's uncertainty (with neutral_uncertainty). nullopt without a
  // learned model or without samples. `detail` (optional) gets the
  // posterior's figures.
  std::optional<NeutralFace> ClipPosteriorNeutral(ClipNeutralPosterior* detail = nullptr) const;
  // The learned shape model (Learned, DefaultStranger), else null.
  const StrangerNeutralModel* learned_model() const {
    return solver_ ? &solver_->model() : nullptr;
  }
  // Back to the state after construction.
  void Reset();

 private:
  NeutralEstimator() = default;
  void RebuildStranger();
  // still: the observation that triggers it is a still (the mirror average).
  void RebuildLearned(bool still);
  // The stranger's neutral from its shape, with the samples' pupils and pose.
  void SetStrangerNeutral(const Landmarks68& shape);
  std::optional<NeutralFace> StrangerFace(const Landmarks68& shape) const;

  NeutralMode mode_ = NeutralMode::kStranger;
  NeutralMode initial_mode_ = NeutralMode::kStranger;
  std::optional<NeutralFace> current_, initial_;
  std::optional<NeutralFacePrior> prior_;
  // The learned model with its dense matrices (shared: DefaultStranger's
  // is made once per process).
  std::shared_ptr<const StrangerNeutralSolver> solver_;
  StrangerNeutralOptions o_;
  // Stranger samples and calibration window.
  std::vector<Landmarks68> samples_;
  std::vector<PupilPair> pupil_samples_;
  std::vector<double> yaw_samples_, pitch_samples_;
  double interval_s_ = 0.1;
  double calm_seconds_ = 0;
  std::vector<ShapeComponent> uncertainty_;  // at uncertainty_n_eff_
  double uncertainty_n_eff_ = -1;
  double next_sample_t_ = -1e300;
  double first_t_ = 0, last_t_ = 0;
  bool has_t_ = false;
  std::vector<Landmarks68> calib_;
  std::vector<PupilPair> calib_pupils_;
  std::vector<double> calib_yaw_, calib_pitch_;
  NeutralMode mode_before_calib_ = NeutralMode::kStranger;
};

}  // namespace padface::tracking
