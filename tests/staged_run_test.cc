// RunPipelineStaged (padface/runtime/staged_run.h) against RunPipeline on
// the same inputs: the rows written (CSV and JSON Lines, byte for byte), the
// counts and mean, a stop, a source error and a sink error midway, with and
// without decoding ahead; the tracking of frame t+1 runs on another thread
// while frame t is measured (equal rows are a check against a shared-state
// bug, not a proof that there is no race).
#include <gtest/gtest.h>

#include <atomic>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "padface/capture/frame_source.h"
#include "padface/core/model_files.h"
#include "padface/runtime/frame_sink.h"
#include "padface/runtime/staged_run.h"
#include "test_support.h"

namespace padface::runtime {
namespace {

using capture::Frame;
using capture::FrameSource;

const std::string kClip = test::SourceRoot() + "/recordings/warped_astronaut.mp4";

// A source that fails with an error after `frames` frames of `inner`.
class FailingSource final : public FrameSource {
 public:
  FailingSource(std::unique_ptr<FrameSource> inner, int frames)
      : inner_(std::move(inner)), left_(frames) {}
  Expected<std::optional<Frame>> Next() override {
    if (left_-- <= 0) return Error{"failing source: frame " + std::to_string(count_)};
    ++count_;
    return inner_->Next();
  }
  const capture::SourceInfo& info() const override { return inner_->info(); }

 private:
  std::unique_ptr<FrameSource> inner_;
  int left_, count_ = 0;
};

// Fails its Write on frame `fail_at` (never when negative).
class FailingSink final : public FrameSink {
 public:
  explicit FailingSink(int fail_at) : fail_at_(fail_at) {}
  Status Write(const Frame& f, const PipelineFrame&) override {
    if (f.index == fail_at_) return Error{"failing sink at " + std::to_string(f.index)};
    return Status::Ok();
  }
  Status Finish(bool c) override {
    finished = true;
    complete = c;
    return Status::Ok();
  }
  bool finished = false, complete = false;

 private:
  int fail_at_;
};

// Throws from Next after `frames` frames (the first stage's thread), or from
// Write on frame `sink_at` (the second stage's): an exception, not an error.
class ThrowingSource final : public FrameSource {
 public:
  ThrowingSource(std::unique_ptr<FrameSource> inner, int frames)
      : inner_(std::move(inner)), left_(frames) {}
  Expected<std::optional<Frame>> Next() override {
    if (left_-- <= 0) throw std::runtime_error("source threw");
    return inner_->Next();
  }
  const capture::SourceInfo& info() const override { return inner_->info(); }

 private:
  std::unique_ptr<FrameSource> inner_;
  int left_;
};

class ThrowingSink final : public FrameSink {
 public:
  ThrowingSink(std::ostringstream* rows, int at) : rows_(rows), at_(at) {}
  Status Write(const Frame& f, const PipelineFrame&) override {
    if (f.index == at_) throw std::runtime_error("sink threw at " + std::to_string(f.index));
    *rows_ << f.index << "\n";
    return Status::Ok();
  }

