#pragma once
// The stages of MeasurePeps (pep_measure.h), internal to padface_tracking
// and its tests: each takes what it needs and writes only its own outputs,
// so that it can be tested on its own.
#include <array>
#include <optional>

#include "padface/tracking/pep_measure.h"

namespace padface::tracking::internal {

// 1a. The current head-frame landmarks `c` brought back to the neutral's
// view: each point through the local inverse of the neutral's projection at
// `pose` relative to the pose the neutral was seen in (the head template's
// depths; perspective at the pose's distance). nullopt where that
// projection is degenerate (the caller keeps `c`).
std::optional<Landmarks68> PoseCorrectedLandmarks(const Landmarks68& c, const NeutralFace& neutral,
                                                  const HeadPose& pose);

// 1b. Without a pose: the vertical scale that undoes a nod's
// foreshortening, the neutral's nose-base depth over the current one,
// clamped to [0.6, 1.6]; 1 when either is degenerate.
double ForeshorteningScale(const Landmarks68& c, const Landmarks68& neutral_hf);

// 1c. The lower inner lip points (65, 66, 67) raised where the image says
// the mouth is closed (PepMeasureOptions::lips_from_image): each gap to the
// upper inner point above (63, 62, 61) becomes gap - w * max(0, gap -
// (neutral gap + lips.apart_hf)), w = lips.closed_confidence; heights in
// the head frame (`c`, after step 1). Returns how far the centre point 66
// was raised (head-frame units).
double CapInnerLipGap(const LipsApart& lips, const NeutralFace& neutral, Landmarks68* c);

// 2. The in-plane FAPs at the FDPs with a dlib counterpart: the current
// FDP's displacement from the neutral's along the FAP's direction, in the
// neutral's FAPU. Writes only those FAPs.
void ObserveFaps(const Landmarks68& c, const NeutralFace& neutral, Faps* observed);

// 3. The PEPs the templates solve (all but gaze and pout) from the
// observed FAPs: ridge-regularised weighted least squares over the template
// matrix (rows weighted by unit / landmark noise). Writes only those PEPs.
void SolveTemplatePeps(const Faps& observed, const Fapu& fapu, const PepFapTemplates& templates,
                       double ridge, Peps* raw);

// 4. Gaze from the pupils: per eye FAPs 23-26 and PEPs 2.2, 2.3 (the pupil's
// offset in the eye against the neutral's, as an eyeball rotation);
// returns the confidences {right, left} (the pupil's, times the lid
// opening squared, times 0.7 without a neutral pupil).
std::array<double, 2> MeasureGaze(const PupilPair& pupils_px, const HeadFrameTransform& t,
                                  double vertical_scale, const Landmarks68& c_view,
                                  const Landmarks68& c, const NeutralFace& neutral,
                                  const PepFapTemplates& templates, const PepMeasureOptions& o,
                                  Faps* observed, Peps* raw);

// 5. The lip pout proxy 3.3 (FAPs 16, 17) from the change of the visible
// lip height.
void MeasurePout(const Landmarks68& c, const NeutralFace& neutral,
                 const PepFapTemplates& templates, const PepMeasureOptions& o, Faps* observed,
                 Peps* raw);

// 6. The observation: values clamped to [-1, 1] and confidences (the
// landmarks' and the neutral's (not the neutral's blanket confidence when
// its uncertainty is carried per PEP), each PEP's observability, the pose, the
// side turned away, a value past 1.5 halved, the neutral's uncertainty);
// a non-finite raw value becomes 0 with confidence 0 (in `raw` too).
PepObservation ObservationOf(Peps* raw, const std::array<double, 2>& gaze_conf,
                             const PepMeasureExtras& extras, const NeutralFace& neutral,
                             const PepFapTemplates& templates, const PepMeasureOptions& o);

}  // namespace padface::tracking::internal
