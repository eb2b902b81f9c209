#include "padface/runtime/puppeteer.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <thread>

#include "padface/capture/recording_writer.h"
#include "padface/runtime/mailbox.h"

namespace padface::runtime {
namespace {

using capture::Frame;
using capture::RecordingWriter;

double Seconds(LiveClock::duration d) { return std::chrono::duration<double>(d).count(); }

struct Captured {
  Frame frame;
  LiveClock::time_point arrival;
};

void Percentiles(std::vector<double> v, PuppeteerStats* s) {
  if (v.empty()) return;
  std::sort(v.begin(), v.end());
  s->latency_median_ms = v[v.size() / 2];
  s->latency_p95_ms =
      v[std::min(v.size() - 1, static_cast<size_t>(std::ceil(0.95 * v.size())) - 1)];
}

}  // namespace

const char* LiveEventName(LiveEvent::Kind kind) {
  using K = LiveEvent::Kind;
  switch (kind) {
    case K::kDisconnected:
      return "disconnected";
    case K::kReconnected:
      return "reconnected";
    case K::kLooped:
      return "looped";
    case K::kSourceEnded:
      return "source ended";
    case K::kCalibrating:
      return "calibrating";
    case K::kCalibrated:
      return "calibrated";
    case K::kCalibrationFailed:
      return "calibration failed";
    case K::kRecordingStarted:
      return "recording started";
    case K::kRecordingStopped:
      return "recording stopped";
  }
  return "?";
}

Status LiveSink::Write(const Frame& frame, const PipelineFrame& p) {
  const PuppetState puppet{LiveSessionOptions{}};
  LiveState state;
  state.puppet = &puppet;
  const LiveFrame f{frame, p, LiveClock::now()};
  return Show(state, &f);
}

std::string RecordingPath(const std::string& first, int n) {
  namespace fs = std::filesystem;
  if (first.empty()) return fmt::format("out/recordings/live-{}.mkv", n + 1);
  if (n == 0) return first;
  const fs::path p(first);
  return (p.parent_path() /
          fmt::format("{}-{}{}", p.stem().string(), n + 1, p.extension().string()))
      .string();
}

// The three stages and what they share. The capture stage's members belong
// to the capture thread (lockstep: Run's), the processing stage's to the
// processing thread; the atomics, mailboxes and what `mutex` guards are
// shared.
struct Puppeteer::Impl {
  Impl(const PuppeteerOptions& options, OpenedInput in, SourceOpener opener, FramePipeline p)
      : o(options),
        input(std::move(in)),
        reopen(std::move(opener)),
        pipeline(std::move(p)),
        is_camera(input.recording.is_camera) {}

  const PuppeteerOptions& o;
  OpenedInput input;
  SourceOpener reopen;
  FramePipeline pipeline;
  const bool is_camera;  // (input belongs to the capture stage)

  std::atomic<bool> stop{false};
  std::atomic<bool> record_wanted{false};
  std::atomic<int> neutral_requests{0};
  std::atomic<int> reconnects{0};  // processing resets its state when this changes
  std::atomic<int> disconnects{0};
  std::atomic<bool> source_ended{false};
  std::atomic<int> captured{0}, processed{0};
  Mailbox<Captured> frames;
  Mailbox<LiveFrame> results;
  std::mutex mutex;  // guards error, events, recordings
  std::optional<Error> error;
  std::deque<LiveEvent> events;
  std::vector<std::string> recordings;

