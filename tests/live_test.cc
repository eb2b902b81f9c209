// The live puppeteer and recording: the newest-frame mailbox, the session's
// keys and modes (no window), the lossless recording and its sidecar, and
// `padface live` / `padface record` end to end (the window under xvfb-run,
// the no-display video, bad input).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <thread>

#include "padface/runtime/live_session.h"
#include "padface/runtime/frame_views.h"
#include "padface/capture/frame_source.h"
#include "padface/capture/recording_writer.h"
#include "padface/runtime/mailbox.h"
#include "padface/synth/forward.h"
#include "test_support.h"

namespace padface::app {
using synth::AvatarFaps;
using synth::AvatarFapsOfMeasured;
using synth::PadToPeps;
using runtime::AvatarPose;
using runtime::KeyHelp;
using runtime::LiveAction;
using runtime::LiveMode;
using runtime::LiveModeName;
using runtime::LiveSession;
using runtime::LiveSessionOptions;
using runtime::ParseLiveMode;
using runtime::ComposeLiveWindow;
using runtime::Letterbox;
using runtime::LiveAvatarPanel;
using runtime::LiveCameraPanel;
using runtime::LiveView;
using runtime::kLiveWindowHeight;
using runtime::kLiveWindowWidth;
using runtime::kSideBySidePx;
using capture::Frame;
using capture::OpenFrameSource;
using capture::RecordingCamera;
using capture::RecordingSidecarPath;
using capture::RecordingSource;
using capture::RecordingWriter;
using capture::RecordingWriterOptions;
namespace {

using runtime::Mailbox;

namespace fs = std::filesystem;
using padface::test::RunCommand;

// A real clip with one face (640x360, 72 frames at 30 fps).
constexpr const char* kClip = "videos/clips/single_face.mp4";

std::string Bin() { return PADFACE_BIN; }

// Per process (two suites at once, e.g. two checkouts, must not share it),
// removed when the process ends.
fs::path TempDir(const std::string& name) {
  struct Made {
    std::vector<fs::path> dirs;
    ~Made() {
      std::error_code ec;
      for (const fs::path& d : dirs) fs::remove_all(d, ec);
    }
  };
  static Made made;
  const fs::path d = fs::temp_directory_path() /
                     ("padface_live_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  made.dirs.push_back(d);
  return d;
}

std::vector<Frame> DecodeAll(const std::string& path) {
  auto src = OpenFrameSource(path);
  EXPECT_TRUE(src.ok()) << path;
  std::vector<Frame> out;
  if (!src.ok()) return out;
  while (true) {
    auto f = (*src)->Next();
    if (!f.ok() || !f->has_value()) break;
    out.push_back(std::move(**f));
  }
  return out;
}

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// ---- Mailbox ---------------------------------------------------------------

TEST(Mailbox, NewestValueWinsAndDropsAreCounted) {
  Mailbox<int> box;
  EXPECT_FALSE(box.Put(1));
  EXPECT_TRUE(box.Put(2));
  EXPECT_TRUE(box.Put(3));
  EXPECT_EQ(box.dropped(), 2u);
  auto v = box.TryTake();
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(*v, 3);
  EXPECT_FALSE(box.TryTake().has_value());
  EXPECT_FALSE(box.Take(std::chrono::milliseconds(5)).has_value());  // times out
  box.Put(4);
  box.Close();
  EXPECT_EQ(box.TryTake().value_or(-1), 4);  // what was left, then nothing
  EXPECT_FALSE(box.Take(std::chrono::milliseconds(1000)).has_value());
  EXPECT_TRUE(box.closed());
}

TEST(Mailbox, SlowReaderSeesIncreasingValuesEndingWithTheNewest) {
  Mailbox<int> box;
  constexpr int kN = 2000;
  std::thread producer([&] {
    for (int i = 1; i <= kN; ++i) box.Put(i);
    box.Close();
  });
  std::vector<int> seen;
  while (true) {
    auto v = box.Take(std::chrono::milliseconds(200));
    if (!v) {
      if (box.closed()) break;
      continue;
    }
    seen.push_back(*v);
    std::this_thread::sleep_for(std::chrono::microseconds(200));  // a slow stage
  }
  producer.join();
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), kN);  // the newest is never lost
  for (size_t i = 1; i < seen.size(); ++i) EXPECT_LT(seen[i - 1], seen[i]);
  EXPECT_EQ(seen.size() + box.dropped(), static_cast<size_t>(kN));
}

// ---- LiveSession -----------------------------------------------------------

TEST(LiveSession, KeysCycleModeToggleMirrorRecordAndQuit) {
  LiveSession s({});
  EXPECT_EQ(s.mode(), LiveMode::kClean);
  EXPECT_EQ(s.HandleKey('M'), LiveAction::kMode);
  EXPECT_EQ(s.mode(), LiveMode::kRaw);
  s.HandleKey('M');
  EXPECT_EQ(s.mode(), LiveMode::kBlend);
  s.HandleKey('M');
  EXPECT_EQ(s.mode(), LiveMode::kClean);
  EXPECT_FALSE(s.mirror());
  s.HandleKey('F');
  EXPECT_TRUE(s.mirror());
  s.HandleKey('F');
  EXPECT_FALSE(s.mirror());
  EXPECT_FALSE(s.recording());
  EXPECT_EQ(s.HandleKey('R'), LiveAction::kRecord);
  EXPECT_TRUE(s.recording());
  EXPECT_EQ(s.HandleKey('N'), LiveAction::kNeutral);
  EXPECT_EQ(s.HandleKey('N'), LiveAction::kNeutral);
  EXPECT_EQ(s.neutral_requests(), 2);
  EXPECT_EQ(s.HandleKey('X'), LiveAction::kNone);
  EXPECT_EQ(s.HandleKey(0), LiveAction::kNone);
  EXPECT_FALSE(s.quit());
  EXPECT_NE(s.KeyHelp().find("m mode (clean)"), std::string::npos);
  EXPECT_NE(s.KeyHelp().find("r record (on)"), std::string::npos);
  LiveSession esc({});
  EXPECT_EQ(esc.HandleKey(256), LiveAction::kQuit);
  EXPECT_TRUE(esc.quit());
  LiveSession q({});
  q.HandleKey('Q');
  EXPECT_TRUE(q.quit());
}

TEST(LiveSession, ModeNamesRoundTrip) {
  for (LiveMode m : {LiveMode::kClean, LiveMode::kRaw, LiveMode::kBlend})
    EXPECT_EQ(ParseLiveMode(LiveModeName(m)), m);
  EXPECT_FALSE(ParseLiveMode("mirror").has_value());
}

// The FAPs: clean is the PAD's PEPs with the template file's gain (as
// before), raw the measured PEPs with the measured profile (as `render
// --peps-of`), blend the mix of the two FAP sets.
TEST(LiveSession, RawModeDrawsMeasuredPepsWithTheMeasuredProfile) {
  const PadPepModel model = DefaultPadPepModel();
  const PepFapTemplates& templates = DefaultPepFapTemplates();
  const Pad happy{0.55, 0.24, 0.28};
  Peps measured;
  measured[PepId::k1_1L] = 0.8;
  measured[PepId::k3_1] = 0.5;
  LiveSessionOptions o;
  o.mode = LiveMode::kClean;
  const LiveSession clean_session(o);
  const Faps clean = clean_session.AvatarFapsFor(templates, model, happy, measured);
  const Faps want_clean = AvatarFaps(templates, clean_session.AvatarPeps(model, happy, measured));
  o.mode = LiveMode::kRaw;
  const Faps raw = LiveSession(o).AvatarFapsFor(templates, model, happy, measured);
  const Faps want_raw = AvatarFapsOfMeasured(templates, measured);
  const Faps pad_profile = AvatarFaps(templates, measured);
  o.mode = LiveMode::kBlend;
  o.blend_weight = 0.25;
  const Faps blend = LiveSession(o).AvatarFapsFor(templates, model, happy, measured);
  int differs = 0;
  for (int n = 1; n <= kFapCount; ++n) {
    EXPECT_EQ(clean[n], want_clean[n]) << "FAP " << n;
    EXPECT_EQ(raw[n], want_raw[n]) << "FAP " << n;
    EXPECT_NEAR(blend[n], 0.75 * clean[n] + 0.25 * raw[n], 1e-12) << "FAP " << n;
    if (std::abs(raw[n] - pad_profile[n]) > 1e-9) ++differs;
  }
  EXPECT_GT(differs, 0) << "the measured profile should differ from the PAD profile";
  EXPECT_GT(raw.NonZeroCount(), 0);
}

TEST(LiveSession, ModesChooseTheAvatarsExpression) {
  const PadPepModel model = DefaultPadPepModel();
  const Pad happy{0.55, 0.24, 0.28};
  Peps measured;
  measured[PepId::k1_1L] = 0.8;  // left only
  const Peps clean = PadToPeps(model, happy);
  LiveSessionOptions o;
  o.mode = LiveMode::kClean;
  EXPECT_EQ(LiveSession(o).AvatarPeps(model, happy, measured).values(), clean.values());
  o.mode = LiveMode::kRaw;
  EXPECT_EQ(LiveSession(o).AvatarPeps(model, happy, measured).values(), measured.values());
  // Raw without a face: neutral.
  EXPECT_EQ(LiveSession(o).AvatarPeps(model, happy, std::nullopt).values(), Peps().values());
  o.mode = LiveMode::kBlend;
  o.blend_weight = 0.5;
  const Peps blend = LiveSession(o).AvatarPeps(model, happy, measured);
  for (int i = 0; i < kPepCount; ++i)
    EXPECT_NEAR(blend[PepAt(i)], 0.5 * (clean[PepAt(i)] + measured[PepAt(i)]), 1e-12);
  // Mirror: the left brow's raise moves to the right brow; the pose flips.
  o.mode = LiveMode::kRaw;
  o.mirror = true;
  const LiveSession mirrored(o);
  const Peps m = mirrored.AvatarPeps(model, happy, measured);
  EXPECT_DOUBLE_EQ(m[PepId::k1_1R], 0.8);
  EXPECT_DOUBLE_EQ(m[PepId::k1_1L], 0.0);
  const AvatarPose p = mirrored.PoseFor(0.2, 0.1, -0.05);
  EXPECT_NEAR(p.yaw_deg, -0.2 * 180 / M_PI, 1e-9);
  EXPECT_NEAR(p.pitch_deg, 0.1 * 180 / M_PI, 1e-9);
  EXPECT_NEAR(p.roll_deg, 0.05 * 180 / M_PI, 1e-9);
  const AvatarPose q = LiveSession({}).PoseFor(0.2, 0.1, -0.05);
  EXPECT_NEAR(q.yaw_deg, 0.2 * 180 / M_PI, 1e-9);
}

TEST(LiveView, WindowHasItsPanelsAndSize) {
  LiveView v;
  v.camera_bgr = cv::Mat(360, 640, CV_8UC3, cv::Scalar(10, 200, 30));
  v.avatar_bgr = cv::Mat(480, 640, CV_8UC3, cv::Scalar(200, 180, 170));
  v.keys = "keys";
  v.status = "camera disconnected, waiting";
  const cv::Mat w = ComposeLiveWindow(v);
  EXPECT_EQ(w.cols, kLiveWindowWidth);
  EXPECT_EQ(w.rows, kLiveWindowHeight);
  // Letterboxed camera: black bars above and below, the image in between.
  EXPECT_EQ(w.at<cv::Vec3b>(10, 320), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(w.at<cv::Vec3b>(100, 20), cv::Vec3b(10, 200, 30));
  EXPECT_EQ(w.at<cv::Vec3b>(300, 1200), cv::Vec3b(200, 180, 170));
}

// ---- RecordingWriter --------------------------------------------------------

TEST(RecordingWriter, FramesAreLosslessAndTheSidecarMatches) {
  const fs::path dir = TempDir("writer");
  const std::string video = (dir / "clip.mkv").string();
  RecordingSource src;
  src.is_camera = true;
  src.path = "/dev/video0";
  src.pixel_format = "YUYV";
  src.width_px = 64;
  src.height_px = 48;
  src.fps = 30;
  src.camera = RecordingCamera{"uvcvideo", "Test Cam", "usb-1"};
  RecordingWriterOptions wo;
  wo.flush_every_frames = 4;
  std::vector<cv::Mat> frames;
  std::mt19937 rng(7);
  {
    auto w = RecordingWriter::Open(video, src, wo);
    ASSERT_TRUE(w.ok()) << w.error().message;
    for (int i = 0; i < 10; ++i) {
      cv::Mat m(48, 64, CV_8UC3);
      cv::randu(m, 0, 256);
      frames.push_back(m);
      // Frame 5 was dropped by the source: index and timestamp gap.
      const int index = i < 5 ? i : i + 1;
      ASSERT_TRUE(w->Add(m, 100.0 + index / 30.0, index).ok());
      if (i == 5) {  // flushed periodically: a sidecar exists mid-recording
        const auto mid = ReadJson(RecordingSidecarPath(video));
        EXPECT_EQ(mid["frame_count"], 4);
      }
    }
    cv::Mat wrong(10, 10, CV_8UC3);
    EXPECT_FALSE(w->Add(wrong, 200, 20).ok());
    ASSERT_TRUE(w->Close().ok());
    EXPECT_EQ(w->frame_count(), 10);
  }
  const auto j = ReadJson(RecordingSidecarPath(video));
  EXPECT_EQ(j["schema"], "padface.recording");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["padface_version"], PADFACE_VERSION);
  EXPECT_EQ(j["source"]["kind"], "camera");
  EXPECT_EQ(j["source"]["pixel_format"], "YUYV");
  EXPECT_EQ(j["source"]["width"], 64);
  EXPECT_EQ(j["source"]["camera"]["card"], "Test Cam");
  EXPECT_EQ(j["codec"], "FFV1");
  EXPECT_EQ(j["container"], "matroska");
  EXPECT_EQ(j["frame_count"], 10);
  ASSERT_EQ(j["timestamps_s"].size(), 10u);
  EXPECT_DOUBLE_EQ(j["timestamps_s"][0].get<double>(), 0.0);
  EXPECT_NEAR(j["timestamps_s"][5].get<double>(), 6 / 30.0, 1e-9);
  EXPECT_EQ(j["source_frame_index"][4], 4);
  EXPECT_EQ(j["source_frame_index"][5], 6);
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  cv::Mat m;
  int n = 0;
  while (cap.read(m)) {
    ASSERT_LT(n, 10);
    EXPECT_EQ(cv::norm(m, frames[n], cv::NORM_INF), 0.0) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 10);
}

TEST(RecordingWriter, RefusesUnusableSettings) {
  RecordingSource src;
  src.width_px = 64;
  src.height_px = 48;
  src.fps = 0;
  EXPECT_FALSE(RecordingWriter::Open((TempDir("bad") / "x.mkv").string(), src).ok());
  src.fps = 30;
  EXPECT_FALSE(RecordingWriter::Open("/nonexistent-dir/x.mkv", src).ok());
}

// ---- padface record / live end to end ---------------------------------------

TEST(RecordCli, RecordsAClipLosslesslyWithMatchingSidecar) {
  PADFACE_REQUIRE_DATA_PATH(clip, kClip);
  const fs::path dir = TempDir("record");
  const std::string video = (dir / "clip.mkv").string();
  std::string out;
  ASSERT_EQ(RunCommand(Bin() + " record --source " + clip + " -o " + video, &out), 0) << out;
  EXPECT_NE(out.find("FFV1"), std::string::npos) << out;
  const std::vector<Frame> source = DecodeAll(clip);
  ASSERT_GT(source.size(), 10u);
  const auto j = ReadJson(video + ".json");
  EXPECT_EQ(j["source"]["kind"], "file");
  EXPECT_EQ(j["source"]["pixel_format"], "BGR24");
  EXPECT_EQ(j["source"]["width"], source[0].image_bgr.cols);
  EXPECT_FALSE(j["source"].contains("camera"));
  ASSERT_EQ(j["frame_count"].get<size_t>(), source.size());
  ASSERT_EQ(j["timestamps_s"].size(), source.size());
  for (size_t i = 0; i < source.size(); ++i) {
    EXPECT_NEAR(j["timestamps_s"][i].get<double>(), source[i].timestamp_s - source[0].timestamp_s,
                1e-9);
    EXPECT_EQ(j["source_frame_index"][i].get<int>(), source[i].index);
  }
  const std::vector<Frame> recorded = DecodeAll(video);
  ASSERT_EQ(recorded.size(), source.size());
  for (size_t i = 0; i < source.size(); ++i)
    ASSERT_EQ(cv::norm(recorded[i].image_bgr, source[i].image_bgr, cv::NORM_INF), 0.0)
        << "frame " << i << " is not bit-exact";
  // --seconds stops early.
  ASSERT_EQ(RunCommand(Bin() + " record --source " + clip + " --seconds 1 -o " +
                           (dir / "short.mkv").string(),
                       &out),
            0)
      << out;
  const auto s = ReadJson(dir / "short.mkv.json");
  EXPECT_GE(s["frame_count"].get<int>(), 20);
  EXPECT_LT(s["frame_count"].get<int>(), static_cast<int>(source.size()));
}

TEST(LiveCli, WindowUnderXvfbShowsCameraWithOverlaysAndAvatar) {
  PADFACE_REQUIRE_DATA_PATH(clip, kClip);
  const fs::path dir = TempDir("window");
  const std::string shot = (dir / "live.png").string();
  const std::string rec = (dir / "rec.mkv").string();
  std::string out;
  ASSERT_EQ(RunCommand(std::string(PADFACE_XVFB_RUN) + " -a -s '-screen 0 1280x720x24' " + Bin() +
                           " live --source " + clip + " --seconds 6 --record " + rec +
                           " --screenshot " + shot,
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("frames drawn"), std::string::npos) << out;
  EXPECT_NE(out.find("latency"), std::string::npos) << out;
  const cv::Mat img = cv::imread(shot);
  ASSERT_FALSE(img.empty()) << out;
  ASSERT_EQ(img.cols, kLiveWindowWidth);
  ASSERT_EQ(img.rows, kLiveWindowHeight);
  // The avatar panel is a rendered face, not one flat colour.
  cv::Scalar mean, sd;
  cv::meanStdDev(img(LiveAvatarPanel()), mean, sd);
  EXPECT_GT(sd[0] + sd[1] + sd[2], 30.0);
  // The camera panel shows a frame of the clip (overlays aside): it is much
  // closer to the best-matching letterboxed source frame than to black.
  const cv::Mat cam = img(LiveCameraPanel());
  double best = 1e9;
  for (const Frame& f : DecodeAll(clip)) {
    cv::Mat diff;
    cv::absdiff(cam, Letterbox(f.image_bgr, cam.size()), diff);
    const cv::Scalar m = cv::mean(diff);
    best = std::min(best, (m[0] + m[1] + m[2]) / 3);
  }
  const cv::Scalar black = cv::mean(cam);
  EXPECT_LT(best, 6.0);
  EXPECT_GT((black[0] + black[1] + black[2]) / 3, 4 * best);
  // --record in live: a recording with its sidecar.
  const auto j = ReadJson(rec + ".json");
  EXPECT_GT(j["frame_count"].get<int>(), 30);
  EXPECT_EQ(j["timestamps_s"].size(), j["frame_count"].get<size_t>());
}

TEST(LiveCli, WithoutADisplayWritesTheSideBySideVideo) {
  PADFACE_REQUIRE_DATA_PATH(clip, kClip);
  const fs::path dir = TempDir("headless");
  const std::string video = (dir / "out.mp4").string();
  std::string out;
  ASSERT_EQ(RunCommand("env -u DISPLAY -u WAYLAND_DISPLAY " + Bin() + " live --source " + clip +
                           " --seconds 1 -o " + video,
                       &out),
            0)
      << out;
  EXPECT_NE(out.find(video), std::string::npos) << "says where it went: " << out;
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  EXPECT_EQ(cap.get(cv::CAP_PROP_FRAME_HEIGHT), kSideBySidePx);
  int n = 0;
  cv::Mat m;
  while (cap.read(m)) ++n;
  EXPECT_GE(n, 25);
  EXPECT_LE(n, 31);
  // live takes --no-category-pep-offsets as analyze and replay do.
  const std::string video2 = (dir / "out2.mp4").string();
  EXPECT_EQ(RunCommand("env -u DISPLAY -u WAYLAND_DISPLAY " + Bin() + " live --source " + clip +
                           " --seconds 0.3 --no-category-pep-offsets -o " + video2,
                       &out),
            0)
      << out;
  EXPECT_TRUE(fs::exists(video2)) << out;
}

TEST(LiveCli, BadInputFailsWithNonZeroExit) {
  const fs::path dir = TempDir("bad_input");
  std::string out;
  EXPECT_EQ(RunCommand(Bin() + " live", &out), 2) << out;
  EXPECT_EQ(RunCommand(Bin() + " live --source x.mp4 --mode weird", &out), 2) << out;
  EXPECT_EQ(RunCommand(Bin() + " live --source " + (dir / "missing.mp4").string(), &out), 1) << out;
  EXPECT_NE(out.find("missing.mp4"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(Bin() + " live --camera " + (dir / "video99").string(), &out), 1) << out;
  EXPECT_EQ(RunCommand(Bin() + " record --source x.mp4", &out), 2) << out;  // no -o
  EXPECT_EQ(RunCommand(Bin() + " record --source " + (dir / "missing.mp4").string() + " -o " +
                           (dir / "x.mkv").string(),
                       &out),
            1)
      << out;
  EXPECT_EQ(RunCommand(Bin() + " record -o " + (dir / "x.mkv").string(), &out), 2) << out;
}

}  // namespace
}  // namespace padface::app
