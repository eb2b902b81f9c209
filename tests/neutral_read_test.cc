// A neutral clip is read as the frames it is compared with (issue 14,
// seventh round): its frames tracked as a video, the median shape; on the
// bundled avatar recording
// (recordings/avatar_pad_track.mp4, no external data: its first second is
// the avatar's resting face) the neutral segment then reads as neutral.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "padface/capture/frame_source.h"
#include "padface/core/model_files.h"
#include "padface/runtime/neutral_images.h"
#include "padface/tracking/face_analyzer.h"
#include "padface/tracking/face_observation.h"
#include "test_support.h"

namespace padface {
namespace {

using tracking::FaceAnalyzer;
using tracking::FaceObservation;
using tracking::FaceTracker;
using tracking::NeutralEstimator;

const std::string kClip = test::SourceRoot() + "/recordings/avatar_pad_track.mp4";

// The recording's first `n` frames (15 fps: 16 frames = its neutral hold, 0..1 s).
std::vector<cv::Mat> FirstFrames(int n) {
  std::vector<cv::Mat> frames;
  auto source = capture::OpenFrameSource(kClip);
  EXPECT_TRUE(source.ok()) << source.error().message;
  if (!source) return frames;
  while (static_cast<int>(frames.size()) < n) {
    auto next = (*source)->Next();
    if (!next || !next->has_value()) break;
    frames.push_back((**next).image_bgr);
  }
  return frames;
}

FaceAnalyzer MakeAnalyzer() {
  auto a = FaceAnalyzer::Create({}, DefaultPepFapTemplates(),
                                NeutralEstimator::DefaultStranger({}));
  EXPECT_TRUE(a.ok()) << a.error().message;
  return std::move(*a);
}

cv::Mat Gray(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  return g;
}

TEST(NeutralRead, AClipIsReadAsVideoFramesAndAnImageAsAStill) {
  const std::vector<cv::Mat> frames = FirstFrames(8);
  ASSERT_EQ(frames.size(), 8u);
  const cv::Mat& image = frames[7];
  FaceAnalyzer analyzer = MakeAnalyzer();
  auto as_clip = analyzer.NeutralFromClip({image}, "frame 7");
  ASSERT_TRUE(as_clip.ok()) << as_clip.error().message;
  auto as_still = analyzer.NeutralFromImages({image}, {"frame 7"});
  ASSERT_TRUE(as_still.ok()) << as_still.error().message;
  auto tracker = FaceTracker::Create();
  ASSERT_TRUE(tracker.ok());
  const FaceObservation frame_seen =
      tracking::ObserveFace(*tracker, Gray(image), 0, 0.0, /*is_still=*/false, std::nullopt, {});
  const FaceObservation still_seen = tracking::ObserveStill(*tracker, image, {});
  ASSERT_TRUE(frame_seen.has_face() && still_seen.has_face());
  for (int k = 0; k < kLandmarkCount; ++k) {
    EXPECT_NEAR(as_clip->landmarks_hf[k].x, frame_seen.landmarks_hf[k].x, 1e-12) << k;
    EXPECT_NEAR(as_clip->landmarks_hf[k].y, frame_seen.landmarks_hf[k].y, 1e-12) << k;
    EXPECT_NEAR(as_still->landmarks_hf[k].y, still_seen.landmarks_hf[k].y, 1e-12) << k;
  }
  // The two reads of one image differ where it matters for the jaw: the
  // chin (8), in eye-centre distances.
  const double chin = as_still->landmarks_hf[8].y - as_clip->landmarks_hf[8].y;
  std::printf("chin (8) as a still minus as a video frame: %+.4f eye distances\n", chin);
  EXPECT_GT(std::abs(chin), 0.01);
}

TEST(NeutralRead, ANeutralClipReadsItsOwnFramesAsNeutral) {
  const std::vector<cv::Mat> frames = FirstFrames(16);
  ASSERT_EQ(frames.size(), 16u);
  FaceAnalyzer maker = MakeAnalyzer();
  auto clip = maker.NeutralFromClip(frames, "the neutral hold");
  ASSERT_TRUE(clip.ok()) << clip.error().message;
  auto still = maker.NeutralFromImages({frames[7]}, {"frame 7"});
  ASSERT_TRUE(still.ok()) << still.error().message;
  // The same frames analysed as `analyze` does against each neutral: mean PEPs.
  const auto mean_peps = [&](const tracking::NeutralFace& n) {
    FaceAnalyzer a = MakeAnalyzer();
    a.neutral() = NeutralEstimator::Given(n);
    std::array<double, kPepCount> m{};
    int used = 0;
    for (size_t i = 0; i < frames.size(); ++i) {
      const auto r = a.Analyze(frames[i], static_cast<int>(i), i / 15.0, /*is_still=*/false);
      if (!r.has_peps) continue;
      for (int k = 0; k < kPepCount; ++k) m[k] += r.peps.value.values()[k];
      ++used;
    }
    EXPECT_EQ(used, 16);
    for (double& v : m) v /= std::max(used, 1);
    return m;
  };
  const auto from_clip = mean_peps(*clip), from_still = mean_peps(*still);
  double worst_clip = 0;
  std::printf("%-5s %8s %8s\n", "PEP", "clip", "still");
  for (int k = 0; k < kPepCount; ++k) {
    std::printf("%-5s %+8.3f %+8.3f\n", std::string(Info(PepAt(k)).code).c_str(), from_clip[k],
                from_still[k]);
    EXPECT_LT(std::abs(from_clip[k]), 0.15) << Info(PepAt(k)).code;
    worst_clip = std::max(worst_clip, std::abs(from_clip[k]));
  }
  // The jaw: read against the still, the resting face's jaw reads closed by
  // the chin's offset; against the clip, it does not.
  EXPECT_LT(std::abs(from_clip[Index(PepId::k4_1)]), std::abs(from_still[Index(PepId::k4_1)]));
  std::printf("worst |PEP| against the clip %.3f\n", worst_clip);
}

TEST(NeutralRead, AClipWithoutAFaceFailsNamingIt) {
  FaceAnalyzer analyzer = MakeAnalyzer();
  const std::vector<cv::Mat> blank(3, cv::Mat(240, 320, CV_8UC3, cv::Scalar(40, 40, 40)));
  auto r = analyzer.NeutralFromClip(blank, "blank.mp4");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("blank.mp4"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("no face"), std::string::npos) << r.error().message;
}

TEST(NeutralRead, UseNeutralImagesTakesOneClipAndRefusesAClipWithImages) {
  FaceAnalyzer analyzer = MakeAnalyzer();
  ASSERT_TRUE(runtime::UseNeutralImages(analyzer, {kClip}).ok());
  EXPECT_EQ(analyzer.neutral().mode(), tracking::NeutralMode::kGiven);
  const std::string png =
      (std::filesystem::temp_directory_path() / "padface_neutral_read_test.png").string();
  ASSERT_TRUE(cv::imwrite(png, FirstFrames(1).at(0)));
  const Status both = runtime::UseNeutralImages(analyzer, {png, kClip});
  ASSERT_FALSE(both.ok());
  EXPECT_NE(both.error().message.find("one neutral clip or neutral images"), std::string::npos)
      << both.error().message;
  ASSERT_TRUE(runtime::UseNeutralImages(analyzer, {png}).ok());
  std::filesystem::remove(png);
}

}  // namespace
}  // namespace padface
