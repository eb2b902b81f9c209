// The V4L2 camera through the fake device: negotiation, streaming with
// timestamps, dropped frames, unplug, busy / missing / wrong devices.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <opencv2/core.hpp>

#include "fake_v4l2_device.h"
#include "padface/capture/camera_source.h"
#include "padface/capture/v4l2_camera.h"

namespace padface {
namespace {

using namespace padface::capture;  // the V4L2 camera's names
using test::FakeDeviceSpec;
using test::FakeFormat;
using test::FakeV4l2Device;

FakeDeviceSpec Webcam() {
  FakeDeviceSpec s;
  s.formats = {
      {V4L2_PIX_FMT_YUYV, {{640, 480}, {1280, 720}}, {30, 10}},
      {V4L2_PIX_FMT_MJPEG, {{640, 480}, {1920, 1080}}, {30, 15}},
  };
  return s;
}

std::shared_ptr<FakeV4l2Device> OneDevice(FakeDeviceSpec spec, const std::string& path = "/dev/video0") {
  auto dev = std::make_shared<FakeV4l2Device>();
  dev->Add(path, std::move(spec));
  return dev;
}

TEST(V4l2Camera, DescribesModes) {
  auto dev = OneDevice(Webcam());
  auto d = DescribeCamera(*dev, "/dev/video0");
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->card, "padface fake camera");
  EXPECT_EQ(d->driver, "fakecam");
  ASSERT_EQ(d->modes.size(), 8u);  // 2 formats x 2 sizes x 2 rates
  EXPECT_EQ(FourccName(d->modes[0].fourcc), "YUYV");
  EXPECT_EQ(FourccName(d->modes[4].fourcc), "MJPG");
  EXPECT_DOUBLE_EQ(d->modes[0].fps, 30.0);
  EXPECT_EQ(dev->open_fds(), 0);  // describing closes the device again
}

TEST(V4l2Camera, NegotiatesMjpegFirstThenYuyvAtTheWantedSize) {
  auto dev = OneDevice(Webcam());
  auto cam = V4l2Camera::Open(dev, "/dev/video0", {});
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  EXPECT_EQ(FourccName((*cam)->mode().fourcc), "MJPG");
  EXPECT_EQ((*cam)->mode().width_px, 640);
  EXPECT_EQ((*cam)->mode().height_px, 480);
  EXPECT_DOUBLE_EQ((*cam)->mode().fps, 30.0);

  FakeDeviceSpec yuyv_only = Webcam();
  yuyv_only.formats.pop_back();
  CameraOptions hd;
  hd.width_px = 1280;
  hd.height_px = 720;
  hd.fps = 10;
  auto cam2 = V4l2Camera::Open(OneDevice(yuyv_only), "/dev/video0", hd);
  ASSERT_TRUE(cam2.ok());
  EXPECT_EQ(FourccName((*cam2)->mode().fourcc), "YUYV");
  EXPECT_EQ((*cam2)->mode().width_px, 1280);
  EXPECT_DOUBLE_EQ((*cam2)->mode().fps, 10.0);
}

TEST(V4l2Camera, NoUsableFormatSaysWhatWasOffered) {
  FakeDeviceSpec h264;
  h264.formats = {{V4L2_PIX_FMT_H264, {{640, 480}}, {30}}};
  auto cam = V4l2Camera::Open(OneDevice(h264), "/dev/video0", {});
  ASSERT_FALSE(cam.ok());
  EXPECT_NE(cam.error().message.find("offers no pixel format"), std::string::npos);
  EXPECT_NE(cam.error().message.find("H264"), std::string::npos);
}

void ExpectStream(FakeDeviceSpec spec) {
  auto dev = OneDevice(spec);
  auto cam = V4l2Camera::Open(dev, "/dev/video0", {});
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  ASSERT_TRUE((*cam)->Start().ok());
  for (uint32_t i = 0; i < 10; ++i) {
    auto f = (*cam)->Grab();
    ASSERT_TRUE(f.ok()) << f.error().message;
    ASSERT_EQ(f->state, GrabState::kFrame);
    EXPECT_EQ(f->sequence, i);
    EXPECT_NEAR(f->timestamp_s, 1000.0 + i / 30.0, 2e-6);  // driver timestamps, microseconds
    EXPECT_EQ(f->image_bgr.cols, 640);
    EXPECT_EQ(f->image_bgr.rows, 480);
    const cv::Scalar got = cv::mean(f->image_bgr), want = test::FakePatternColor(i);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 3.0) << "frame " << i << " channel " << c;
  }
}

