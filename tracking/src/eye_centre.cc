// Timm & Barth eye-centre localisation (see eye_centre.h).
#include "padface/tracking/eye_centre.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

namespace padface::tracking {
namespace {

// The scalar objective, the reference: at every candidate the in-order
// sum over the gradients of max(0, d . g)^2.
void ObjectiveScalar(const std::vector<internal::EyeGradient>& grads, const cv::Mat& mask,
                     const cv::Mat& weight, cv::Mat& obj) {
  for (int y = 0; y < mask.rows; ++y) {
    const uchar* mrow = mask.ptr<uchar>(y);
    double* orow = obj.ptr<double>(y);
    const double* wrow = weight.ptr<double>(y);
    for (int x = 0; x < mask.cols; ++x) {
      if (!mrow[x]) continue;
      double sum = 0;
      for (const internal::EyeGradient& g : grads) {
        const double dx = g.x - x, dy = g.y - y;
        // Only gradients pointing away from (x, y) count (dot > 0): the
        // sign is the numerator's (n > 0), so the others are skipped before
        // the square root and division. dx = dy = 0 (n = 0) has a zero
        // numerator and is skipped too. The same terms in the same order,
        // so the same sum to the last bit.
        const double num = dx * g.gx + dy * g.gy;
        if (!(num > 0)) continue;
        const double n = std::sqrt(dx * dx + dy * dy);
        const double dot = num / n;
        sum += dot * dot;
      }
      orow[x] = wrow[x] * sum / grads.size();
    }
  }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PADFACE_EYE_OBJECTIVE_AVX 1
// The same objective, four candidates of a row per AVX instruction (one
// lane each), the gradients in the scalar loop's order. Each lane does the
// scalar loop's operations on the same operands (multiply, multiply, add;
// no fused multiply-add: eye_centre.cc is built with -ffp-contract=off,
// tracking/CMakeLists.txt, so neither loop is contracted), so every term has the scalar
// bits; a term the scalar loop skips (d . g <= 0, or d = 0 where 0 / 0 is
// NaN) is masked to +0.0, and adding +0.0 to a sum that starts at +0.0 and
// only grows by non-negative terms leaves it bit for bit as it was. So the
// same sums, without the skip's unpredictable branch, four square roots and
// divisions at a time.
__attribute__((target("avx"))) void ObjectiveAvx(const std::vector<internal::EyeGradient>& grads,
                                                 const cv::Mat& mask, const cv::Mat& weight,
                                                 cv::Mat& obj) {
  const size_t ng = grads.size();
  std::vector<double> px(ng), py(ng), ux(ng), uy(ng);
  for (size_t i = 0; i < ng; ++i) {
    px[i] = grads[i].x;
    py[i] = grads[i].y;
    ux[i] = grads[i].gx;
    uy[i] = grads[i].gy;
  }
  const __m256d zero = _mm256_setzero_pd();
  alignas(32) double sums[4];
  for (int y = 0; y < mask.rows; ++y) {
    const uchar* mrow = mask.ptr<uchar>(y);
    double* orow = obj.ptr<double>(y);
    const double* wrow = weight.ptr<double>(y);
    int first = 0, last = mask.cols - 1;
    while (first < mask.cols && !mrow[first]) ++first;
    while (last >= first && !mrow[last]) --last;
    for (int x0 = first; x0 <= last; x0 += 4) {
      const __m256d xs = _mm256_set_pd(x0 + 3, x0 + 2, x0 + 1, x0);
      __m256d sum = zero;
      for (size_t i = 0; i < ng; ++i) {
        const double dy = py[i] - y;
        const __m256d dx = _mm256_sub_pd(_mm256_set1_pd(px[i]), xs);
        const __m256d num =
            _mm256_add_pd(_mm256_mul_pd(dx, _mm256_set1_pd(ux[i])), _mm256_set1_pd(dy * uy[i]));
        const __m256d n =
            _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_set1_pd(dy * dy)));
        const __m256d dot = _mm256_div_pd(num, n);
        const __m256d pos = _mm256_cmp_pd(num, zero, _CMP_GT_OQ);
        sum = _mm256_add_pd(sum, _mm256_and_pd(pos, _mm256_mul_pd(dot, dot)));
      }
      _mm256_store_pd(sums, sum);
      for (int l = 0; l < 4 && x0 + l <= last; ++l) {
        const int x = x0 + l;
        if (mrow[x]) orow[x] = wrow[x] * sums[l] / grads.size();
      }
    }
  }
}
#endif

struct EyeResult {
  Point2 centre_px;
  double confidence = 0;
};

EyeResult FindOne(const cv::Mat& gray, const Landmarks68& l, int first,
                  const EyeCentreOptions& o) {
  EyeResult res;
  const Point2 a = l[first], b = l[first + 3];  // corners
  const double w = std::hypot(b.x - a.x, b.y - a.y);
  res.centre_px = {(a.x + b.x) / 2, (a.y + b.y) / 2};
  if (w < 6) return res;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int i = first; i < first + 6; ++i) {
    x0 = std::min(x0, l[i].x); x1 = std::max(x1, l[i].x);
    y0 = std::min(y0, l[i].y); y1 = std::max(y1, l[i].y);
  }
  const double pad = o.pad_eye_widths * w;
  const double cy = (y0 + y1) / 2;
  const double half_h = std::max((y1 - y0) / 2 + pad, 0.3 * w);
  cv::Rect roi(static_cast<int>(std::floor(x0 - pad)), static_cast<int>(std::floor(cy - half_h)),
               static_cast<int>(std::ceil(x1 - x0 + 2 * pad)), static_cast<int>(std::ceil(2 * half_h)));
  if ((roi & cv::Rect(0, 0, gray.cols, gray.rows)) != roi || roi.width < 4 || roi.height < 4) {
    return res;
  }
  const double s = static_cast<double>(o.fast_width_px) / roi.width;
  cv::Mat eye;
  cv::resize(gray(roi), eye, cv::Size(o.fast_width_px, std::max(4, static_cast<int>(std::lround(roi.height * s)))),
             0, 0, cv::INTER_AREA);
  eye.convertTo(eye, CV_64F);
  const int rows = eye.rows, cols = eye.cols;