 private:
  std::ostringstream* rows_;
  int at_;
};

// What a run that throws leaves: the exception's message and the rows the
// sink wrote before it.
std::pair<std::string, std::string> RunThrowing(bool staged, int source_after, int sink_at) {
  auto opened = capture::OpenFrameSource(kClip);
  EXPECT_TRUE(opened.ok());
  if (!opened) return {};
  std::unique_ptr<FrameSource> source = std::move(*opened);
  if (source_after >= 0) source = std::make_unique<ThrowingSource>(std::move(source), source_after);
  auto pipeline = FramePipeline::Create(PipelineOptions{}, DefaultPepFapTemplates(),
                                        DefaultPadPepModel(), false);
  EXPECT_TRUE(pipeline.ok());
  if (!pipeline) return {};
  std::ostringstream rows;
  ThrowingSink sink(&rows, sink_at);
  std::string message = "(no exception)";
  try {
    if (staged) {
      RunPipelineStaged(*source, *pipeline, {&sink});
    } else {
      RunPipeline(*source, *pipeline, {&sink});
    }
  } catch (const std::exception& e) {
    message = e.what();
  }
  return {message, rows.str()};
}

TEST(RuntimeStaged, AnExceptionOfEitherStageReachesTheCallerAfterTheFramesBeforeIt) {
  for (const auto& [source_after, sink_at] : {std::pair{7, -1}, std::pair{-1, 5}}) {
    const auto one = RunThrowing(false, source_after, sink_at);
    const auto two = RunThrowing(true, source_after, sink_at);
    EXPECT_EQ(one.first, source_after >= 0 ? "source threw" : "sink threw at 5");
    EXPECT_EQ(two.first, one.first);
    EXPECT_EQ(two.second, one.second);  // the same frames written before it
    EXPECT_FALSE(one.second.empty());
  }
}

struct Outcome {
  std::string csv, jsonl;
  RunStats stats;
  int callbacks = 0;
  bool sink_finished = false, sink_complete = false;
};

struct Case {
  int fail_source_after = -1;  // frames before the source fails; < 0: never
  int fail_sink_at = -1;       // frame index whose Write fails; < 0: never
  int stop_after_index = -1;   // on_frame of this index sets the stop; < 0: never
  bool decode_ahead = false;
};

Outcome RunOnce(const std::string& path, bool staged, const Case& setup) {
  Outcome run;
  auto opened = capture::OpenFrameSource(path);
  EXPECT_TRUE(opened.ok()) << opened.error().message;
  if (!opened) return run;
  std::unique_ptr<FrameSource> source = std::move(*opened);
  if (setup.fail_source_after >= 0)
    source = std::make_unique<FailingSource>(std::move(source), setup.fail_source_after);
  if (setup.decode_ahead) source = capture::DecodeAhead(std::move(source));
  auto pipeline = FramePipeline::Create(PipelineOptions{}, DefaultPepFapTemplates(),
                                        DefaultPadPepModel(), false);
  EXPECT_TRUE(pipeline.ok()) << pipeline.error().message;
  if (!pipeline) return run;
  std::ostringstream csv, jsonl;
  CsvSink csv_sink(&csv);
  TextRowSink jsonl_sink(&jsonl, "", &PadJsonLine);
  FailingSink failing(setup.fail_sink_at);
  std::atomic<bool> stop{false};
  RunOptions ro;
  ro.stop = &stop;
  ro.on_frame = [&](const Frame& f, const PipelineFrame&) {
    ++run.callbacks;
    if (setup.stop_after_index >= 0 && f.index >= setup.stop_after_index) stop = true;
  };
  const std::vector<FrameSink*> sinks = {&csv_sink, &jsonl_sink, &failing};
  run.stats = staged ? RunPipelineStaged(*source, *pipeline, sinks, ro)
                     : RunPipeline(*source, *pipeline, sinks, ro);
  run.csv = csv.str();
  run.jsonl = jsonl.str();
  run.sink_finished = failing.finished;
  run.sink_complete = failing.complete;
  return run;
}

void ExpectSame(const Outcome& a, const Outcome& b) {
  EXPECT_EQ(a.stats.frames, b.stats.frames);
  EXPECT_EQ(a.stats.tracked, b.stats.tracked);
  for (int d = 0; d < 3; ++d) EXPECT_EQ(a.stats.mean_pad[d], b.stats.mean_pad[d]) << d;
  EXPECT_EQ(a.stats.stopped, b.stats.stopped);
  ASSERT_EQ(a.stats.error.has_value(), b.stats.error.has_value());
  if (a.stats.error) {
    EXPECT_EQ(a.stats.error->message, b.stats.error->message);
  }
  EXPECT_EQ(a.callbacks, b.callbacks);
  EXPECT_EQ(a.sink_finished, b.sink_finished);
  EXPECT_EQ(a.sink_complete, b.sink_complete);
  EXPECT_EQ(a.csv, b.csv);  // every row, byte for byte
  EXPECT_EQ(a.jsonl, b.jsonl);
}

TEST(RuntimeStaged, SameRowsAsOneThreadOnAWholeClip) {
  for (const bool ahead : {false, true}) {
    Case s;
    s.decode_ahead = ahead;
    const Outcome one = RunOnce(kClip, false, s), two = RunOnce(kClip, true, s);
    ASSERT_GT(one.stats.frames, 10);
    EXPECT_FALSE(one.stats.error);
    EXPECT_TRUE(one.sink_complete);
    ExpectSame(one, two);
  }
}

TEST(RuntimeStaged, SameRowsOnACremaDClip) {
  // A real face that moves: reacquisition, verification, resampled crops.
  PADFACE_REQUIRE_DATA_PATH(clip, "videos/crema-d/1001_DFA_HAP_XX.flv");
  const Outcome one = RunOnce(clip, false, {}), two = RunOnce(clip, true, {});
  ASSERT_GT(one.stats.frames, 30);
  EXPECT_GT(one.stats.tracked, 0);
  ExpectSame(one, two);
}

TEST(RuntimeStaged, SameStopSourceErrorAndSinkError) {
  Case stop;
  stop.stop_after_index = 9;  // the stop comes from the caller's thread, after frame 9
  const Outcome a = RunOnce(kClip, false, stop), b = RunOnce(kClip, true, stop);
  EXPECT_EQ(a.stats.frames, 10);
  EXPECT_TRUE(a.stats.stopped);
  EXPECT_FALSE(a.sink_complete);
  ExpectSame(a, b);

  Case source;
  source.fail_source_after = 7;  // the error after 7 frames, its rows kept
  const Outcome c = RunOnce(kClip, false, source), d = RunOnce(kClip, true, source);
  EXPECT_EQ(c.stats.frames, 7);
  ASSERT_TRUE(c.stats.error);
  ExpectSame(c, d);
  Case source_ahead = source;
  source_ahead.decode_ahead = true;
  ExpectSame(c, RunOnce(kClip, true, source_ahead));

  Case sink;
  sink.fail_sink_at = 5;
  const Outcome e = RunOnce(kClip, false, sink), f = RunOnce(kClip, true, sink);
  EXPECT_EQ(e.stats.frames, 6);  // counted, then its sink failed
  ASSERT_TRUE(e.stats.error);
  ExpectSame(e, f);
}

}  // namespace
}  // namespace padface::runtime
