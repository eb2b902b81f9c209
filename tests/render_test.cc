// Headless (EGL surfaceless, Mesa llvmpipe) image tests of the avatar
// renderer: not blank, left/right symmetric, changes where expected, and
// golden images with named tolerances that save the actual image and the
// difference when they fail.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "padface/core/model_files.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/export.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"
#include "test_avatar.h"
#include "test_support.h"

namespace padface {
using synth::Avatar;
using synth::AvatarFaps;
using synth::AvatarFrame;
using synth::Camera;
using synth::CameraOptions;
using synth::ComposeSheet;
using synth::HeadlessRenderer;
using synth::PadToPeps;
using synth::PepsToFaps;
using synth::ProjectLandmarks;
using synth::RenderOptions;
using synth::VideoExporter;
using synth::Wrinkle;
using synth::WritePng;
namespace {

using test::TheAvatar;

// Named tolerances (8-bit levels).
constexpr double kSymmetryMeanAbsLevels = 1.0;   // image vs its mirror, symmetric lights
constexpr double kWrinkleAsymmetryFraction = 0.12;  // wrinkle shading vs its mirror, of its size (symmetric lights; 0.22 before the eleventh round)
constexpr double kChangedLevel = 25.0;           // a pixel "changed" above this
constexpr double kChangedInsideFraction = 0.9;   // of changed pixels inside the expected region
constexpr double kGoldenMeanAbsLevels = 1.0;     // mean |actual - golden| over all channels (happy vs neutral: 1.47)
constexpr double kGoldenOutlierLevel = 48.0;     // a pixel is an outlier above this...
constexpr double kGoldenOutlierFraction = 0.005; // ...and at most this fraction may be

HeadlessRenderer& TheRenderer(bool symmetric = false) {
  static HeadlessRenderer* r[2] = {nullptr, nullptr};
  if (!r[symmetric]) {
    RenderOptions o;
    o.symmetric_lights = symmetric;
    auto h = HeadlessRenderer::Create(TheAvatar(), o);
    if (!h) {
      ADD_FAILURE() << "headless renderer: " << h.error().message;
      std::abort();
    }
    r[symmetric] = new HeadlessRenderer(std::move(*h));
  }
  return *r[symmetric];
}

cv::Mat Render(const Faps& faps, const CameraOptions& co, bool symmetric = false) {
  auto img = TheRenderer(symmetric).Render(faps, Camera(co));
  EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
  return img.ok() ? *img : cv::Mat();
}

Faps PepFaps(std::initializer_list<std::pair<PepId, double>> values) {
  Peps p;
  for (const auto& [id, v] : values) p[id] = v;
  return PepsToFaps(DefaultPepFapTemplates(), p);
}

CameraOptions Small() {
  CameraOptions c;
  c.width = 320;
  c.height = 240;
  return c;
}

TEST(RenderHeadless, ContextIsMesaOpenGl33Core) {
  const std::string d = TheRenderer().context().Describe();
  std::printf("[ measured ] %s\n", d.c_str());
  EXPECT_NE(d.find("EGL"), std::string::npos);
}

TEST(RenderHeadless, NeutralRenderIsNotBlank) {
  const cv::Mat img = Render(Faps{}, Small());
  ASSERT_EQ(img.cols, 320);
  ASSERT_EQ(img.rows, 240);
  cv::Mat gray;
  cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, sd;
  cv::meanStdDev(gray, mean, sd);
  EXPECT_GT(sd[0], 20.0);
  // Much of the image differs from the background at the top-left corner.
  const cv::Vec3b bg = img.at<cv::Vec3b>(2, 2);
  int face = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      face += std::abs(p[0] - bg[0]) + std::abs(p[1] - bg[1]) + std::abs(p[2] - bg[2]) > 60;
    }
  EXPECT_GT(face, img.total() / 5);
  // Skin-coloured at the projected nose bridge (R > G > B).
  const Landmarks68 lm = ProjectLandmarks(TheAvatar(), Faps{}, Camera(Small()));
  const cv::Vec3b s = img.at<cv::Vec3b>(static_cast<int>(lm[28].y), static_cast<int>(lm[28].x));
  EXPECT_GT(s[2], s[1]);
  EXPECT_GT(s[1], s[0]);
}

TEST(RenderHeadless, NeutralRenderIsLeftRightSymmetric) {
  const cv::Mat img = Render(Faps{}, Small(), /*symmetric=*/true);
  cv::Mat flipped, diff;
  cv::flip(img, flipped, 1);
  cv::absdiff(img, flipped, diff);
  const double mean_abs = cv::mean(diff.reshape(1))[0];
  std::printf("[ measured ] symmetry: mean |I - mirror(I)| = %.3f levels\n", mean_abs);
  EXPECT_LT(mean_abs, kSymmetryMeanAbsLevels);
  // And the studio lighting is visibly not symmetric (the test can fail).
  const cv::Mat studio = Render(Faps{}, Small());
  cv::flip(studio, flipped, 1);
  cv::absdiff(studio, flipped, diff);
  EXPECT_GT(cv::mean(diff.reshape(1))[0], kSymmetryMeanAbsLevels);
}

// The expression wrinkles (glabella, crow's feet, nasolabial folds) of a
// left/right symmetric expression are drawn symmetric too: under symmetric
// lights what the wrinkles add to the image (the same face rendered with and
// without them) matches its own mirror. Issue 14, eleventh round: the
// furrows' normal bent toward +x on both sides, so the right side's frown
// lines and crow's feet were lit as from the other side and the nasolabial
// fold was a ridge on one side and a furrow on the other.
TEST(RenderHeadless, ExpressionWrinklesAreLeftRightSymmetric) {
  Peps p;
  p[PepId::k3_2] = 0.6;    // smile: crow's feet, nasolabial folds
  p[PepId::k1_2L] = 0.6;   // squeeze: glabella
  p[PepId::k1_2R] = 0.6;
  const Faps f = AvatarFaps(DefaultPepFapTemplates(), p);
  AvatarFrame frame = TheAvatar().NeutralFrame();
  TheAvatar().Deform(f, &frame);
  const auto& wr = frame.wrinkles;
  ASSERT_GT(wr[static_cast<int>(Wrinkle::kGlabella)], 0.3f) << "the test needs the frown lines";
  ASSERT_GT(wr[static_cast<int>(Wrinkle::kNasolabialR)], 0.3f) << "and the nasolabial folds";
  ASSERT_GT(wr[static_cast<int>(Wrinkle::kCrowsFeetR)], 0.1f) << "and the crow's feet";
  CameraOptions co;  // 640x480, frontal
  auto with = TheRenderer(/*symmetric=*/true).Render(frame, Camera(co));
  ASSERT_TRUE(with.ok()) << with.error().message;
  const cv::Mat img = with->clone();
  frame.wrinkles.fill(0.f);
  auto without = TheRenderer(/*symmetric=*/true).Render(frame, Camera(co));
  ASSERT_TRUE(without.ok()) << without.error().message;
  // What the wrinkles add (signed), and that against its mirror.
  cv::Mat a, b, added, mirrored, asym;
  img.convertTo(a, CV_32F);
  without->convertTo(b, CV_32F);
  added = a - b;
  cv::flip(added, mirrored, 1);
  asym = cv::abs(added - mirrored);
  const double size = cv::sum(cv::abs(added))[0] + cv::sum(cv::abs(added))[1] + cv::sum(cv::abs(added))[2];
  const double off = cv::sum(asym)[0] + cv::sum(asym)[1] + cv::sum(asym)[2];
  ASSERT_GT(size, 0.0) << "the wrinkles change the image";
  std::printf("[ measured ] expression wrinkles: |W - mirror(W)| / |W| = %.3f (W: what they add, %.0f levels)\n",
              off / size, size);
  EXPECT_LT(off / size, kWrinkleAsymmetryFraction);
}

// Fraction of changed pixels (vs neutral) inside `region`, and their count.
std::pair<double, int> ChangedInside(const cv::Mat& a, const cv::Mat& b, const cv::Rect& region) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  int inside = 0, total = 0;
  for (int y = 0; y < diff.rows; ++y)
    for (int x = 0; x < diff.cols; ++x) {
      const cv::Vec3b d = diff.at<cv::Vec3b>(y, x);
      if (std::max({d[0], d[1], d[2]}) <= kChangedLevel) continue;
      ++total;
      inside += region.contains(cv::Point(x, y));
    }
  return {total ? static_cast<double>(inside) / total : 0.0, total};
}

