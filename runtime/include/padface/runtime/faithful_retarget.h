#pragma once
// The faithful raw path of the avatar (issue 14, fifth round): the avatar
// shows what the performer's face does, landmark for landmark, instead of
// what the 18 PEPs keep of it.
//
// The PEP raw path (AvatarFapsOfMeasured) squeezes the ~40 low-level FAPs
// measured from the 68 landmarks into 13 observable PEPs (a least-squares
// fit to the Eq. 1 templates) and draws them back through the templates, the
// expressiveness gain and the PEP secondaries. What a face does outside the
// templates' span is lost or turned into something else (an asymmetric lip
// raise, one corner up, the upper lip raised with the lower one still, a lid
// that narrows without the brow moving: docs/history/expressive-avatar.md, fifth
// round). This path skips the PEPs for everything 2D landmarks see:
//
//   1. target: the face's observed FAPs (FrameAnalysis::observed_faps, the
//      landmark displacements from its own neutral in its own FAPU) for the
//      FAP numbers MeasurePeps observes (ObservedFapNumbers(): jaw, inner and
//      outer lip, lids, brows), times `gain`;
//   2. the avatar's FAPs for them are solved so that the same measurement,
//      run on the avatar's own projected landmarks against its resting face,
//      reads the target: a weighted least-squares solve (residuals as
//      head-frame distances) with the avatar's Jacobian (measured FAPs per
//      avatar FAP, central differences at the resting face, once in Create),
//      then `iterations` more steps on the residual read off the avatar (the
//      chord method: same Jacobian; the lip and lid contact is not linear;
//      a worse step is halved), then `relinearize` rounds of the same with
//      the Jacobian taken again at the solution so far (at rest the lips
//      touch, so the resting Jacobian misreads an open mouth: surprise's
//      upper lip came out ~330 MNS too low without it), a small ridge, F3
//      (the jaw) kept >= 0 (MPEG-4: the jaw cannot rise);
//   3. the FAPs landmarks cannot see (the cheek raise F41/F42, the nose
//      F61-F64, the pout F16/F17, gaze, the wrinkles they drive) come from
//      the measured PEPs as before (AvatarFapsOfMeasured, its values at the
//      observed FAP numbers dropped), so a smile still raises the cheeks.
//
// Both faces are measured against their own neutral in their own FAPU, so
// the transfer is the MPEG-4 one (displacements in FAPU) and is exact for
// landmarks: `residual_hf` of the result says how close the avatar's
// landmarks came (head-frame units: eye-centre distance 1).
// THREAD SAFETY: const methods are safe to call from several threads.

#include <vector>

#include <Eigen/Dense>

#include "padface/core/faps.h"
#include "padface/core/model_files.h"
#include "padface/core/peps.h"
#include "padface/core/status.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/tracking/pep_measure.h"

namespace padface::runtime {

struct FaithfulRetargetOptions {
  // Multiplies the observed displacements (1: the performer's own amplitude,
  // FAPU for FAPU). In (0, 4].
  double gain = 1.0;
  // Correction steps after the first solve (0: one linear solve).
  int iterations = 3;
  // Rounds after those steps with the Jacobian taken again at the solution
  // so far (each costs 2 x ~34 avatar reads, ~0.5 s). 0: the resting face's
  // Jacobian only (the live loop's cost).
  int relinearize = 0;
  // Ridge of the solve, relative to the mean diagonal of J^T J.
  double ridge = 1e-3;
};

struct FaithfulFaps {
  Faps faps;                 // the avatar's FAPs (its FAPU), rest face included
  double residual_hf = 0.0;  // RMS over the observed FAPs of (target - read) as
                             // head-frame distances, after the solve
  double target_hf = 0.0;    // RMS of the target itself (its size), same units
};

class FaithfulRetargeter {
 public:
  // `avatar` must outlive the retargeter. Fails on a bad option or a
  // degenerate avatar neutral.
  static Expected<FaithfulRetargeter> Create(const synth::Avatar& avatar, const PepFapTemplates& templates,
                                             const FaithfulRetargetOptions& options = {});

  // The avatar's FAPs for a face whose observed FAPs (against its neutral)
  // are `observed` and whose measured PEPs are `peps`.
  FaithfulFaps Retarget(const Faps& observed, const Peps& peps) const;

  // The FAPs the avatar's projected landmarks read for `faps`, measured as
  // a face is (MeasurePeps against the resting face).
  Faps Read(const Faps& faps) const;

  const std::vector<int>& observed_numbers() const { return numbers_; }
  const FaithfulRetargetOptions& options() const { return options_; }

 private:
  FaithfulRetargeter() = default;
  // d Read / d FAP at `at`, central differences over the observed FAPs.
  Eigen::MatrixXd JacobianAt(const Faps& at) const;
  const synth::Avatar* avatar_ = nullptr;
  PepFapTemplates templates_;
  FaithfulRetargetOptions options_;
  synth::CameraOptions camera_;
  tracking::NeutralFace neutral_;       // the avatar's resting face, measured
  std::vector<int> numbers_;  // ObservedFapNumbers()
  Eigen::VectorXd weight_;    // per observed FAP: its unit in head-frame distance
  Eigen::MatrixXd jacobian_;  // d read / d avatar FAP, at the resting face
};

}  // namespace padface::runtime
