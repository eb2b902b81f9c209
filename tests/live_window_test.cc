// The live window with a camera that is unplugged while streaming (a fake
// V4L2 device): the window stays up, the capture thread waits and reopens
// the device, and the loop goes on. Runs under xvfb-run (tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "fake_v4l2_device.h"
#include "live_loop.h"
#include "live_view.h"
#include "test_support.h"

namespace padface::app {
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
  o.screenshot = (std::filesystem::temp_directory_path() / "padface_live_unplug.png").string();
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

}  // namespace
}  // namespace padface::app