  bool Stopping() const { return stop || (o.stop && *o.stop); }
  void Fail(const Error& e) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (!error) error = e;
    }
    stop = true;
  }
  bool Failed() {
    std::lock_guard<std::mutex> lock(mutex);
    return error.has_value();
  }
  void Emit(LiveEvent::Kind kind, std::string message, std::string path = {}) {
    std::lock_guard<std::mutex> lock(mutex);
    events.push_back(LiveEvent{kind, std::move(message), std::move(path)});
  }
  void SleepUntil(LiveClock::time_point t) const {
    while (!Stopping() && LiveClock::now() < t)
      std::this_thread::sleep_for(
          std::min<LiveClock::duration>(t - LiveClock::now(), std::chrono::milliseconds(20)));
  }

  // ---- capture --------------------------------------------------------
  LiveClock::time_point origin = LiveClock::now();
  double offset_s = 0;  // added to the source's timestamps (loops, reconnects)
  int index_offset = 0;
  double last_t = 0;
  int last_index = -1;
  std::optional<RecordingWriter> writer;
  int recording_number = 0;

  void CloseWriter() {
    if (!writer) return;
    if (Status st = writer->Close(); !st) Fail(st.error());
    const std::string path = writer->video_path();
    {
      std::lock_guard<std::mutex> lock(mutex);
      recordings.push_back(path);
    }
    Emit(LiveEvent::Kind::kRecordingStopped, "recorded " + path, path);
    writer.reset();
  }

  enum class Step { kFrame, kWaiting, kEnded, kFailed };

  Step CaptureStep(Captured* out) {
    if (!input.source) {  // the source went away: wait for it
      SleepUntil(LiveClock::now() + std::chrono::duration_cast<LiveClock::duration>(
                                        std::chrono::duration<double>(o.reconnect_interval_s)));
      if (Stopping()) return Step::kWaiting;
      auto again = reopen();
      if (!again) return Step::kWaiting;
      input = std::move(*again);
      offset_s = Seconds(LiveClock::now() - origin);
      index_offset = last_index + 1;
      ++reconnects;
      Emit(LiveEvent::Kind::kReconnected, "");
      return Step::kWaiting;
    }
    auto next = input.source->Next();
    if (!next) {
      if (o.reconnect && reopen) {
        CloseWriter();
        input.source.reset();
        ++disconnects;
        Emit(LiveEvent::Kind::kDisconnected,
             std::string(is_camera ? "camera" : "source") +
                 " disconnected, waiting: " + next.error().message);
        return Step::kWaiting;
      }
      Fail(next.error());
      return Step::kFailed;
    }
    if (!next->has_value()) {
      if (o.loop && reopen) {
        auto again = reopen();
        if (!again) {
          Fail(again.error());
          return Step::kFailed;
        }
        input = std::move(*again);
        offset_s = last_t + 1.0 / (input.recording.fps > 0 ? input.recording.fps : 30.0);
        index_offset = last_index + 1;
        Emit(LiveEvent::Kind::kLooped, "");
        return Step::kWaiting;
      }
      source_ended = true;
      Emit(LiveEvent::Kind::kSourceEnded, "");
      return Step::kEnded;
    }
    Frame f = std::move(**next);
    f.index += index_offset;
    f.timestamp_s += offset_s;
    if (!o.realtime && o.seconds > 0 && f.timestamp_s >= o.seconds) {
      stop = true;  // source time is up (not the end of the source)
      return Step::kEnded;
    }
    if (o.realtime && o.pace)
      SleepUntil(origin + std::chrono::duration_cast<LiveClock::duration>(
                              std::chrono::duration<double>(f.timestamp_s)));
    const auto arrival = LiveClock::now();
    last_t = f.timestamp_s;
    last_index = f.index;
    ++captured;
    const bool want = record_wanted;
    if (want && !writer) {
      const std::string path = RecordingPath(o.record, recording_number++);
      std::error_code ec;
      const auto dir = std::filesystem::path(path).parent_path();
      if (!dir.empty()) std::filesystem::create_directories(dir, ec);
      auto w = RecordingWriter::Open(path, input.recording);
      if (!w) {
        Fail(w.error());
        return Step::kFailed;
      }
      writer.emplace(std::move(*w));
      Emit(LiveEvent::Kind::kRecordingStarted, "recording " + path, path);
    } else if (!want && writer) {
      CloseWriter();
    }
    if (writer) {
      if (Status st = writer->Add(f.image_bgr, f.timestamp_s, f.index); !st) {
        Fail(st.error());
        return Step::kFailed;
      }
    }
    *out = Captured{std::move(f), arrival};
    return Step::kFrame;
  }

  void CaptureLoop() {
    while (!Stopping()) {
      Captured c;
      const Step s = CaptureStep(&c);
      if (s == Step::kFrame) frames.Put(std::move(c));
      if (s == Step::kEnded || s == Step::kFailed) break;
    }
    CloseWriter();
    frames.Close();
  }

  // ---- processing -----------------------------------------------------
  int neutral_taken = 0, reconnects_seen = 0;
  std::optional<double> calibration_end;

  bool ProcessStep(Captured c, LiveFrame* out) {
    const double t = c.frame.timestamp_s;
    if (const int r = reconnects; r != reconnects_seen) {
      reconnects_seen = r;
      pipeline.Reset();
      calibration_end.reset();
    }
    if (const int n = neutral_requests; n != neutral_taken) {
      neutral_taken = n;
      pipeline.analyzer().neutral().BeginCalibration(t);
      calibration_end = t + o.calibration_s;
      Emit(LiveEvent::Kind::kCalibrating,
           fmt::format("neutral: calibrating for {:.0f} s, keep a neutral face", o.calibration_s));
    }
    auto p = pipeline.Process(c.frame);
    if (!p) {
      Fail(p.error());
      return false;
    }
    if (calibration_end && t >= *calibration_end) {
      calibration_end.reset();
      if (Status st = pipeline.analyzer().neutral().EndCalibration(t); st)
        Emit(LiveEvent::Kind::kCalibrated, "neutral: calibrated from this face");
      else
        Emit(LiveEvent::Kind::kCalibrationFailed,
             "neutral calibration failed: " + st.error().message);
    }
    ++processed;
    *out = LiveFrame{std::move(c.frame), std::move(*p), c.arrival};
    return true;
  }

  void ProcessLoop() {
    while (true) {
      auto c = frames.Take(std::chrono::milliseconds(100));
      if (!c) {
        if (frames.closed()) break;
        continue;
      }
      LiveFrame f;
      if (!ProcessStep(std::move(*c), &f)) break;
      results.Put(std::move(f));
    }
    results.Close();
  }

  // ---- Run's thread ---------------------------------------------------
  // The events so far into `state` and to on_event.
  void DrainEvents(LiveState* state) {
    std::deque<LiveEvent> taken;
    {
      std::lock_guard<std::mutex> lock(mutex);
      taken.swap(events);
    }
    using K = LiveEvent::Kind;
    for (const LiveEvent& e : taken) {
      switch (e.kind) {
        case K::kDisconnected:
          state->status = is_camera ? "camera disconnected, waiting"
                                                    : "source disconnected, waiting";
          break;
        case K::kReconnected:
          state->status.clear();
          break;
        case K::kCalibrating:
        case K::kCalibrated:
        case K::kCalibrationFailed:
          state->info = e.message;
          break;
        case K::kRecordingStarted:
          state->recording = e.path;
          break;
        case K::kRecordingStopped:
          state->recording.clear();
          break;
        case K::kLooped:
        case K::kSourceEnded:
          break;
      }
      if (o.on_event) o.on_event(e);
    }
  }
};