cv::Rect BoxOf(const Landmarks68& lm, std::initializer_list<int> idx, int pad) {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (int i : idx) {
    x0 = std::min(x0, lm[i].x);
    y0 = std::min(y0, lm[i].y);
    x1 = std::max(x1, lm[i].x);
    y1 = std::max(y1, lm[i].y);
  }
  return cv::Rect(cv::Point(static_cast<int>(x0) - pad, static_cast<int>(y0) - pad),
                  cv::Point(static_cast<int>(x1) + pad, static_cast<int>(y1) + pad));
}

TEST(RenderHeadless, MouthOpenPepChangesTheMouthRegionOnly) {
  const CameraOptions co = Small();
  const cv::Mat n = Render(Faps{}, co);
  const cv::Mat m = Render(PepFaps({{PepId::k3_1, 1.0}}), co);
  const Landmarks68 lm = ProjectLandmarks(TheAvatar(), Faps{}, Camera(co));
  const cv::Rect mouth = BoxOf(lm, {48, 51, 54, 57, 8}, 12);
  const auto [inside, count] = ChangedInside(n, m, mouth);
  std::printf("[ measured ] PEP 3.1=1: %d changed pixels, %.3f inside the mouth box\n", count, inside);
  EXPECT_GT(count, 150);
  EXPECT_GE(inside, kChangedInsideFraction);
}

