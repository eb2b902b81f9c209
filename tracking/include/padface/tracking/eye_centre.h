#pragma once
// Pupil centres by Timm & Barth (2011), "means of gradients" (reference
// section 6): in each eye region the centre c maximising
//   (1/N) sum_i w_c * max(0, d_i(c) . g_i)^2
// over the unit image gradients g_i above a dynamic threshold, with d_i(c)
// the unit vector from c to gradient location i and w_c the smoothed,
// inverted intensity (the pupil is dark). Candidates are restricted to the
// eye's landmark polygon (36-41 / 42-47), which replaces eyeLike's border
// flood fill.
// THREAD SAFETY: pure function.

#include <opencv2/core/mat.hpp>

#include "padface/core/landmarks.h"
#include "padface/tracking/pep_measure.h"

namespace padface::tracking {

struct EyeCentreOptions {
  int fast_width_px = 50;            // eye region resampled to this width (eyeLike: 50)
  double gradient_threshold = 50.0;  // dynamic threshold factor (eyeLike: 50)
  int weight_blur_px = 5;            // Gaussian blur of the weight image (eyeLike: 5)
  double pad_eye_widths = 0.2;       // region padding around the eye corners
};

// Pupil centres of both eyes in image pixels, with a confidence each from
// the eye's opening and the objective's peak prominence (0 when the eye is
// closed or the region leaves the image). `gray` is 8-bit single channel.
PupilPair FindPupils(const cv::Mat& gray, const Landmarks68& landmarks_px,
                     const EyeCentreOptions& options = {});

}  // namespace padface::tracking
