// The puppeteer engine (padface/runtime/puppeteer.h) in-process, without GL
// or a window: a fake FrameSource (blank frames, optionally failing after a
// few, like an unplugged camera) and test sinks. Typed requests (mode,
// mirror, calibrate, record, stop), newest frame wins, reconnect after the
// source fails, a stop from another thread.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <opencv2/core.hpp>
#include <thread>

#include "padface/runtime/puppeteer.h"

namespace padface::runtime {
namespace {

using capture::Frame;
using capture::FrameSource;
using capture::SourceInfo;

namespace fs = std::filesystem;

// `frames` blank 160x120 frames at 30 fps; with fail_after >= 0, an error
// instead of frame `fail_after` (then the source is unusable).
class FakeSource : public FrameSource {
 public:
  FakeSource(int frames, int fail_after) : frames_(frames), fail_after_(fail_after) {
    info_.path = "fake";
    info_.width_px = 160;
    info_.height_px = 120;
    info_.fps = 30;
    info_.frame_count = frames;
  }
  Expected<std::optional<Frame>> Next() override {
    if (i_ == fail_after_) return Error{"fake: unplugged"};
    if (i_ >= frames_) return std::optional<Frame>();
    Frame f;
    f.index = i_;
    f.timestamp_s = i_ / 30.0;
    f.image_bgr = cv::Mat(120, 160, CV_8UC3, cv::Scalar(40 + i_ % 100, 90, 140));
    ++i_;
    return std::optional<Frame>(std::move(f));
  }
  const SourceInfo& info() const override { return info_; }