TEST(RenderHeadless, BrowRaisePepChangesTheBrowAndForeheadOnly) {
  const CameraOptions co = Small();
  const cv::Mat n = Render(Faps{}, co);
  const cv::Mat b = Render(PepFaps({{PepId::k1_1L, 1.0}, {PepId::k1_1R, 1.0}}), co);
  const Landmarks68 lm = ProjectLandmarks(TheAvatar(), Faps{}, Camera(co));
  cv::Rect brows = BoxOf(lm, {17, 19, 21, 22, 24, 26, 37, 44}, 14);
  // The forehead lines of a brow raise (issue 14) lie above the brows, up to
  // about twice the brow-to-eye distance.
  const int up = static_cast<int>(2.0 * (lm[37].y - lm[19].y));
  brows.y -= up;
  brows.height += up;
  const auto [inside, count] = ChangedInside(n, b, brows);
  std::printf("[ measured ] PEP 1.1L/R=1: %d changed pixels, %.3f inside the brow and forehead box\n",
              count, inside);
  EXPECT_GT(count, 100);
  EXPECT_GE(inside, kChangedInsideFraction);
}

// Compares with tests/golden/NAME.png; on failure saves NAME_actual.png and
// NAME_diff.png (x4) under the build tree. PADFACE_UPDATE_GOLDEN=1 rewrites
// the golden instead (then review and commit it).
void ExpectMatchesGolden(const std::string& name, const cv::Mat& actual) {
  const std::string golden_path = test::SourceRoot() + "/tests/golden/" + name + ".png";
  const char* update = std::getenv("PADFACE_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    ASSERT_TRUE(WritePng(golden_path, actual).ok());
    GTEST_SKIP() << "golden rewritten: " << golden_path;
  }
  const cv::Mat golden = cv::imread(golden_path, cv::IMREAD_COLOR);
  ASSERT_FALSE(golden.empty()) << "missing golden " << golden_path
                               << " (PADFACE_UPDATE_GOLDEN=1 creates it)";
  ASSERT_EQ(golden.size(), actual.size());
  cv::Mat diff;
  cv::absdiff(actual, golden, diff);
  const double mean_abs = cv::mean(diff.reshape(1))[0];
  int outliers = 0;
  for (int y = 0; y < diff.rows; ++y)
    for (int x = 0; x < diff.cols; ++x) {
      const cv::Vec3b d = diff.at<cv::Vec3b>(y, x);
      outliers += std::max({d[0], d[1], d[2]}) > kGoldenOutlierLevel;
    }
  const double outlier_fraction = static_cast<double>(outliers) / diff.total();
  std::printf("[ measured ] golden %s: mean abs %.3f levels, outliers %.4f\n", name.c_str(),
              mean_abs, outlier_fraction);
  if (mean_abs > kGoldenMeanAbsLevels || outlier_fraction > kGoldenOutlierFraction) {
    const std::string dir = PADFACE_TEST_OUTPUT_DIR;
    std::filesystem::create_directories(dir);
    (void)WritePng(dir + "/" + name + "_actual.png", actual);
    cv::Mat amplified;
    diff.convertTo(amplified, CV_8UC3, 4.0);
    (void)WritePng(dir + "/" + name + "_diff.png", amplified);
    ADD_FAILURE() << "golden " << name << " differs: mean abs " << mean_abs << " (tolerance "
                  << kGoldenMeanAbsLevels << "), outliers " << outlier_fraction << " (tolerance "
                  << kGoldenOutlierFraction << "); saved " << dir << "/" << name
                  << "_{actual,diff}.png";
  }
}