TEST(V4l2Camera, StreamsMjpegFramesWithDriverTimestamps) { ExpectStream(Webcam()); }

TEST(V4l2Camera, StreamsYuyvFrames) {
  FakeDeviceSpec s = Webcam();
  s.formats.pop_back();
  ExpectStream(s);
}

TEST(V4l2Camera, CountsDroppedFrames) {
  FakeDeviceSpec s = Webcam();
  s.dropped_sequences = {3, 4};
  auto cam = V4l2Camera::Open(OneDevice(s), "/dev/video0", {});
  ASSERT_TRUE(cam.ok() && (*cam)->Start().ok());
  std::vector<uint32_t> seq, dropped;
  for (int i = 0; i < 5; ++i) {
    auto f = (*cam)->Grab();
    ASSERT_TRUE(f.ok());
    seq.push_back(f->sequence);
    dropped.push_back(f->dropped_before);
  }
  EXPECT_EQ(seq, (std::vector<uint32_t>{0, 1, 2, 5, 6}));
  EXPECT_EQ(dropped, (std::vector<uint32_t>{0, 0, 0, 2, 0}));
}

TEST(V4l2Camera, UnplugMidStreamEndsWithAClearState) {
  FakeDeviceSpec s = Webcam();
  s.unplug_after_frames = 4;
  auto dev = OneDevice(s);
  {
    auto cam = V4l2Camera::Open(dev, "/dev/video0", {});
    ASSERT_TRUE(cam.ok() && (*cam)->Start().ok());
    int frames = 0;
    for (int i = 0; i < 8; ++i) {
      auto f = (*cam)->Grab();
      ASSERT_TRUE(f.ok()) << f.error().message;
      if (f->state == GrabState::kFrame) ++frames;
      if (i >= 4) {
        EXPECT_EQ(f->state, GrabState::kUnplugged) << i;
      }
    }
    EXPECT_EQ(frames, 4);
    EXPECT_TRUE((*cam)->unplugged());
  }
  EXPECT_EQ(dev->open_fds(), 0);  // closing an unplugged camera releases its fd
}

TEST(V4l2Camera, BusyDeviceSaysSoAtStart) {
  FakeDeviceSpec s = Webcam();
  s.busy = true;
  auto cam = V4l2Camera::Open(OneDevice(s), "/dev/video0", {});
  ASSERT_TRUE(cam.ok());
  Status st = (*cam)->Start();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("busy"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("another program"), std::string::npos);
}

TEST(V4l2Camera, MissingNotV4l2AndNotCaptureDevices) {
  auto dev = std::make_shared<FakeV4l2Device>();
  FakeDeviceSpec not_v4l2;
  not_v4l2.is_v4l2 = false;
  dev->Add("/dev/null-ish", not_v4l2);
  FakeDeviceSpec metadata = Webcam();
  metadata.capabilities = 0x04000000u | 0x00800000u;  // STREAMING | META_CAPTURE
  dev->Add("/dev/video1", metadata);
  FakeDeviceSpec denied = Webcam();
  denied.open_errno = EACCES;
  dev->Add("/dev/video2", denied);

  auto missing = V4l2Camera::Open(dev, "/dev/video9", {});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("no such camera"), std::string::npos);
  EXPECT_NE(missing.error().message.find("padface cameras"), std::string::npos);
  auto nv = V4l2Camera::Open(dev, "/dev/null-ish", {});
  ASSERT_FALSE(nv.ok());
  EXPECT_NE(nv.error().message.find("not a V4L2 device"), std::string::npos);
  auto meta = V4l2Camera::Open(dev, "/dev/video1", {});
  ASSERT_FALSE(meta.ok());
  EXPECT_NE(meta.error().message.find("not a video capture device"), std::string::npos);
  auto perm = V4l2Camera::Open(dev, "/dev/video2", {});
  ASSERT_FALSE(perm.ok());
  EXPECT_NE(perm.error().message.find("'video' group"), std::string::npos);
  EXPECT_EQ(dev->open_fds(), 0);
}

