#pragma once
// How far apart the lips are, read from the image where dlib's inner-lip
// landmarks cannot be trusted (issue 14, session 16: on closed JAFFE mouths
// dlib puts the lower inner lip 66 in the middle of the lower lip, so the
// landmark gap 62-66 reads an open mouth).
//
// Method: three grey-level profiles between the outer lips, along the
// mouth's vertical axis (iBUG 51 -> 57) and at the two quarter points
// (50 -> 58, 52 -> 56), one sample a pixel, each sample the mean of three
// pixels across the profile (bilinear). On each profile the lips' own grey
// level is the profile's median (the median of its outer fifths when the
// median is itself cavity-dark against them: a mouth open wider than its
// lips are high). A sample is "not lip" when it is much darker (the mouth's
// cavity: < cavity_ratio x that level) or much brighter (teeth: >
// teeth_ratio x it, or brighter than teeth_over_skin x the skin above the
// upper lip, sampled at 0.2-0.4 of the lip height above 51 / 50 / 52: pale
// teeth behind pale lips, the avatar's; a glossy lower lip is brighter than
// the upper lip but not than the skin). The longest run of not-lip samples
// with lip on both sides (one lip-like sample inside a run bridged: a tooth
// gap, a reflection; a run reaching an end of the profile is skin past an
// outer lip landmark) is that profile's opening; a closed mouth shows only
// its seam (a run of a pixel or two), an open one its cavity and teeth. The
// estimate is the median of the three profiles, in eye-centre distances
// (the head frame's unit). About 3 x 3 x (lip height) + 27 pixels a frame
// (3-5 us on one core).
//
// How MeasurePeps uses it (PepMeasureOptions::lips_from_image): where the
// image says closed with confidence w (1 below closed_below, 0 above
// open_above, smoothstep between; the nine closed JAFFE mouths of session
// 16's table read 0.00-0.05 eye distances, wide open SU mouths 0.13-0.29),
// each lower inner lip point (65, 66, 67) is raised so that its gap to the
// upper inner point above it is at most the neutral's gap there plus the
// image's opening: gap' = gap - w * max(0, gap - (gap_neutral + apart)).
// Otherwise the landmarks stand. CompleteObservation computes it only with
// FaceObservationOptions::measure_lips, which the analyzer and db build set
// from the option (off: not computed).
// THREAD SAFETY: pure functions.

#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "padface/core/landmarks.h"
#include "padface/tracking/pep_measure.h"

namespace padface::tracking {

struct LipsApartOptions {
  double cavity_ratio = 0.4;  // darker than this x the lips' median: cavity
  double teeth_ratio = 1.6;   // brighter than this x the lips' median: teeth
  double teeth_over_skin = 1.1;  // or brighter than this x the skin above the lip
  // Confidence that the mouth is closed, from the estimate (eye distances):
  // 1 at or below closed_below, 0 at or above open_above.
  double closed_below = 0.05;
  double open_above = 0.08;
};


// One profile's opening in samples (pixels) of `profile` (outer upper lip
// to outer lower lip), by the rule above. Exposed for the tests.
// `skin`: the skin's grey above the upper lip (0: not used).
int LongestNotLipRun(const std::vector<double>& profile, const LipsApartOptions& options,
                     double skin = 0);

// `gray`: 8-bit, one channel, the frame of `landmarks_px`. nullopt when a
// profile leaves the image, the mouth is degenerate (outer lips within a
// pixel) or the eye centres coincide.
std::optional<LipsApart> MeasureLipsApart(const cv::Mat& gray, const Landmarks68& landmarks_px,
                                          const LipsApartOptions& options = {});

}  // namespace padface::tracking
