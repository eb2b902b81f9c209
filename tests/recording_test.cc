// The recording reader (capture/recording.h): sidecar validation and the
// recorded timestamps, on small FFV1/Matroska clips written here.
#include "padface/capture/recording.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "test_support.h"

namespace padface {
namespace {

using capture::Frame;
using capture::FrameSource;
using capture::HasRecordingSidecar;
using capture::OpenRecording;
using capture::ParseRecordingSidecar;
using capture::RecordingSidecar;
using capture::RecordingSidecarPath;

namespace fs = std::filesystem;
using nlohmann::json;

json ValidSidecar(const std::vector<double>& ts, int w = 64, int h = 48) {
  json j;
  j["schema"] = "padface.recording";
  j["version"] = 1;
  j["padface_version"] = "test";
  j["source"] = {
      {"kind", "camera"}, {"path", "/dev/video0"}, {"pixel_format", "YUYV"},        {"width", w},
      {"height", h},      {"fps", 30.0},           {"camera", {{"driver", "fake"}}}};
  j["codec"] = "FFV1";
  j["container"] = "matroska";
  j["frame_count"] = ts.size();
  j["timestamps_s"] = ts;
  std::vector<int> idx;
  for (size_t i = 0; i < ts.size(); ++i) idx.push_back(static_cast<int>(2 * i));
  j["source_frame_index"] = idx;
  return j;
}

class RecordingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("padface_recording_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // An FFV1 Matroska clip of `n` 64x48 frames, frame i filled with grey 10*i.
  std::string WriteClip(int n) {
    const std::string path = (dir_ / "clip.mkv").string();
    cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 25.0,
                      cv::Size(64, 48), true);
    EXPECT_TRUE(w.isOpened()) << "OpenCV cannot write FFV1 Matroska";
    for (int i = 0; i < n; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(10 * i)));
    w.release();
    return path;
  }
  void WriteSidecar(const std::string& clip, const std::string& text) {
    std::ofstream(RecordingSidecarPath(clip)) << text;
  }
  std::vector<Frame> ReadAll(FrameSource& s, std::string* error) {
    std::vector<Frame> frames;
    for (;;) {
      auto f = s.Next();
      if (!f) {
        *error = f.error().message;
        break;
      }
      if (!f->has_value()) break;
      frames.push_back(std::move(**f));
    }
    return frames;
  }
  fs::path dir_;
};

TEST(RecordingSidecar, ParsesEveryField) {
  auto s = ParseRecordingSidecar(ValidSidecar({5.0, 5.04, 5.1}).dump(), "x.mkv.json");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->source_kind, "camera");
  EXPECT_EQ(s->pixel_format, "YUYV");
  EXPECT_EQ(s->width_px, 64);
  EXPECT_EQ(s->height_px, 48);
  EXPECT_DOUBLE_EQ(s->fps, 30.0);
  EXPECT_EQ(s->codec, "FFV1");
  EXPECT_EQ(s->frame_count, 3);
  EXPECT_EQ(s->timestamps_s, (std::vector<double>{5.0, 5.04, 5.1}));
  EXPECT_EQ(s->source_frame_index, (std::vector<int64_t>{0, 2, 4}));
  EXPECT_NE(s->camera_json.find("fake"), std::string::npos);
}

TEST(RecordingSidecar, RejectsMalformedWithFileAndField) {
  struct Case {
    const char* what;
    std::function<void(json&)> edit;
    const char* field;  // must appear in the message
  };
  const std::vector<Case> cases = {
      {"other schema", [](json& j) { j["schema"] = "other"; }, "'schema'"},
      {"version 2", [](json& j) { j["version"] = 2; }, "'version'"},
      {"no frame_count", [](json& j) { j.erase("frame_count"); }, "'frame_count'"},
      {"frame_count a string", [](json& j) { j["frame_count"] = "3"; }, "'frame_count'"},
      {"count != timestamps", [](json& j) { j["frame_count"] = 4; }, "'timestamps_s'"},
      {"timestamps not increasing",
       [](json& j) {
         j["timestamps_s"] = {5.0, 5.0, 5.1};
       },
       "'timestamps_s'"},
      {"timestamp not a number", [](json& j) { j["timestamps_s"][1] = "x"; }, "'timestamps_s[1]'"},
      {"short source_frame_index",
       [](json& j) {
         j["source_frame_index"] = {0, 1};
       },
       "'source_frame_index'"},
      {"no source", [](json& j) { j.erase("source"); }, "'source'"},
      {"no width", [](json& j) { j["source"].erase("width"); }, "'source.width'"},
      {"bad kind", [](json& j) { j["source"]["kind"] = "phone"; }, "'source.kind'"},
  };
  for (const Case& c : cases) {
    json j = ValidSidecar({5.0, 5.04, 5.1});
    c.edit(j);
    auto s = ParseRecordingSidecar(j.dump(), "rec/x.mkv.json");
    ASSERT_FALSE(s.ok()) << c.what;
    EXPECT_NE(s.error().message.find("rec/x.mkv.json"), std::string::npos) << s.error().message;
    EXPECT_NE(s.error().message.find(c.field), std::string::npos)
        << c.what << ": " << s.error().message;
  }
  auto s = ParseRecordingSidecar("{not json", "rec/x.mkv.json");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("not valid JSON"), std::string::npos);
}