 private:
  int frames_, fail_after_, i_ = 0;
  SourceInfo info_;
};

OpenedInput Fake(int frames, int fail_after = -1) {
  OpenedInput in;
  in.source = std::make_unique<FakeSource>(frames, fail_after);
  in.recording.path = "fake";
  in.recording.width_px = 160;
  in.recording.height_px = 120;
  in.recording.fps = 30;
  return in;
}

FramePipeline Pipeline() {
  auto p = FramePipeline::Create(PipelineOptions{}, DefaultPepFapTemplates(), DefaultPadPepModel(),
                                 false);
  EXPECT_TRUE(p.ok()) << p.error().message;
  return std::move(*p);
}

// Records what it is shown; can ask for requests on its next Poll and sleep
// on every frame (a slow display).
class TestSink : public LiveSink {
 public:
  void Poll(RequestQueue& requests) override {
    for (const LiveRequest& r : pending) requests.Push(r);
    pending.clear();
    ++polls;
  }
  Status Show(const LiveState& state, const LiveFrame* f) override {
    statuses.push_back(state.status);
    if (!f) return Status::Ok();
    indices.push_back(f->frame.index);
    timestamps.push_back(f->frame.timestamp_s);
    modes.push_back(state.puppet->mode());
    mirrors.push_back(state.puppet->mirror());
    recording = state.recording;
    if (on_frame) on_frame(*this, *f);
    if (sleep_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms));
    return Status::Ok();
  }
  Status Finish(bool complete) override {
    finished = true;
    this->complete = complete;
    return Status::Ok();
  }
  std::vector<LiveRequest> pending;
  std::function<void(TestSink&, const LiveFrame&)> on_frame;
  int sleep_ms = 0, polls = 0;
  std::vector<int> indices;
  std::vector<double> timestamps;
  std::vector<LiveMode> modes;
  std::vector<bool> mirrors;
  std::vector<std::string> statuses;
  std::string recording;
  bool finished = false, complete = false;
};

// A plain FrameSink (as CSV or an OSC sender would be).
class CountingSink : public FrameSink {
 public:
  Status Write(const Frame& f, const PipelineFrame&) override {
    indices.push_back(f.index);
    return Status::Ok();
  }
  std::vector<int> indices;
};

TEST(Puppeteer, LockstepDeliversEveryFrameInOrderAndAppliesRequests) {
  PuppeteerOptions o;
  o.realtime = false;
  Puppeteer engine(o, Fake(12), nullptr, Pipeline());
  engine.requests().Push(LiveRequest::SetMode(LiveMode::kRaw));
  engine.requests().Push(LiveRequest::ToggleMirror());
  TestSink sink;
  sink.on_frame = [](TestSink& s, const LiveFrame& f) {
    if (f.frame.index == 5) s.pending.push_back(LiveRequest::NextMode());  // raw -> blend
    if (f.frame.index == 7) s.pending.push_back(LiveRequest::Stop());
  };
  CountingSink plain;
  auto stats = engine.Run({&sink, &plain});
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  EXPECT_EQ(sink.indices, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(plain.indices, sink.indices);  // a plain FrameSink gets the same frames
  EXPECT_EQ(stats->delivered, 8);
  EXPECT_EQ(stats->captured, 8);
  EXPECT_EQ(stats->processed, 8);
  EXPECT_EQ(stats->dropped, 0u);
  EXPECT_FALSE(stats->source_ended);
  for (int i = 0; i <= 5; ++i) EXPECT_EQ(sink.modes[i], LiveMode::kRaw) << i;
  EXPECT_EQ(sink.modes[6], LiveMode::kBlend);
  for (bool m : sink.mirrors) EXPECT_TRUE(m);
  EXPECT_TRUE(sink.finished);
  EXPECT_FALSE(sink.complete);  // stopped, not the end of the source
}

TEST(Puppeteer, LockstepToTheEndIsCompleteAndSecondsAreSourceTime) {
  {
    PuppeteerOptions o;
    o.realtime = false;
    Puppeteer engine(o, Fake(6), nullptr, Pipeline());
    TestSink sink;
    auto stats = engine.Run({&sink});
    ASSERT_TRUE(stats.ok());
    EXPECT_EQ(sink.indices.size(), 6u);
    EXPECT_TRUE(stats->source_ended);
    EXPECT_TRUE(sink.complete);
  }
  PuppeteerOptions o;
  o.realtime = false;
  o.seconds = 0.25;  // frames at t < 0.25 s: 0..7
  Puppeteer engine(o, Fake(30), nullptr, Pipeline());
  TestSink sink;
  auto stats = engine.Run({&sink});
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(sink.indices.size(), 8u);
  EXPECT_FALSE(sink.complete);
}

TEST(Puppeteer, CalibrationRequestSpansItsWindowOfSourceTime) {
  PuppeteerOptions o;
  o.realtime = false;
  o.calibration_s = 0.31;
  TestSink sink;
  std::vector<std::pair<LiveEvent::Kind, int>> events;  // and the last frame shown before it
  o.on_event = [&](const LiveEvent& e) {
    events.emplace_back(e.kind, sink.indices.empty() ? -1 : sink.indices.back());
  };
  Puppeteer engine(o, Fake(20), nullptr, Pipeline());
  sink.on_frame = [](TestSink& s, const LiveFrame& f) {
    if (f.frame.index == 2) s.pending.push_back(LiveRequest::Calibrate());
  };
  auto stats = engine.Run({&sink});
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  ASSERT_GE(events.size(), 3u);
  // Requested after frame 2: begins with frame 3 (t = 0.1 s), ends with the
  // first frame at t >= 0.41 s (frame 13); blank frames have no face, so it
  // fails (and says so).
  EXPECT_EQ(events[0].first, LiveEvent::Kind::kCalibrating);
  EXPECT_EQ(events[0].second, 2);
  EXPECT_TRUE(events[1].first == LiveEvent::Kind::kCalibrationFailed ||
              events[1].first == LiveEvent::Kind::kCalibrated);
  EXPECT_EQ(events[1].second, 12);
  EXPECT_EQ(events.back().first, LiveEvent::Kind::kSourceEnded);
  EXPECT_EQ(sink.indices.size(), 20u);
}

TEST(Puppeteer, NewestFrameWinsWhenTheSinkIsSlow) {
  PuppeteerOptions o;  // realtime, unpaced: the source outruns the sink
  Puppeteer engine(o, Fake(40), nullptr, Pipeline());
  TestSink sink;
  sink.sleep_ms = 25;
  auto stats = engine.Run({&sink});
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  EXPECT_EQ(stats->captured, 40);
  EXPECT_LT(stats->delivered, 40);
  EXPECT_GT(stats->dropped, 0u);
  // Every frame was either dropped at a mailbox or delivered; what was
  // delivered is in order and ends with the newest.
  EXPECT_EQ(stats->delivered + static_cast<int>(stats->dropped), 40);
  ASSERT_FALSE(sink.indices.empty());
  for (size_t i = 1; i < sink.indices.size(); ++i) EXPECT_LT(sink.indices[i - 1], sink.indices[i]);
  EXPECT_EQ(sink.indices.back(), 39);
  EXPECT_TRUE(stats->source_ended);
  EXPECT_TRUE(sink.complete);
}

TEST(Puppeteer, ReconnectsAfterTheSourceFails) {
  PuppeteerOptions o;
  o.pace = true;  // timestamps ahead of the wall clock would not increase across the reopen
  o.reconnect = true;
  o.reconnect_interval_s = 0.05;
  std::vector<LiveEvent::Kind> events;
  o.on_event = [&](const LiveEvent& e) { events.push_back(e.kind); };
  int openings = 0;
  // The first source streams 8 frames then fails; the reopened one streams
  // 8 and ends.
  Puppeteer engine(o, Fake(100, 8), [&]() -> Expected<OpenedInput> {
    ++openings;
    return Fake(8);
  }, Pipeline());
  TestSink sink;
  auto stats = engine.Run({&sink});
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  EXPECT_EQ(openings, 1);
  EXPECT_EQ(stats->disconnects, 1);
  EXPECT_EQ(stats->reconnects, 1);
  EXPECT_EQ(stats->captured, 16);
  EXPECT_TRUE(stats->source_ended);
  EXPECT_EQ(events, (std::vector<LiveEvent::Kind>{LiveEvent::Kind::kDisconnected,
                                                  LiveEvent::Kind::kReconnected,
                                                  LiveEvent::Kind::kSourceEnded}));
  // The sinks were shown the wait; indices go on after the reopen and the
  // timestamps increase across it.
  EXPECT_NE(std::find(sink.statuses.begin(), sink.statuses.end(), "source disconnected, waiting"),
            sink.statuses.end());
  EXPECT_EQ(sink.statuses.back(), "");
  ASSERT_FALSE(sink.indices.empty());
  EXPECT_EQ(sink.indices.back(), 15);
  for (size_t i = 1; i < sink.timestamps.size(); ++i)
    EXPECT_LT(sink.timestamps[i - 1], sink.timestamps[i]);
}

TEST(Puppeteer, SourceFailureWithoutReconnectIsTheError) {
  PuppeteerOptions o;
  o.realtime = false;
  Puppeteer engine(o, Fake(100, 3), nullptr, Pipeline());
  TestSink sink;
  auto stats = engine.Run({&sink});
  ASSERT_FALSE(stats.ok());
  EXPECT_NE(stats.error().message.find("fake: unplugged"), std::string::npos);
  EXPECT_EQ(sink.indices.size(), 3u);
  EXPECT_TRUE(sink.finished);
  EXPECT_FALSE(sink.complete);
}

TEST(Puppeteer, StopRequestFromAnotherThreadEndsARealtimeRun) {
  PuppeteerOptions o;
  o.pace = true;  // 30 fps: the 100000 frames would take an hour
  Puppeteer engine(o, Fake(100000), nullptr, Pipeline());
  TestSink sink;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    engine.requests().Push(LiveRequest::Stop());
  });
  const auto t0 = std::chrono::steady_clock::now();
  auto stats = engine.Run({&sink});
  stopper.join();
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_GT(stats->delivered, 0);
  EXPECT_FALSE(stats->source_ended);
  EXPECT_FALSE(sink.complete);
}

