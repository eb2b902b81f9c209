// LinearWarp (see the header): OpenCV 4.6's warpAffine with INTER_LINEAR and
// BORDER_REPLICATE for one destination pixel. This file is compiled without
// -mfma (not in tracking/CMakeLists.txt's AVX2 list): a fused multiply-add
// would round the source positions differently from OpenCV's build.
#include "padface/tracking/linear_warp.h"

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "padface/core/status.h"

namespace padface::tracking {
namespace {
constexpr int kAbBits = 10;                        // MAX(10, INTER_BITS)
constexpr int kAbScale = 1 << kAbBits;             // 1024
constexpr int kInterBits = 5;                      // cv::INTER_BITS
constexpr int kTab = 1 << kInterBits;              // cv::INTER_TAB_SIZE
constexpr int kRoundDelta = kAbScale / kTab / 2;   // warpAffine's round_delta for INTER_LINEAR
constexpr int kCoefBits = 15;                      // cv::INTER_REMAP_COEF_BITS
static_assert(cv::INTER_BITS == kInterBits && cv::INTER_TAB_SIZE == kTab);
}  // namespace

LinearWarp::LinearWarp(const cv::Mat& gray, const cv::Matx23d& m, int cols, int rows)
    : gray_(gray), cols_(cols), rows_(rows) {
  PADFACE_CHECK(!gray.empty() && gray.type() == CV_8UC1 && cols >= 1 && rows >= 1,
                "LinearWarp needs an 8-bit grey image and a destination of at least 1 x 1");
  // cv::warpAffine's inversion of a forward transform, operation by operation.
  double* M = inv_;
  for (int k = 0; k < 6; ++k) M[k] = m.val[k];
  double D = M[0] * M[4] - M[1] * M[3];
  D = D != 0 ? 1. / D : 0;
  const double A11 = M[4] * D, A22 = M[0] * D;
  M[0] = A11;
  M[1] *= -D;
  M[3] *= -D;
  M[4] = A22;
  const double b1 = -M[0] * M[2] - M[1] * M[5];
  const double b2 = -M[3] * M[2] - M[4] * M[5];
  M[2] = b1;
  M[5] = b2;
}

uint8_t LinearWarp::At(int x, int y) const {
  const double* M = inv_;
  // The row's start (X0, Y0) and the column's step (adelta, bdelta) as
  // warpAffine rounds them, then the position in 1/32 px.
  const int x0 = cv::saturate_cast<int>((M[1] * y + M[2]) * kAbScale) + kRoundDelta;
  const int y0 = cv::saturate_cast<int>((M[4] * y + M[5]) * kAbScale) + kRoundDelta;
  const int adelta = cv::saturate_cast<int>(M[0] * x * kAbScale);
  const int bdelta = cv::saturate_cast<int>(M[3] * x * kAbScale);
  const int X = (x0 + adelta) >> (kAbBits - kInterBits);
  const int Y = (y0 + bdelta) >> (kAbBits - kInterBits);
  const int sx = cv::saturate_cast<short>(X >> kInterBits);
  const int sy = cv::saturate_cast<short>(Y >> kInterBits);
  const int fx = X & (kTab - 1), fy = Y & (kTab - 1);
  // remap's bilinear table for INTER_LINEAR: the products of the 1-D
  // weights (1 - f/32, f/32) times 2^15 are integers, so no entry is
  // adjusted to make the four sum to 2^15.
  const int w00 = (kTab - fy) * (kTab - fx) * (1 << (kCoefBits - 2 * kInterBits));
  const int w01 = (kTab - fy) * fx * (1 << (kCoefBits - 2 * kInterBits));
  const int w10 = fy * (kTab - fx) * (1 << (kCoefBits - 2 * kInterBits));
  const int w11 = fy * fx * (1 << (kCoefBits - 2 * kInterBits));
  // BORDER_REPLICATE: each of the four coordinates clamped to the image
  // (inside it this is remap's fast path, the same sum).
  const int w = gray_.cols, h = gray_.rows;
  const int cx0 = std::clamp(sx, 0, w - 1), cx1 = std::clamp(sx + 1, 0, w - 1);
  const int cy0 = std::clamp(sy, 0, h - 1), cy1 = std::clamp(sy + 1, 0, h - 1);
  const uint8_t* r0 = gray_.ptr<uint8_t>(cy0);
  const uint8_t* r1 = gray_.ptr<uint8_t>(cy1);
  const int sum = r0[cx0] * w00 + r0[cx1] * w01 + r1[cx0] * w10 + r1[cx1] * w11;
  return cv::saturate_cast<uint8_t>((sum + (1 << (kCoefBits - 1))) >> kCoefBits);
}

}  // namespace padface::tracking
