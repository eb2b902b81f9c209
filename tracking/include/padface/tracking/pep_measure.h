#pragma once
// PEP measurement from 2D landmarks: landmarks -> head frame -> MPEG-4 FDPs
// -> observed FAPs (in the neutral face's FAPU) -> the 18 PEPs.
//
// Pure functions on value types; no images, no OpenCV, no dlib (the one
// image cue, the lips' opening, is measured by the caller: lips_apart.h). The same
// function serves the tracker (landmarks from dlib) and the avatar checks
// (the avatar's landmarks projected to 2D).
//
// Frames and units:
//   *_px  image pixels, x right, y down (the producer's image).
//   *_hf  the HEAD FRAME: origin at the midpoint of the two eye centres (each
//         eye centre = midpoint of its two corners, iBUG 36/39 and 42/45),
//         x along the eye line toward the subject's LEFT (image right in a
//         non-mirrored frontal view), y UP (MPEG-4, reference 1.2), unit =
//         the distance between the two eye centres. This removes translation,
//         scale and roll.
//   FAP values are in the FAPU of the neutral face (Fapu measured in head-
//   frame units); PEPs are unitless in [-1, 1].
//
// How a PEP is measured (DESIGN.md section 2, paper Table 3):
//   1. Both the current and the neutral landmarks go to the head frame. With
//      a head pose (extras.pose), the neutral shape is lifted to 3D with the
//      depths of the project's head template (HeadTemplateMm), rotated by the
//      current yaw/pitch relative to the neutral's, projected and put in its
//      head frame (N'); each current point becomes n + A^-1 (c - N'), with A
//      the 2x2 map of in-plane face displacements to the posed view. This
//      removes what yaw and pitch do to the 2D shape (depth parallax and
//      foreshortening). Without a pose, the current face's vertical axis is
//      rescaled so that its eye-line-to-nose-base distance (iBUG 31-35)
//      equals the neutral's (first-order pitch foreshortening; yaw's is
//      undone by the eye-distance unit).
//      With PepMeasureOptions::lips_from_image and the image's lip opening
//      (extras.lips_apart, lips_apart.h), the lower inner lip points 65-67
//      are then raised where the image says the mouth is closed (stage 1c).
//   2. FDPs are read off the landmarks (reference section 2, FdpPoint()) and
//      each observable low-level FAP is its FDP's displacement from neutral
//      along the FAP's direction, in the FAP's unit (e.g. F33 = rise of 4.3 in
//      ENS; F19 = descent of 3.1 in IRISD; F53 = outward shift of 8.3 in MW).
//   3. The PEPs whose templates move observable FAPs (1.1, 1.2, 1.3, 2.1,
//      3.1, 3.2, 3.4, 4.1, 4.2) are the weighted least-squares solution of
//      observed FAPs = template matrix * PEPs, where the template matrix is
//      Eq. 1 of the paper: column p holds fmax_p at p's key FAP and
//      alpha_j * fmax_p at its other FAPs (the PepFapTemplates given). The
//      residuals are compared as head-frame distances, so each FAP counts by
//      how far it moves the face. This reproduces Table 3 (e.g. 3.1 from the
//      lip opening 8.1-8.2, 1.1 from the brow height) and separates the two
//      brow PEPs that share FAPs 31/33/35 (1.1 raises the brow, 1.3 tilts it),
//      and is exact for a face deformed by the templates themselves.
//   4. Gaze 2.2/2.3 (FAPs 23-26, AU): from pupil centres when given (Timm &
//      Barth, eye_centre.h): the pupil's offset from the eye-corner midpoint
//      relative to the neutral's, as an eyeball rotation asin(offset / R)
//      with R = eyeball_radius_eye_widths * eye width.
//   5. 3.3 (lip pout, FAPs 16/17, a depth movement): 2D sees it only through
//      the visible lip (vermilion) height, (8.1 - 2.2) + (2.3 - 8.2): a pout
//      rolls the lips outward and shows more of them, sipping in hides them.
//      Modelled as d(vermilion) = pout_vermilion_gain * (F16 + F17); low
//      confidence (a proxy; a pure z push on a frontal orthographic render
//      reads 0).
//   6. value = clamp(raw, -1, 1). confidence = landmark confidence * neutral
//      confidence (not when the neutral's uncertainty is carried per PEP:
//      PepMeasureOptions::carried_uncertainty_replaces_confidence)
//      * per-PEP observability * head-pose factor (falls with
//      |yaw| and |pitch|, more on the side turned away) * 0.5 when |raw| > 1.5.
// THREAD SAFETY: pure functions.

