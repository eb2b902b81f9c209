// LinearWarp: every pixel against cv::warpAffine's (INTER_LINEAR,
// BORDER_REPLICATE) for the tracker's crops and general affine maps, inside
// and across the image's borders; and the shape predictor on a LinearWarp
// against the predictor on the warped crop (the same landmarks).
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "padface/capture/frame_source.h"
#include "padface/tracking/face_tracker.h"
#include "padface/tracking/linear_warp.h"
#include "padface/tracking/shape_model.h"
#include "test_support.h"

namespace padface {
using tracking::LinearWarp;
using tracking::PixelRect;
using tracking::ShapeModel;
namespace {

// The tracker's crop transform: scale s, rotation by -roll, the point
// (cx, cy) to the centre of an n x n crop.
cv::Matx23d CropTransform(double s, double roll, double cx, double cy, int n) {
  const double c = std::cos(roll), sn = std::sin(roll), qc = n / 2.0;
  cv::Matx23d m(s * c, s * sn, 0, -s * sn, s * c, 0);
  m(0, 2) = qc - (m(0, 0) * cx + m(0, 1) * cy);
  m(1, 2) = qc - (m(1, 0) * cx + m(1, 1) * cy);
  return m;
}

struct Compared {
  long pixels = 0, differing = 0, outside = 0;  // outside: source position off the image
};

void CompareAll(const cv::Mat& gray, const cv::Matx23d& m, int cols, int rows, Compared* c) {
  cv::Mat want;
  cv::warpAffine(gray, want, m, cv::Size(cols, rows), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  const LinearWarp got(gray, m, cols, rows);
  cv::Matx23d inv;
  cv::invertAffineTransform(m, inv);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      ++c->pixels;
      if (got.At(x, y) != want.at<uint8_t>(y, x)) ++c->differing;
      const double sx = inv(0, 0) * x + inv(0, 1) * y + inv(0, 2);
      const double sy = inv(1, 0) * x + inv(1, 1) * y + inv(1, 2);
      if (sx < 0 || sy < 0 || sx > gray.cols - 1 || sy > gray.rows - 1) ++c->outside;
    }
  }
}

TEST(LinearWarp, EveryPixelEqualsWarpAffine) {
  std::mt19937 rng(18);
  std::uniform_real_distribution<double> u(0, 1);
  cv::Mat noise(240, 320, CV_8UC1), smooth(97, 131, CV_8UC1), tiny(3, 2, CV_8UC1);
  cv::randu(noise, 0, 256);
  for (int y = 0; y < smooth.rows; ++y)
    for (int x = 0; x < smooth.cols; ++x)
      smooth.at<uint8_t>(y, x) = static_cast<uint8_t>(127.5 + 127.5 * std::sin(0.11 * x + 0.07 * y * y / 10));
  cv::randu(tiny, 0, 256);
  Compared c;
  for (const cv::Mat* img : {&noise, &smooth, &tiny}) {
    for (int k = 0; k < 40; ++k) {
      // The tracker's enlargements (s >= 1), any roll, centres inside the
      // image and off its edges; destination sizes of the tracker's crop
      // (384) and odd small ones.
      const double s = 1.0 + 3.0 * u(rng), roll = (u(rng) - 0.5) * 1.4;
      const double cx = (u(rng) * 1.4 - 0.2) * img->cols, cy = (u(rng) * 1.4 - 0.2) * img->rows;
      const int n = k % 4 == 0 ? 384 : 1 + static_cast<int>(u(rng) * 90);
      CompareAll(*img, CropTransform(s, roll, cx, cy, n), n, k % 3 == 0 ? n + 7 : n, &c);
      // A general affine map (shear, shrinking too).
      const cv::Matx23d g(0.3 + 2.5 * u(rng), u(rng) - 0.5, 40 * (u(rng) - 0.5), u(rng) - 0.5,
                          0.3 + 2.5 * u(rng), 40 * (u(rng) - 0.5));
      CompareAll(*img, g, 64, 48, &c);
    }
  }
  std::printf("%ld pixels compared with cv::warpAffine's (%ld from off the image), %ld differ\n",
              c.pixels, c.outside, c.differing);
  EXPECT_GT(c.pixels, 1000000);
  EXPECT_GT(c.outside, 10000);  // the border rule was exercised
  EXPECT_EQ(c.differing, 0);
}

TEST(LinearWarp, PredictorReadsTheSameLandmarksAsOnTheWarpedCrop) {
  PADFACE_REQUIRE_DATA_PATH(clip, "videos/crema-d/1001_DFA_HAP_XX.flv");
  auto model = ShapeModel::Shared(tracking::kDefaultShapeModelPath);
  ASSERT_TRUE(model.ok()) << model.error().message;
  auto src = capture::OpenFrameSource(clip);
  ASSERT_TRUE(src.ok()) << src.error().message;
  auto tracker = tracking::FaceTracker::Create();
  ASSERT_TRUE(tracker.ok()) << tracker.error().message;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  int compared = 0, differing = 0, frames = 0;
  std::optional<tracking::FaceBox> face;
  while (frames < 20) {
    auto f = (*src)->Next();
    if (!f || !f->has_value()) break;
    cv::Mat gray;
    cv::cvtColor((**f).image_bgr, gray, cv::COLOR_BGR2GRAY);
    if (!face) {
      const auto dets = tracker->Detect(gray);
      ASSERT_FALSE(dets.empty());
      face = dets.front().box;
    }
    ++frames;
    for (int k = 0; k < 8; ++k) {
      // As the tracker crops: the box 256 px wide in a 384 x 384 crop,
      // rolled, shifted (k == 7: half off the frame).
      const double w = face->width * (1 + 0.3 * (u(rng) - 0.5));
      const double s = 256.0 / w, roll = k == 0 ? 0.0 : (u(rng) - 0.5) * 0.8;
      const double cx = face->cx() + (k == 7 ? face->cx() + 0.4 * w : 0.2 * w * (u(rng) - 0.5));
      const double cy = face->cy() + 0.2 * w * (u(rng) - 0.5);
      const int n = 384;
      const cv::Matx23d m = CropTransform(s, roll, cx, cy, n);
      cv::Mat crop;
      cv::warpAffine(gray, crop, m, cv::Size(n, n), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      const long half_h = std::lround(face->height * s / 2);
      const PixelRect r{192 - 128, 192 - half_h, 192 + 128 - 1, 192 + half_h - 1};
      const Landmarks68 want = (*model)->Predict(crop, r);
      const Landmarks68 got = (*model)->Predict(LinearWarp(gray, m, n, n), r);
      ++compared;
      for (int i = 0; i < kLandmarkCount; ++i) {
        if (got[i].x != want[i].x || got[i].y != want[i].y) {
          ++differing;
          break;
        }
      }
    }
  }
  std::printf("%d predictions on a LinearWarp compared with the warped crop's, %d differ\n",
              compared, differing);
  EXPECT_EQ(compared, 160);
  EXPECT_EQ(differing, 0);
}

}  // namespace
}  // namespace padface