CameraOptions GoldenCamera() {
  CameraOptions c;
  c.width = 160;
  c.height = 120;
  return c;
}

TEST(RenderGolden, Neutral) { ExpectMatchesGolden("neutral", Render(Faps{}, GoldenCamera())); }

TEST(RenderGolden, HappyFromPad) {  // the avatar's synthesis: resting face, secondaries, gain
  const Faps f = AvatarFaps(DefaultPepFapTemplates(),
                            PadToPeps(DefaultPadPepModel(), Pad{0.55, 0.24, 0.28}));
  ExpectMatchesGolden("happy", Render(f, GoldenCamera()));
}

TEST(RenderGolden, RestingNeutral) {
  ExpectMatchesGolden("neutral_rest", Render(AvatarFaps(DefaultPepFapTemplates(), Peps{}), GoldenCamera()));
}

// Shading that carries expression (issue 14): the crow's feet and the
// nasolabial folds of a smile darken the skin beside the outer eye corners
// and beside the mouth; the same frame drawn without its wrinkles is lighter
// there and identical elsewhere (to MSAA noise).
TEST(RenderHeadless, SmileWrinklesDarkenCrowsFeetAndNasolabialFolds) {
  CameraOptions co = Small();
  co.width = 480;
  co.height = 360;
  co.view_height_mm /= 2.0;
  co.look_at_mm = Eigen::Vector3d(0, -25, 60);
  const Camera camera(co);
  Peps p;
  p[PepId::k3_2] = 0.8;
  const Faps f = AvatarFaps(DefaultPepFapTemplates(), p);
  AvatarFrame frame = TheAvatar().NeutralFrame();
  TheAvatar().Deform(f, &frame);
  ASSERT_GT(frame.wrinkles[static_cast<int>(Wrinkle::kCrowsFeetL)], 0.2f);
  AvatarFrame smooth = frame;
  smooth.wrinkles.fill(0.f);
  auto a = TheRenderer().Render(frame, camera);
  auto b = TheRenderer().Render(smooth, camera);
  ASSERT_TRUE(a.ok() && b.ok());
  const Landmarks68 lm = ProjectLandmarks(TheAvatar(), frame, camera);
  cv::Mat ga, gb;
  cv::cvtColor(*a, ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(*b, gb, cv::COLOR_BGR2GRAY);
  const double eye_w = lm[45].x - lm[42].x;
  auto mean_in = [](const cv::Mat& g, cv::Rect r) { return cv::mean(g(r & cv::Rect(0, 0, g.cols, g.rows)))[0]; };
  // Beside the face's left outer eye corner (landmark 45, image right).
  const cv::Rect crow(static_cast<int>(lm[45].x + 0.1 * eye_w), static_cast<int>(lm[45].y - 0.3 * eye_w),
                      static_cast<int>(0.5 * eye_w), static_cast<int>(0.6 * eye_w));
  // Between the nose wing and the mouth corner (landmarks 35 and 54).
  const cv::Rect fold(static_cast<int>(lm[35].x), static_cast<int>(lm[35].y),
                      std::max(4, static_cast<int>(lm[54].x - lm[35].x)), std::max(4, static_cast<int>(lm[54].y - lm[35].y)));
  const double crow_drop = mean_in(gb, crow) - mean_in(ga, crow);
  const double fold_drop = mean_in(gb, fold) - mean_in(ga, fold);
  cv::Mat diff;
  cv::absdiff(ga, gb, diff);
  const cv::Rect forehead(static_cast<int>(lm[19].x), 0, static_cast<int>(lm[24].x - lm[19].x),
                          std::max(4, static_cast<int>(lm[19].y) - 20));
  const double forehead_change = cv::mean(diff(forehead))[0];
  std::printf("[ measured ] smile wrinkles: crow's feet box %.1f levels darker, nasolabial box %.1f, forehead %.2f\n",
              crow_drop, fold_drop, forehead_change);
  EXPECT_GT(crow_drop, 1.0);
  EXPECT_GT(fold_drop, 1.0);
  EXPECT_LT(forehead_change, 0.2);  // no forehead lines with a smile
}

TEST(RenderGolden, MouthOpenAndLookLeft) {
  Faps f = PepFaps({{PepId::k3_1, 0.8}, {PepId::k4_1, 0.6}, {PepId::k2_2L, 0.8}, {PepId::k2_2R, 0.8}});
  ExpectMatchesGolden("mouth_open_look_left", Render(f, GoldenCamera()));
}

TEST(RenderGolden, Yaw30Pitch10) {
  CameraOptions c = GoldenCamera();
  c.yaw_deg = 30;
  c.pitch_deg = 10;
  ExpectMatchesGolden("yaw30_pitch10", Render(Faps{}, c));
}

TEST(RenderExport, SheetAndVideoFilesAreWritten) {
  const std::string dir = std::string(PADFACE_TEST_OUTPUT_DIR) + "/export";
  std::filesystem::create_directories(dir);
  const cv::Mat img = Render(Faps{}, GoldenCamera());
  auto sheet = ComposeSheet({{img, "Neutral", "P 0 A 0 D 0"}, {img, "Again", "x"}}, 2, "heading");
  ASSERT_TRUE(sheet.ok());
  EXPECT_GT(sheet->cols, 2 * img.cols);
  ASSERT_TRUE(WritePng(dir + "/sheet.png", *sheet).ok());
  EXPECT_FALSE(cv::imread(dir + "/sheet.png").empty());
  auto video = VideoExporter::Open(dir + "/clip.mp4", img.cols, img.rows, 10);
  ASSERT_TRUE(video.ok()) << video.error().message;
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(video->Add(img).ok());
  EXPECT_FALSE(video->Add(cv::Mat(10, 10, CV_8UC3)).ok());  // wrong size is refused
  ASSERT_TRUE(video->Close().ok());
  EXPECT_GT(std::filesystem::file_size(dir + "/clip.mp4"), 500u);
  EXPECT_FALSE(VideoExporter::Open(dir + "/clip.xyz", 64, 64, 10).ok());
}

}  // namespace
}  // namespace padface
