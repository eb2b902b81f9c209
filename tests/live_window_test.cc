// The live window with a camera that is unplugged while streaming (a fake
// V4L2 device): the window stays up, the capture thread waits and reopens
// the device, and the loop goes on. Runs under xvfb-run (tests/CMakeLists.txt).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fake_v4l2_device.h"
#include "padface/runtime/live_loop.h"
#include "padface/runtime/frame_views.h"
#include "padface/capture/recording_writer.h"
#include "test_support.h"

namespace padface::app {
using runtime::LiveInput;
using runtime::LiveOptions;
using runtime::OpenLiveInput;
using runtime::RunLive;
using runtime::kLiveWindowWidth;
using capture::RecordingSidecarPath;
using capture::RecordingWriter;
namespace {

TEST(LiveWindow, CameraUnpluggedMidStreamIsWaitedForAndReopened) {
  auto fake = std::make_shared<test::FakeV4l2Device>();
  test::FakeDeviceSpec spec;
  spec.formats = {{0x47504A4Du /* MJPG */, {{640, 480}}, {30.0}}};
  spec.unplug_after_frames = 15;  // each opening streams 15 frames, then ENODEV
  fake->Add("/dev/video0", spec);
  LiveOptions o;
  o.input.camera = "/dev/video0";
  o.input.io = fake;
  o.seconds = 3.5;
  o.screenshot = (std::filesystem::temp_directory_path() /
                  ("padface_live_unplug_" + std::to_string(::getpid()) + ".png"))
                     .string();
  auto stats = RunLive(o, DefaultPepFapTemplates(), DefaultPadPepModel());
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  EXPECT_TRUE(stats->windowed);
  EXPECT_GE(stats->disconnects, 1);
  EXPECT_GE(stats->reconnects, 1);
  EXPECT_GT(stats->captured, 15);  // frames came again after the reopen
  EXPECT_GE(stats->drawn, 2);
  const cv::Mat shot = cv::imread(o.screenshot);
  ASSERT_FALSE(shot.empty());
  EXPECT_EQ(shot.cols, kLiveWindowWidth);
}

TEST(LiveWindow, BusyCameraFailsBeforeAnyWindow) {
  auto fake = std::make_shared<test::FakeV4l2Device>();
  test::FakeDeviceSpec spec;
  spec.formats = {{0x47504A4Du, {{640, 480}}, {30.0}}};
  spec.busy = true;
  fake->Add("/dev/video0", spec);
  LiveOptions o;
  o.input.camera = "/dev/video0";
  o.input.io = fake;
  o.seconds = 1;
  auto stats = RunLive(o, DefaultPepFapTemplates(), DefaultPadPepModel());
  ASSERT_FALSE(stats.ok());
  EXPECT_NE(stats.error().message.find("busy"), std::string::npos) << stats.error().message;
}

TEST(LiveInput, CameraRecordingKeepsFormatIdentityAndDriverTimestamps) {
  auto fake = std::make_shared<test::FakeV4l2Device>();
  test::FakeDeviceSpec spec;
  spec.formats = {{0x47504A4Du /* MJPG */, {{640, 480}}, {30.0}}};
  spec.dropped_sequences = {2};
  fake->Add("/dev/video0", spec);
  auto in = OpenLiveInput({"/dev/video0", "", fake});
  ASSERT_TRUE(in.ok()) << in.error().message;
  EXPECT_TRUE(in->recording.is_camera);
  EXPECT_EQ(in->recording.pixel_format, "MJPG");
  EXPECT_EQ(in->recording.width_px, 640);
  ASSERT_TRUE(in->recording.camera.has_value());
  EXPECT_EQ(in->recording.camera->card, "padface fake camera");
  const std::string video =
      (std::filesystem::temp_directory_path() /
       ("padface_fake_camera_" + std::to_string(::getpid()) + ".mkv"))
          .string();
  {
    auto w = RecordingWriter::Open(video, in->recording);
    ASSERT_TRUE(w.ok()) << w.error().message;
    for (int i = 0; i < 5; ++i) {
      auto f = in->source->Next();
      ASSERT_TRUE(f.ok() && f->has_value());
      ASSERT_TRUE(w->Add((*f)->image_bgr, (*f)->timestamp_s, (*f)->index).ok());
    }
    ASSERT_TRUE(w->Close().ok());
  }
  std::ifstream file(RecordingSidecarPath(video));
  const auto j = nlohmann::json::parse(file);
  EXPECT_EQ(j["source"]["kind"], "camera");
  EXPECT_EQ(j["source"]["camera"]["driver"], "fakecam");
  EXPECT_EQ(j["source"]["camera"]["bus_info"], "fake:usb-1");
  EXPECT_EQ(j["frame_count"], 5);
  EXPECT_DOUBLE_EQ(j["timestamps_s"][0].get<double>(), 0.0);
  // The driver skipped sequence 2: the third frame's timestamp shows the gap.
  EXPECT_NEAR(j["timestamps_s"][2].get<double>(), 3 / 30.0, 1e-3);
}

}  // namespace
}  // namespace padface::app