TEST(V4l2Camera, CorruptFrameIsAnErrorNamingTheFrame) {
  FakeDeviceSpec s = Webcam();
  s.corrupt_frames = true;
  auto cam = V4l2Camera::Open(OneDevice(s), "/dev/video0", {});
  ASSERT_TRUE(cam.ok() && (*cam)->Start().ok());
  auto f = (*cam)->Grab();
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().message.find("frame 0"), std::string::npos);
  // The stream goes on: the buffer was given back.
  EXPECT_FALSE((*cam)->Grab().ok());
}

TEST(V4l2Camera, ListsNodesAndStableNames) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(::testing::TempDir()) / "padface_dev";
  fs::remove_all(root);
  fs::create_directories(root / "v4l/by-id");
  fs::create_directories(root / "v4l/by-path");
  std::ofstream(root / "video0").put('x');
  std::ofstream(root / "video1").put('x');
  std::ofstream(root / "null").put('x');
  fs::create_symlink("../../video0", root / "v4l/by-id/usb-Fake_Cam-video-index0");
  fs::create_symlink("../../video0", root / "v4l/by-path/pci-0000:00:14.0-usb-0:1:1.0-video-index0");
  const auto paths = ListCameraPaths(root.string());
  ASSERT_EQ(paths.size(), 4u);
  EXPECT_EQ(paths[0].path, (root / "video0").string());
  EXPECT_EQ(paths[2].path, (root / "v4l/by-id/usb-Fake_Cam-video-index0").string());
  EXPECT_EQ(paths[2].target, fs::canonical(root / "video0").string());
  EXPECT_EQ(paths[3].target, fs::canonical(root / "video0").string());
  EXPECT_TRUE(ListCameraPaths((root / "nothing").string()).empty());
}

// The camera as a FrameSource: indices, timestamps relative to the first
// frame (from the driver), dropped frames counted, and an unplug that ends
// the stream with a message saying so.
TEST(CameraSource, YieldsTimestampedFramesAndEndsOnUnplug) {
  FakeDeviceSpec s = Webcam();
  s.dropped_sequences = {2};
  s.unplug_after_frames = 5;
  auto src = CameraSource::Open(OneDevice(s), "/dev/video0");
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_EQ((*src)->info().kind, SourceKind::kCamera);
  EXPECT_EQ((*src)->info().width_px, 640);
  EXPECT_FALSE((*src)->info().is_still);
  std::vector<double> t;
  for (int i = 0; i < 5; ++i) {
    auto f = (*src)->Next();
    ASSERT_TRUE(f.ok() && f->has_value()) << (f.ok() ? "end" : f.error().message);
    EXPECT_EQ((*f)->index, i);
    t.push_back((*f)->timestamp_s);
  }
  // Sequences 0 1 3 4 5 at 30 fps: the gap shows in the timestamps.
  EXPECT_NEAR(t[0], 0.0, 1e-9);
  EXPECT_NEAR(t[2], 3 / 30.0, 2e-6);
  EXPECT_NEAR(t[4], 5 / 30.0, 2e-6);
  EXPECT_EQ((*src)->dropped_frames(), 1u);
  auto end = (*src)->Next();
  ASSERT_FALSE(end.ok());
  EXPECT_NE(end.error().message.find("unplugged after 5 frames"), std::string::npos);
  EXPECT_TRUE((*src)->unplugged());
}

TEST(CameraSource, OpenFailsWithTheCamerasMessage) {
  FakeDeviceSpec s = Webcam();
  s.busy = true;
  auto src = CameraSource::Open(OneDevice(s), "/dev/video0");
  ASSERT_FALSE(src.ok());
  EXPECT_NE(src.error().message.find("busy"), std::string::npos);
}

}  // namespace
}  // namespace padface
