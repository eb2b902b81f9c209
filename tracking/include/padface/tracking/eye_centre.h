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

#include <vector>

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

namespace internal {

// One image gradient of an eye region above the threshold: its position in
// the resampled region's pixels and its unit direction.
struct EyeGradient {
  double x, y, gx, gy;
};

// The objective at every candidate (mask != 0): weight(c) times the sum over
// `grads`, in their order, of max(0, d_i(c) . g_i)^2, divided by their
// number; 0 elsewhere. CV_64F, the mask's size. `vectorised` (where the CPU
// has AVX) computes four candidates at once with the same operations in the
// same order, so the same bits as the scalar loop (vectorised = false;
// tested on 300 random regions; the six CREMA-D clips' outputs were
// compared byte for byte when it was written). Compiled with
// -ffp-contract=off (tracking/CMakeLists.txt) so no FMA breaks that.
cv::Mat EyeObjective(const std::vector<EyeGradient>& grads, const cv::Mat& mask,
                     const cv::Mat& weight, bool vectorised = true);

}  // namespace internal

}  // namespace padface::tracking
