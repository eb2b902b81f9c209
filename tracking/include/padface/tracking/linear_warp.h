// LinearWarp: single pixels of the image cv::warpAffine would make, computed
// only where they are read.
//
// cv::warpAffine(gray, dst, m, cv::Size(cols, rows), cv::INTER_LINEAR,
// cv::BORDER_REPLICATE) computes every pixel of dst; the shape predictor
// reads a few thousand of the crop's 147,456 (a 384 x 384 crop). At(x, y)
// is dst(y, x), bit for bit, computed the way OpenCV 4.6 computes it: the
// transform inverted as warpAffine inverts it, each destination pixel's
// source position in fixed point (1/1024 px, rounded to 1/32 px), and the
// bilinear blend of the four source pixels (coordinates clamped to the image,
// BORDER_REPLICATE) with 15-bit integer weights, rounded. LinearWarp.*
// (tests/linear_warp_test.cc) compares every pixel with cv::warpAffine's,
// so an OpenCV that computes otherwise fails that test, not silently the
// landmarks.
//
// Thread-safety: a LinearWarp holds a reference to `gray` (which must outlive
// it and not change) and is immutable after construction; At() may be
// called from several threads at once.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>

namespace padface::tracking {

class LinearWarp {
 public:
  // `gray`: 8-bit, one channel, not empty; `m`: the forward transform
  // (source -> destination), as given to cv::warpAffine without
  // WARP_INVERSE_MAP; cols, rows >= 1.
  LinearWarp(const cv::Mat& gray, const cv::Matx23d& m, int cols, int rows);

  int cols() const { return cols_; }
  int rows() const { return rows_; }
  // dst(y, x) for 0 <= x < cols(), 0 <= y < rows().
  uint8_t At(int x, int y) const;

 private:
  const cv::Mat& gray_;
  double inv_[6];  // destination -> source, as cv::warpAffine inverts m
  int cols_, rows_;
};

}  // namespace padface::tracking