  // Candidate mask: inside the eye polygon (slightly shrunk toward its centre).
  std::vector<cv::Point> poly;
  const double pcx = (x0 + x1) / 2, pcy = cy;
  for (int i = first; i < first + 6; ++i) {
    const double px = pcx + 0.9 * (l[i].x - pcx), py = pcy + 0.9 * (l[i].y - pcy);
    poly.emplace_back(static_cast<int>(std::lround((px - roi.x) * s)),
                      static_cast<int>(std::lround((py - roi.y) * s)));
  }
  cv::Mat mask = cv::Mat::zeros(rows, cols, CV_8U);
  cv::fillConvexPoly(mask, poly, cv::Scalar(255));
  if (cv::countNonZero(mask) < 4) return res;

  // Central-difference gradients.
  cv::Mat gx(rows, cols, CV_64F), gy(rows, cols, CV_64F);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const int xl = std::max(0, x - 1), xr = std::min(cols - 1, x + 1);
      const int yu = std::max(0, y - 1), yd = std::min(rows - 1, y + 1);
      gx.at<double>(y, x) = (eye.at<double>(y, xr) - eye.at<double>(y, xl)) / std::max(1, xr - xl);
      gy.at<double>(y, x) = (eye.at<double>(yd, x) - eye.at<double>(yu, x)) / std::max(1, yd - yu);
    }
  }
  cv::Mat mag;
  cv::magnitude(gx, gy, mag);
  cv::Scalar mean, sd;
  cv::meanStdDev(mag, mean, sd);
  const double thresh = o.gradient_threshold * sd[0] / std::sqrt(rows * cols) + mean[0];
  std::vector<internal::EyeGradient> grads;
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const double m = mag.at<double>(y, x);
      if (m > thresh && m > 1e-9) grads.push_back({double(x), double(y), gx.at<double>(y, x) / m, gy.at<double>(y, x) / m});
    }
  }
  if (grads.size() < 5) return res;
  cv::Mat weight;
  const int k = o.weight_blur_px | 1;
  cv::GaussianBlur(eye, weight, cv::Size(k, k), 0, 0);
  weight = 255.0 - weight;

  const cv::Mat obj = internal::EyeObjective(grads, mask, weight);
  double maxv = 0;
  cv::Point maxp;
  cv::minMaxLoc(obj, nullptr, &maxv, nullptr, &maxp, mask);
  if (maxv <= 0) return res;
  // Sub-pixel: weighted centroid of the 3x3 neighbourhood.
  double sx = 0, sy = 0, sw = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = maxp.x + dx, y = maxp.y + dy;
      if (x < 0 || y < 0 || x >= cols || y >= rows || !mask.at<uchar>(y, x)) continue;
      const double v = obj.at<double>(y, x);
      sx += v * x; sy += v * y; sw += v;
    }
  }
  const double bx = sw > 0 ? sx / sw : maxp.x, by = sw > 0 ? sy / sw : maxp.y;
  res.centre_px = {roi.x + (bx + 0.5) / s - 0.5, roi.y + (by + 0.5) / s - 0.5};
  // Prominence of the peak over the mean of the candidate region.
  const double mean_obj = cv::mean(obj, mask)[0];
  const double prominence = mean_obj > 0 ? maxv / mean_obj - 1.0 : 0.0;
  res.confidence = std::min(1.0, std::max(0.0, prominence / 0.5));
  return res;
}

}  // namespace

namespace internal {

cv::Mat EyeObjective(const std::vector<EyeGradient>& grads, const cv::Mat& mask,
                     const cv::Mat& weight, bool vectorised) {
  PADFACE_CHECK(mask.type() == CV_8UC1 && weight.type() == CV_64FC1 && mask.size() == weight.size(),
                "EyeObjective: an 8-bit mask and a double weight image of one size");
  cv::Mat obj = cv::Mat::zeros(mask.rows, mask.cols, CV_64F);
  if (grads.empty()) return obj;
#ifdef PADFACE_EYE_OBJECTIVE_AVX
  static const bool avx = __builtin_cpu_supports("avx");
  if (vectorised && avx) {
    ObjectiveAvx(grads, mask, weight, obj);
    return obj;
  }
#else
  (void)vectorised;
#endif
  ObjectiveScalar(grads, mask, weight, obj);
  return obj;
}

}  // namespace internal

PupilPair FindPupils(const cv::Mat& gray, const Landmarks68& l, const EyeCentreOptions& o) {
  PADFACE_CHECK(gray.type() == CV_8UC1, "FindPupils needs an 8-bit single-channel image");
  PupilPair p;
  const EyeResult r = FindOne(gray, l, 36, o);
  const EyeResult lf = FindOne(gray, l, 42, o);
  p.right = r.centre_px;
  p.right_confidence = r.confidence;
  p.left = lf.centre_px;
  p.left_confidence = lf.confidence;
  return p;
}

}  // namespace padface::tracking
