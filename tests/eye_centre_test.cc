// Pupil centres (tracking/eye_centre.h): the vectorised objective has the
// scalar loop's bits, and the search finds a dark iris where it is.
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "padface/tracking/eye_centre.h"

namespace padface {
namespace {

using tracking::internal::EyeGradient;
using tracking::internal::EyeObjective;

bool SameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

TEST(EyeCentre, VectorisedObjectiveHasTheScalarBits) {
#if defined(__x86_64__) || defined(__i386__)
  if (!__builtin_cpu_supports("avx")) GTEST_SKIP() << "no AVX: both calls run the scalar loop";
#else
  GTEST_SKIP() << "not x86: both calls run the scalar loop";
#endif
  std::mt19937 rng(18);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int compared = 0, nonzero = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int cols = 4 + static_cast<int>(unit(rng) * 60), rows = 4 + static_cast<int>(unit(rng) * 40);
    // Masks: a convex polygon as FindPupils makes, or scattered pixels (rows
    // with gaps and single pixels), or every pixel.
    cv::Mat mask = cv::Mat::zeros(rows, cols, CV_8U);
    const int kind = trial % 3;
    if (kind == 0) {
      std::vector<cv::Point> poly;
      const double cx = cols / 2.0, cy = rows / 2.0;
      for (int i = 0; i < 6; ++i) {
        const double a = i * M_PI / 3 + unit(rng) * 0.3;
        poly.emplace_back(static_cast<int>(cx + std::cos(a) * cx * (0.5 + 0.5 * unit(rng))),
                          static_cast<int>(cy + std::sin(a) * cy * (0.5 + 0.5 * unit(rng))));
      }
      cv::fillConvexPoly(mask, poly, cv::Scalar(255));
    } else if (kind == 1) {
      for (int y = 0; y < rows; ++y)
        for (int x = 0; x < cols; ++x) mask.at<uchar>(y, x) = unit(rng) < 0.3 ? 255 : 0;
    } else {
      mask.setTo(255);
    }
    cv::Mat weight(rows, cols, CV_64F);
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < cols; ++x) weight.at<double>(y, x) = 255.0 * unit(rng);
    // Gradients at pixel positions (so some sit on a candidate: d = 0) with
    // unit directions, a few axis-aligned (d . g exactly 0 for some).
    std::vector<EyeGradient> grads;
    const int n = static_cast<int>(unit(rng) * 400);
    for (int i = 0; i < n; ++i) {
      const double a = i % 7 == 0 ? (i % 4) * M_PI / 2 : unit(rng) * 2 * M_PI;
      grads.push_back({std::floor(unit(rng) * cols), std::floor(unit(rng) * rows), std::cos(a),
                       std::sin(a)});
    }
    const cv::Mat scalar = EyeObjective(grads, mask, weight, false);
    const cv::Mat vectorised = EyeObjective(grads, mask, weight, true);
    ASSERT_TRUE(SameBits(scalar, vectorised)) << "trial " << trial << ", " << cols << " x " << rows
                                              << ", " << n << " gradients";
    ++compared;
    nonzero += cv::countNonZero(scalar);
  }
  EXPECT_EQ(compared, 300);
  EXPECT_GT(nonzero, 10000);  // the comparison saw real sums, not just zeros
}

// A dark iris disc on a light eye region: the centre found within a pixel
// of the disc's, in both eyes; the disc moved, the centre follows.
TEST(EyeCentre, FindsTheDarkIrisDisc) {
  for (const double shift : {-6.0, 0.0, 5.0}) {
    cv::Mat gray(200, 300, CV_8U, cv::Scalar(200));
    Landmarks68 l{};
    const double eye_cx[2] = {100, 200}, cy = 100, half_w = 25, half_h = 11;
    for (int e = 0; e < 2; ++e) {
      const int first = e == 0 ? 36 : 42;
      const double cx = eye_cx[e];
      // Corners, then upper lid (two points) and lower lid (two points), as dlib orders them.
      l[first] = {cx - half_w, cy};
      l[first + 1] = {cx - half_w / 3, cy - half_h};
      l[first + 2] = {cx + half_w / 3, cy - half_h};
      l[first + 3] = {cx + half_w, cy};
      l[first + 4] = {cx + half_w / 3, cy + half_h};
      l[first + 5] = {cx - half_w / 3, cy + half_h};
      cv::circle(gray, cv::Point(static_cast<int>(cx + shift), static_cast<int>(cy)), 8,
                 cv::Scalar(30), cv::FILLED, cv::LINE_AA);
    }
    cv::GaussianBlur(gray, gray, cv::Size(3, 3), 0);
    const tracking::PupilPair p = tracking::FindPupils(gray, l);
    EXPECT_NEAR(p.right.x, eye_cx[0] + shift, 1.5) << shift;
    EXPECT_NEAR(p.right.y, cy, 1.5) << shift;
    EXPECT_NEAR(p.left.x, eye_cx[1] + shift, 1.5) << shift;
    EXPECT_NEAR(p.left.y, cy, 1.5) << shift;
    EXPECT_GT(p.right_confidence, 0.0);
    EXPECT_GT(p.left_confidence, 0.0);
  }
}

}  // namespace
}  // namespace padface