TEST_F(RecordingTest, FramesCarryTheRecordedTimestamps) {
  const std::string clip = WriteClip(5);
  WriteSidecar(clip, ValidSidecar({100.0, 100.04, 100.1, 100.2, 100.25}).dump());
  auto src = OpenRecording(clip);
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_EQ((*src)->info().frame_count, 5);
  EXPECT_DOUBLE_EQ((*src)->info().fps, 30.0);
  std::string error;
  const std::vector<Frame> frames = ReadAll(**src, &error);
  EXPECT_EQ(error, "");
  ASSERT_EQ(frames.size(), 5u);
  const double expected[] = {0.0, 0.04, 0.1, 0.2, 0.25};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(frames[i].index, i);
    EXPECT_NEAR(frames[i].timestamp_s, expected[i], 1e-9);
    // FFV1 is lossless: the grey level survives.
    EXPECT_EQ(frames[i].image_bgr.at<cv::Vec3b>(10, 10)[0], 10 * i);
  }
}

TEST_F(RecordingTest, WithoutSidecarTheContainerTimestamps) {
  const std::string clip = WriteClip(4);
  ASSERT_FALSE(HasRecordingSidecar(clip));
  auto src = OpenRecording(clip);
  ASSERT_TRUE(src.ok()) << src.error().message;
  std::string error;
  const std::vector<Frame> frames = ReadAll(**src, &error);
  EXPECT_EQ(error, "");
  ASSERT_EQ(frames.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(frames[i].timestamp_s, i / 25.0, 1e-3);
}

TEST_F(RecordingTest, MoreFramesThanTheSidecarSaysFails) {
  const std::string clip = WriteClip(5);
  WriteSidecar(clip, ValidSidecar({0.0, 0.1, 0.2}).dump());
  auto src = OpenRecording(clip);
  ASSERT_TRUE(src.ok()) << src.error().message;
  std::string error;
  EXPECT_EQ(ReadAll(**src, &error).size(), 3u);
  EXPECT_NE(error.find("'frame_count'"), std::string::npos) << error;
  EXPECT_NE(error.find("more frames"), std::string::npos) << error;
}

TEST_F(RecordingTest, FewerFramesThanTheSidecarSaysFails) {
  const std::string clip = WriteClip(3);
  WriteSidecar(clip, ValidSidecar({0.0, 0.1, 0.2, 0.3, 0.4, 0.5}).dump());
  auto src = OpenRecording(clip);
  ASSERT_TRUE(src.ok()) << src.error().message;
  std::string error;
  EXPECT_EQ(ReadAll(**src, &error).size(), 3u);
  EXPECT_NE(error.find("decoded 3 frames"), std::string::npos) << error;
  EXPECT_NE(error.find("'frame_count'"), std::string::npos) << error;
}

TEST_F(RecordingTest, MalformedSidecarFailsToOpen) {
  const std::string clip = WriteClip(2);
  WriteSidecar(clip, R"({"schema": "padface.recording", "version": 1})");
  auto src = OpenRecording(clip);
  ASSERT_FALSE(src.ok());
  EXPECT_NE(src.error().message.find(RecordingSidecarPath(clip)), std::string::npos)
      << src.error().message;
  EXPECT_NE(src.error().message.find("'padface_version'"), std::string::npos)
      << src.error().message;
}

}  // namespace
}  // namespace padface
