// padface_runtime_render in-process (no padface binary): the report's
// keyframe sampler and thumbnails, and the report and re-synthesised video
// sinks run over a recorded clip through RunPipeline (EGL, headless).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <regex>

#include "padface/core/io.h"
#include "padface/core/model_files.h"
#include "padface/runtime/analysis_outputs.h"
#include "padface/runtime/frame_views.h"
#include "test_support.h"

namespace padface::runtime {
namespace {

namespace fs = std::filesystem;

const std::string kClip = test::SourceRoot() + "/recordings/avatar_pad_track.mp4";

TEST(KeyframeSampler, StaysBoundedAndPicksFacesEvenlyInTime) {
  KeyframeSampler s;
  const int frames = 1000;
  for (int i = 0; i < frames; ++i) {
    s.Offer(i, [i] {
      KeyframeCandidate k;
      k.frame = i;
      k.has_face = i % 3 != 0;
      return k;
    });
    ASSERT_LT(s.kept(), KeyframeSampler::kCapacity);
  }
  EXPECT_GE(s.kept(), KeyframeSampler::kCapacity / 2);
  const std::vector<KeyframeCandidate> picked = s.Pick(5);
  ASSERT_EQ(picked.size(), 5u);
  for (size_t i = 0; i < picked.size(); ++i) {
    EXPECT_TRUE(picked[i].has_face) << picked[i].frame;
    if (i > 0) EXPECT_GT(picked[i].frame, picked[i - 1].frame);
  }
  // Spread over the clip: the first pick early, the last late.
  EXPECT_LT(picked.front().frame, frames / 10);
  EXPECT_GT(picked.back().frame, frames * 8 / 10);
  // Without faces the frames are used; never more than were kept.
  KeyframeSampler none;
  for (int i = 0; i < 3; ++i) none.Offer(i, [i] { KeyframeCandidate k; k.frame = i; return k; });
  EXPECT_EQ(none.Pick(12).size(), 3u);
}

TEST(FaceThumbnail, CropsToTheLandmarksOrKeepsTheFrame) {
  cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(40, 40, 40));
  const cv::Mat whole = FaceThumbnail(frame, std::nullopt);
  EXPECT_EQ(whole.rows, kThumbPx);
  EXPECT_EQ(whole.cols, kThumbPx * 640 / 480);
  Landmarks68 lm;
  for (int k = 0; k < kLandmarkCount; ++k) lm[k] = {300.0 + k % 10 * 6, 200.0 + k / 10 * 10};
  const cv::Mat face = FaceThumbnail(frame, lm);
  EXPECT_EQ(face.rows, kThumbPx);
  EXPECT_EQ(face.cols, kThumbPx);  // a square around the landmarks
  // The landmarks are drawn (green) on the grey frame.
  std::vector<cv::Mat> ch;
  cv::split(face, ch);
  double max_green = 0;
  cv::minMaxLoc(ch[1], nullptr, &max_green);
  EXPECT_GT(max_green, 200);
}

class RuntimeRender : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("padface_runtime_render_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(RuntimeRender, ReportAndResynthSinksWriteTheirFilesOverAClip) {
  const PepFapTemplates& templates = DefaultPepFapTemplates();
  const PadPepModel& model = DefaultPadPepModel();
  auto opened = OpenAnalysisInput(kClip, PipelineOptions{}, false, templates, model);
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  auto avatar = Avatar::Build();
  ASSERT_TRUE(avatar.ok()) << avatar.error().message;
  AvatarRendering rendering{std::move(*avatar), {}};
  ReportOptions ro;
  ro.output_dir = dir_.string();
  ro.keyframes = 3;
  ro.link_fap = true;
  ReportSink report(ro, kClip, opened->info, templates, model, &rendering);
  const std::string video = (dir_ / "resynth.avi").string();
  auto resynth = ResynthSink::Create(video, 25.0, templates, model, rendering.avatar);
  ASSERT_TRUE(resynth.ok()) << resynth.error().message;
  const RunStats run = RunPipeline(*opened->source, opened->pipeline, {&report, &*resynth});
  ASSERT_FALSE(run.error) << run.error->message;
  ASSERT_GT(run.frames, 20);

  auto html = ReadFile((dir_ / "avatar_pad_track.html").string());
  ASSERT_TRUE(html.ok()) << html.error().message;
  EXPECT_NE(html->find("avatar_pad_track.pad.csv"), std::string::npos);
  EXPECT_NE(html->find("avatar_pad_track.fap"), std::string::npos);
  for (int i = 1; i <= 3; ++i) {
    for (const char* kind : {"face", "avatar"}) {
      const std::string name = "avatar_pad_track.kf" + std::to_string(i) + "." + kind + ".jpg";
      EXPECT_NE(html->find(name), std::string::npos) << name;
      const cv::Mat img = cv::imread((dir_ / name).string());
      ASSERT_FALSE(img.empty()) << name;
      EXPECT_EQ(img.rows, kThumbPx) << name;
    }
  }
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  EXPECT_EQ(cap.get(cv::CAP_PROP_FRAME_HEIGHT), kSideBySidePx);
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)), run.frames);
}

TEST_F(RuntimeRender, AnIncompleteRunWritesNoReport) {
  auto avatar = Avatar::Build();
  ASSERT_TRUE(avatar.ok()) << avatar.error().message;
  AvatarRendering rendering{std::move(*avatar), {}};
  ReportOptions ro;
  ro.output_dir = dir_.string();
  SourceInfo info;
  ReportSink report(ro, kClip, info, DefaultPepFapTemplates(), DefaultPadPepModel(), &rendering);
  ASSERT_TRUE(report.Finish(false).ok());
  EXPECT_FALSE(fs::exists(dir_ / "avatar_pad_track.html"));
}

}  // namespace
}  // namespace padface::runtime