Puppeteer::Puppeteer(PuppeteerOptions options, OpenedInput input, SourceOpener reopen,
                     FramePipeline pipeline)
    : options_(std::move(options)),
      impl_(std::make_unique<Impl>(options_, std::move(input), std::move(reopen),
                                   std::move(pipeline))) {}

Puppeteer::~Puppeteer() = default;

Expected<PuppeteerStats> Puppeteer::Run(const std::vector<FrameSink*>& sinks) {
  Impl& m = *impl_;
  const PuppeteerOptions& o = options_;
  std::vector<LiveSink*> live(sinks.size(), nullptr);
  for (size_t i = 0; i < sinks.size(); ++i) live[i] = dynamic_cast<LiveSink*>(sinks[i]);
  PuppetState puppet(o.session);
  m.record_wanted = puppet.recording();
  LiveState state;
  state.puppet = &puppet;
  PuppeteerStats stats;
  std::vector<double> latencies;
  const auto start = LiveClock::now();
  m.origin = start;
  std::thread capture, processing;
  if (o.realtime) {
    capture = std::thread([&m] { m.CaptureLoop(); });
    processing = std::thread([&m] { m.ProcessLoop(); });
  }
  while (true) {
    for (LiveSink* s : live)
      if (s) s->Poll(requests_);
    for (const LiveRequest& r : requests_.TakeAll()) {
      puppet.Apply(r);
      if (r.kind == LiveRequest::Kind::kCalibrate) ++m.neutral_requests;
      m.record_wanted = puppet.recording();
    }
    if (puppet.quit() || m.Stopping() || m.Failed()) break;
    if (o.realtime && o.seconds > 0 && Seconds(LiveClock::now() - start) >= o.seconds) break;
    std::optional<LiveFrame> frame;
    if (o.realtime) {
      frame = m.results.Take(std::chrono::milliseconds(10));
      if (!frame && m.results.closed()) break;  // the source ended (or failed)
    } else {
      Captured c;
      const Impl::Step s = m.CaptureStep(&c);
      if (s == Impl::Step::kEnded || s == Impl::Step::kFailed) break;
      if (s == Impl::Step::kFrame) {
        frame.emplace();
        if (!m.ProcessStep(std::move(c), &*frame)) break;
      }
    }
    m.DrainEvents(&state);
    state.dropped = m.frames.dropped() + m.results.dropped();
    Status shown = Status::Ok();
    for (size_t i = 0; i < sinks.size() && shown; ++i) {
      if (live[i])
        shown = live[i]->Show(state, frame ? &*frame : nullptr);
      else if (frame)
        shown = sinks[i]->Write(frame->frame, frame->result);
    }
    if (!shown) {
      m.Fail(shown.error());
      break;
    }
    if (frame) {
      ++stats.delivered;
      latencies.push_back(1e3 * Seconds(LiveClock::now() - frame->arrival));
    }
  }
  stats.wall_s = Seconds(LiveClock::now() - start);
  m.stop = true;
  if (capture.joinable()) capture.join();
  if (processing.joinable()) processing.join();
  if (!o.realtime) m.CloseWriter();
  m.DrainEvents(&state);
  const bool complete = m.source_ended && !m.Failed();
  for (FrameSink* s : sinks) {
    if (Status st = s->Finish(complete); !st) m.Fail(st.error());
  }
  stats.captured = m.captured;
  stats.processed = m.processed;
  stats.dropped = m.frames.dropped() + m.results.dropped();
  stats.disconnects = m.disconnects;
  stats.reconnects = m.reconnects;
  stats.source_ended = m.source_ended;
  stats.recordings = m.recordings;
  Percentiles(std::move(latencies), &stats);
  if (m.error) return *m.error;
  return stats;
}

}  // namespace padface::runtime