#include <array>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "padface/core/faps.h"
#include "padface/core/fapu.h"
#include "padface/core/landmarks.h"
#include "padface/core/model_files.h"
#include "padface/core/peps.h"
#include "padface/core/status.h"
#include "padface/tracking/head_pose.h"
#include "padface/tracking/stranger_model.h"

namespace padface::tracking {

// The similarity transform from image pixels to the head frame.
struct HeadFrameTransform {
  Point2 origin_px;      // eye-centre midpoint
  double roll_rad = 0;   // angle of the eye line in the image (image y down)
  double scale_px = 1;   // eye-centre distance in pixels
};

// Requires the eye centres to be distinct (checked).
HeadFrameTransform HeadFrameOf(const Landmarks68& landmarks_px);
Point2 ToHeadFrame(const HeadFrameTransform& t, Point2 p_px);
Point2 FromHeadFrame(const HeadFrameTransform& t, Point2 p_hf);
Landmarks68 ToHeadFrame(const HeadFrameTransform& t, const Landmarks68& landmarks_px);
inline Landmarks68 ToHeadFrame(const Landmarks68& landmarks_px) {
  return ToHeadFrame(HeadFrameOf(landmarks_px), landmarks_px);
}

// An MPEG-4 feature point from iBUG-68 landmarks (reference section 2): the
// mean of its landmark(s) (e.g. "3.1" = mean of 43, 44; "2.1" = 8). Returns
// nullopt for a code that has no dlib counterpart. Works in any frame.
std::optional<Point2> FdpPoint(const Landmarks68& landmarks, std::string_view code);
// The codes FdpPoint knows, in table order.
const std::vector<std::string_view>& FdpCodes();

// Pupil centres, subject's right and left eye, in the frame of the landmarks
// they go with; confidence in [0, 1] each (0: not found / eye closed).
struct PupilPair {
  Point2 right;
  Point2 left;
  double right_confidence = 0;
  double left_confidence = 0;
};

// The neutral face that PEPs are measured against.
struct NeutralFace {
  Landmarks68 landmarks_hf;            // head frame
  std::optional<PupilPair> pupils_hf;  // head frame, when known
  Fapu fapu;                           // head-frame units (eye distance = 1)
  double confidence = 1.0;             // trust in this neutral (stranger < 1)
  // Head pose the neutral shape was seen in, relative to the line of sight
  // (ViewYaw/ViewPitch; 0: frontal); MeasurePeps corrects for the current
  // pose relative to it.
  double yaw_rad = 0.0;
  double pitch_rad = 0.0;
  // How uncertain the neutral shape is (a predicted stranger neutral: the
  // shape model's posterior, StrangerNeutralModel::NeutralUncertainty), as
  // head-frame components; empty: known (given images, a calibration).
  std::vector<ShapeComponent> uncertainty_hf;
  // That uncertainty carried to the PEPs (NeutralPepSd): each PEP's standard
  // deviation from not knowing the neutral. MeasurePeps treats it as
  // measurement noise on top of the model's own (see
  // PepMeasureOptions::neutral_noise_reference_sd); when unset it computes
  // it from uncertainty_hf (80-odd measurements: callers measuring many
  // frames against one neutral set it once, as FaceAnalyzer does).
  std::optional<Peps> pep_sd;
  // With pep_sd: each left / right PEP's correlation with its mirror partner
  // (1.1L with 1.1R, ...) under the same uncertainty (0 for the unpaired
  // PEPs), NeutralPepSd's pair_correlation. One identity shape moves both
  // brows alike (measured on JAFFE, the stranger neutral's errors of the
  // pairs correlate 0.92-0.97), so the pair is not two independent
  // measurements of the neutral (PepMeasureOptions::
  // neutral_noise_pair_correlation).
  std::optional<Peps> pep_pair_correlation;
  // With pep_sd: every pair of PEPs' correlation under the same uncertainty
  // (NeutralPepSd's correlation), for PepMeasureOptions::
  // neutral_noise_full_covariance; unset: computed from uncertainty_hf.
  std::shared_ptr<const std::array<double, kPepCount * kPepCount>> pep_correlation;
};

// FAPU of a neutral face in head-frame units (reference 1.1): IRISD0 = mean
// upper-to-lower lid distance (3.1-3.3, 3.2-3.4), ES0 = pupil distance
// (eye-centre distance = 1 without pupils), ENS0 = eye line to 9.15, MNS0 =
// 9.15 to 2.2, MW0 = 8.3-8.4. Fails on a degenerate face (a distance <= 0).
Expected<Fapu> FapuOfNeutral(const Landmarks68& landmarks_hf,
                             const std::optional<PupilPair>& pupils_hf);

// A neutral face from one or more neutral shapes in the head frame (their
// per-coordinate median) and optional pupils. Fails on none or a degenerate
// face.
Expected<NeutralFace> MakeNeutralFace(const std::vector<Landmarks68>& landmarks_hf,
                                      const std::vector<PupilPair>& pupils_hf = {},
                                      double confidence = 1.0);
// Convenience: one neutral shape in pixels (e.g. a projected neutral avatar).
Expected<NeutralFace> NeutralFaceFromPixels(const Landmarks68& landmarks_px,
                                            const std::optional<PupilPair>& pupils_px = {});

struct PepMeasureOptions {
  // With a head pose: rotate the neutral shape (given the 3D template's
  // depths) into the current pose relative to the neutral's, measure the
  // displacement there and map it back to the frontal face plane.
  bool correct_pose = true;  // default on
  // Without a pose (or correct_pose off): rescale the current face's
  // vertical axis to the neutral's eye-to-nose-base distance.
  bool correct_foreshortening = true;  // default on
  // |yaw| and |pitch| at which every confidence has fallen to 0 (radians).
  double max_yaw_rad = 0.7;    // ~40 degrees
  double max_pitch_rad = 0.6;  // ~34 degrees
  // Eyeball radius as a fraction of the eye width (corner to corner):
  // ~12 mm / ~28 mm.
  double eyeball_radius_eye_widths = 0.43;
  // Visible lip-height change per unit of (F16 + F17), both in MNS.
  double pout_vermilion_gain = 0.5;
  // Observability of each PEP in 2D landmarks (multiplies its confidence).
  double gaze_observability = 0.8;           // horizontal; vertical gets 0.75x
  double pout_observability = 0.35;          // 3.3: a 2D proxy of a depth move
  double jaw_shift_observability = 0.6;      // 4.2: the chin contour is noisy
  // Ridge (relative to the normal matrix's trace) for the least squares.
  double ridge = 1e-9;
  // A PEP whose neutral is uncertain by sd_n (NeutralFace::pep_sd) has its
  // confidence multiplied by r^2 / (r^2 + sd_n^2), r = this: the weight of a
  // measurement whose noise variance grows from r^2 (the PAD model's typical
  // residual spread, 0.17-0.40 on JAFFE, median 0.27) to r^2 + sd_n^2 (for a
  // Gaussian loss, exactly the inverse-variance weight). 0: ignore pep_sd.
  double neutral_noise_reference_sd = 0.27;
  // Each PEP's own model residual spread sigma_i (the PAD-PEP model's
  // residual_sd, PadPepCoefficients::residual_sd), used in place of the single
  // reference above when set (and neutral_noise_reference_sd > 0, which still
  // switches the neutral's uncertainty on): conf *= sigma_i^2 / (sigma_i^2 +
  // sd_n^2). The estimator weighs PEP i by c_i / sigma_i^2 (E = sum 1/2 c_i
  // rho(r_i^2 / sigma_i^2), rho(s) ~ s near the fit), so the PEP's effective
  // variance becomes (sigma_i^2 + sd_n^2) / c_base: exactly the model's
  // residual variance plus the neutral's, the inverse-variance weight
  // (issue 13, twelfth round). Unset (the default): the single reference for
  // every PEP. The frame pipeline and `db build` set it from the model they
  // use (WithModelResidualReference) when asked (--neutral-noise-per-pep-
  // reference): measured, it did not clearly win (docs/history/unseen-faces.md,
  // twelfth round).
  std::optional<Peps> neutral_noise_reference_per_pep;
  // A left / right pair whose neutral errors correlate by rho (NeutralFace::
  // pep_pair_correlation) and which the PAD model moves alike carries, under
  // generalised least squares, the information 2 / (sigma^2 + (1 + rho)
  // sd_n^2) about PAD, not the 2 / (sigma^2 + sd_n^2) of two independent
  // PEPs: when on, each PEP of the pair is weighed with sd_n^2 (1 + rho) in
  // place of sd_n^2 (rho clamped to [-1, 1]). Off by default (issue 13,
  // twelfth round: it makes the sigmas honest, A inside 2 sigma 92 -> 95% on
  // JAFFE without a neutral, but the brows then pull less and JAFFE's
  // accuracy falls 61.5 -> 59.6%; docs/history/unseen-faces.md).
  bool neutral_noise_pair_correlation = false;
  // The stranger neutral's error weighed as one error (issue 13,
  // seventeenth round): a neutral whose uncertainty is carried (pep_sd or
  // uncertainty_hf, neutral_noise_reference_sd > 0) errs along its shape
  // components, and one component moves many PEPs together (measured on 172
  // held-out neutral faces: 1.1L with 1.1R 0.88, 1.1 with 1.3 +0.5-0.6, 1.1
  // with 1.2 -0.34..-0.46, ...), so the PEPs are not independent
  // measurements of PAD. When on, each PEP's confidence is today's (the
  // neutral's share in it from the reference above: conf = c_0 r^2 / (r^2 +
  // sd_n^2)), and the observation carries the correlated part
  // (PepObservation::correlated_noise: each PEP's neutral share sd_n^2 /
  // (r^2 + sd_n^2) of its noise variance, and the PEPs' correlation under
  // the neutral's uncertainty, NeutralPepSd's correlation, J Sigma J^T of
  // the model's landmark posterior): the inverse weighs the PEPs by the
  // inverse of the full covariance (generalised least squares, estimator.h
  // "Correlated noise"). Supersedes neutral_noise_pair_correlation (its
  // pairs are part of it). A known neutral (no uncertainty) is unchanged.
  // Off by default (docs/history/unseen-faces.md, seventeenth round).
  bool neutral_noise_full_covariance = false;
  // A neutral whose uncertainty is carried per PEP (above: pep_sd or
  // uncertainty_hf, with neutral_noise_reference_sd > 0) has already said
  // how far each PEP can be trusted, so its blanket NeutralFace::confidence
  // (0.7 for a stranger's neutral, StrangerNeutralOptions::neutral_confidence,
  // made for the hand-made prior that carries no uncertainty) is not applied
  // on top (issue 13, eleventh round: it weakened every stranger-measured PEP
  // by 0.7 a second time, and the category prior read the weakened
  // expressions as NEU). false: applied as before.
  bool carried_uncertainty_replaces_confidence = true;
  // Cap dlib's inner-lip gap where the image says the mouth is closed
  // (PepMeasureExtras::lips_apart, lips_apart.h; issue 14, session 16: dlib
  // puts the lower inner lip in the middle of a closed lower lip): each
  // lower inner lip point (65-67) is raised to at most the neutral's gap
  // plus the image's opening, by the image's closed confidence. Step 1c of
  // MeasurePeps, after the pose correction. Off by default (the shipped
  // models were trained on PEPs measured without it).
  bool lips_from_image = false;
};

// Each PEP's residual spread of `model` (PadPepCoefficients::residual_sd),
// for PepMeasureOptions::neutral_noise_reference_per_pep.
Peps ModelResidualSd(const PadPepModel& model);
// `o` with neutral_noise_reference_per_pep set from `model` (when `per_pep`;
// else cleared: the single reference for every PEP).
PepMeasureOptions WithModelResidualReference(PepMeasureOptions o, const PadPepModel& model,
                                             bool per_pep = true);

// The FAP numbers that step 2 measures from the landmarks (the in-plane
// translation FAPs of groups 2, 3, 4 and 8 at an FDP with a dlib
// counterpart), ascending. PepMeasurement::observed_faps holds them, plus
// gaze (23-26, with pupils) and the pout proxy (16, 17).
const std::vector<int>& ObservedFapNumbers();

// Everything MeasurePeps derives, for diagnostics and the avatar checks.
struct PepMeasurement {
  PepObservation observation;   // values clamped to [-1, 1] with confidences
  Peps raw;                     // unclamped values
  Faps observed_faps;           // FAPs measured from the landmarks (FAPU)
  Landmarks68 landmarks_hf;     // the current face in the head frame, after
                                // the foreshortening correction
  double vertical_scale = 1.0;  // the foreshortening correction applied
  bool pose_corrected = false;  // the pose correction was applied
  double inner_lip_raised = 0;  // step 1c: how far 66 was raised (head frame)
};

// The lips' opening read from the image (MeasureLipsApart, lips_apart.h):
// the three profiles' openings and their median, in eye-centre distances,
// and the confidence that the mouth is closed.
struct LipsApart {
  double centre = 0;             // 51 -> 57
  double right = 0;              // 50 -> 58 (the subject's right quarter)
  double left = 0;               // 52 -> 56
  double apart_hf = 0;           // median of the three
  double closed_confidence = 0;  // 1: closed for sure, 0: open or unsure
};

// Extra per-frame evidence; every field optional.
struct PepMeasureExtras {
  std::optional<PupilPair> pupils_px;  // same frame as the landmarks
  std::optional<HeadPose> pose;        // for the confidence (and nothing else)
  double landmark_confidence = 1.0;    // tracker's confidence in [0, 1]
  // The lips' opening read from the image (MeasureLipsApart, same frame);
  // used only with PepMeasureOptions::lips_from_image.
  std::optional<LipsApart> lips_apart;
};

// Measures all 18 PEPs of `landmarks_px` against `neutral` with the Fmax and
// alpha of `templates` (see the file comment). Requires a non-degenerate
// face (distinct eye centres) and a neutral made by the functions above.
PepMeasurement MeasurePeps(const Landmarks68& landmarks_px, const NeutralFace& neutral,
                           const PepFapTemplates& templates,
                           const PepMeasureExtras& extras = {},
                           const PepMeasureOptions& options = {});

// The PEP standard deviations that `uncertainty_hf` (head-frame components of
// the neutral's covariance) gives `neutral`: each component moves the
// neutral by +-1 sd, the neutral face itself is measured against it, and the
// per-PEP variances of the (raw, first-order) PEP changes add up. Gaze (the
// pupils are not part of the shape) gets 0.
// With `correlation`: every pair's correlation under the same uncertainty
// (row-major 18 x 18 in PepId order; the components' PEP changes g_k give
// the covariance sum_k g_k g_k^T, J Sigma J^T to first order; unit diagonal,
// 0 for a PEP with no sd), PepNoiseCorrelation::correlation.
Peps NeutralPepSd(const NeutralFace& neutral, const std::vector<ShapeComponent>& uncertainty_hf,
                  const PepFapTemplates& templates, const PepMeasureOptions& options = {},
                  Peps* pair_correlation = nullptr,
                  std::array<double, kPepCount * kPepCount>* correlation = nullptr);

// The 2D forward model of the measurement (for synthetic ground truth and
// tests): moves each FDP landmark of `neutral_px` by the in-plane FAPs of
// `faps` (the same FDP/direction table MeasurePeps reads, in the FAPU of
// `neutral`, i.e. of that face in the head frame) and carries the landmarks
// between FDPs along (brow 18/20/23/25 and lip 50/52 by their neighbours'
// mean, jaw 5-7/9-11 with the chin at 0.25/0.5/0.8). Depth FAPs (14, 16, 17)
// and the eyeballs are not represented.
Landmarks68 DisplaceLandmarks(const Landmarks68& neutral_px, const NeutralFace& neutral,
                              const Faps& faps);

}  // namespace padface::tracking