TEST(Puppeteer, RecordingRequestsStartAndStopARecording) {
  const fs::path dir = fs::temp_directory_path() / ("padface_puppeteer_rec_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  PuppeteerOptions o;
  o.realtime = false;
  o.record = (dir / "take.mkv").string();
  std::vector<LiveEvent> events;
  o.on_event = [&](const LiveEvent& e) { events.push_back(e); };
  Puppeteer engine(o, Fake(12), nullptr, Pipeline());
  TestSink sink;
  std::vector<std::string> shown;
  sink.on_frame = [&](TestSink& s, const LiveFrame& f) {
    shown.push_back(s.recording);
    if (f.frame.index == 1) s.pending.push_back(LiveRequest::SetRecording(true));
    if (f.frame.index == 5) s.pending.push_back(LiveRequest::ToggleRecording());  // off
  };
  auto stats = engine.Run({&sink});
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  ASSERT_EQ(stats->recordings.size(), 1u);
  EXPECT_EQ(stats->recordings[0], o.record);
  EXPECT_TRUE(fs::exists(o.record));
  EXPECT_TRUE(fs::exists(o.record + ".json"));
  EXPECT_EQ(shown[1], "");
  EXPECT_EQ(shown[2], o.record);  // frames 2..5 recorded
  EXPECT_EQ(shown[5], o.record);
  EXPECT_EQ(shown[6], "");
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events[0].kind, LiveEvent::Kind::kRecordingStarted);
  EXPECT_EQ(events[1].kind, LiveEvent::Kind::kRecordingStopped);
  fs::remove_all(dir);
}

TEST(Puppeteer, RecordingPathsNumberTheTakes) {
  EXPECT_EQ(RecordingPath("", 0), "out/recordings/live-1.mkv");
  EXPECT_EQ(RecordingPath("a/take.mkv", 0), "a/take.mkv");
  EXPECT_EQ(RecordingPath("a/take.mkv", 2), "a/take-3.mkv");
}

}  // namespace
}  // namespace padface::runtime
