#pragma once
// The puppeteer engine behind `padface live`: a source (camera or file)
// through the FramePipeline into frame sinks, with no window, no key codes
// and no printing. The window and the side-by-side video of `padface live`
// are sinks (runtime/src/live_loop.cc), as CSV, JSON Lines and .fap are
// sinks of `analyze` and `replay` (frame_sink.h): one interface, different
// sources and sinks.
//
// Realtime (PuppeteerOptions::realtime, the window): three threads, newest
// frame wins:
//   capture thread    source.Next() (a file paced by its timestamps, as a
//                     camera would deliver it), recording, reconnect
//       --Mailbox<Captured>-->
//   processing thread FramePipeline (landmarks, pose, PEPs, PAD + sigmas),
//                     neutral calibration
//       --Mailbox<LiveFrame>-->
//   the caller's thread (Run): requests, events, the sinks.
// A stage slower than its input sees the newest frame; the frames it skipped
// are counted (dropped). A source that fails with `reconnect` (a camera that
// went away) is reopened every reconnect_interval_s while the sinks go on
// being shown the state ("camera disconnected, waiting").
// Lockstep (realtime false, the no-display video): the same stages one after
// the other on the caller's thread, every frame in order, unpaced.
//
// Requests (LiveRequest: calibrate, mode, mirror, recording, stop) come from
// any thread through requests() or from a LiveSink's Poll, and are applied
// on the caller's thread between frames. Events (disconnected, reconnected,
// calibration, recording started/stopped, source ended) go to
// PuppeteerOptions::on_event on the caller's thread, never to a stream.
//
// ADDING A SINK (an OSC or VMC sender, a socket): one file.
//   - PAD and PEPs per frame are enough: derive from FrameSink (frame_sink.h)
//     and implement Write(frame, pipeline_frame); it runs unchanged under
//     RunPipeline (analyze, replay) and under the Puppeteer (live).
//   - It needs the puppet's state (the avatar's mode-dependent PEPs and the
//     mirrored pose: PuppetState::AvatarPeps / PoseFor), the status texts,
//     or user input: derive from LiveSink and implement Show(state, frame);
//     Poll(requests) may push LiveRequests (a remote control).
//   Then add it to the vector passed to Run (runtime/src/live_loop.cc's
//   RunLive for `padface live`). Sinks are called on Run's thread only, so a
//   sink needs no locking; a slow sink makes the engine drop frames (newest
//   wins), it never builds a backlog.
// THREAD SAFETY: Run on one thread; requests() from any thread.

#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "padface/runtime/frame_pipeline.h"
#include "padface/runtime/frame_sink.h"
#include "padface/runtime/live_input.h"
#include "padface/runtime/puppet_state.h"

namespace padface::runtime {

using LiveClock = std::chrono::steady_clock;

// A processed frame as a live sink gets it.
struct LiveFrame {
  capture::Frame frame;
  PipelineFrame result;
  LiveClock::time_point arrival;  // when the source handed the frame over
};

// What the engine tells its sinks besides the frame.
struct LiveState {
  const PuppetState* puppet = nullptr;  // mode, mirror, recording (never null in Show)
  std::string status;     // "camera disconnected, waiting" while the source is away; else empty
  std::string info;       // the last calibration message ("neutral: calibrating ...")
  std::string recording;  // the file being recorded; empty when not recording
  uint64_t dropped = 0;   // frames skipped so far (newest wins)
};

// Thread-safe queue of typed requests.
class RequestQueue {
 public:
  void Push(const LiveRequest& r) {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(r);
  }
  std::vector<LiveRequest> TakeAll() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<LiveRequest> out(queue_.begin(), queue_.end());
    queue_.clear();
    return out;
  }

 private:
  std::mutex mutex_;
  std::deque<LiveRequest> queue_;
};

// A sink that sees the puppet's state and may take user input.
class LiveSink : public FrameSink {
 public:
  // Every turn of the engine's loop, before a frame: user input as requests
  // (a window: its keys and its close button).
  virtual void Poll(RequestQueue& requests) { (void)requests; }
  // `frame`: the newest processed frame; nullptr on a turn without one
  // (about every 10 ms while waiting: a display may redraw the state). An
  // error stops the engine.
  virtual Status Show(const LiveState& state, const LiveFrame* frame) = 0;
  // As a plain FrameSink (RunPipeline): Show with the default state.
  Status Write(const capture::Frame& frame, const PipelineFrame& p) override;
};

struct LiveEvent {
  enum class Kind {
    kDisconnected,       // the source failed (reconnect on): waiting for it
    kReconnected,        // ... and is back
    kLooped,             // a file started again (loop)
    kSourceEnded,        // the end of the source
    kCalibrating,        // a neutral calibration started
    kCalibrated,         // ... and gave the neutral
    kCalibrationFailed,  // ... and did not (message says why)
    kRecordingStarted,   // path: the video
    kRecordingStopped,   // path: the video (its .json sidecar beside it)
  };
  Kind kind;
  std::string message;  // for a screen: "camera disconnected, waiting", ...
  std::string path;     // recordings
};
const char* LiveEventName(LiveEvent::Kind kind);

struct PuppeteerOptions {
  LiveSessionOptions session;  // mode, mirror, recording from the start, blend weight
  bool realtime = true;        // threads, newest wins; false: lockstep, every frame
  bool pace = false;           // realtime: deliver a frame no sooner than its timestamp
  bool reconnect = false;      // a source error: wait and reopen (cameras)
  bool loop = false;           // the end of the source: reopen and go on (files)
  double reconnect_interval_s = 1.0;
  // > 0: stop after this long: wall clock when realtime; source time
  // (timestamps) in lockstep.
  double seconds = 0;
  double calibration_s = 2.0;  // kCalibrate: the neutral calibration window, source time
  std::string record;          // the first recording's path (RecordingPath)
  const std::atomic<bool>* stop = nullptr;  // when it becomes true: stop (e.g. SIGINT)
  std::function<void(const LiveEvent&)> on_event;  // on Run's thread
};

// Opens the source again (reconnect, loop).
using SourceOpener = std::function<Expected<OpenedInput>()>;

struct PuppeteerStats {
  int captured = 0;      // frames read from the source
  int processed = 0;     // frames through the pipeline
  int delivered = 0;     // frames shown to the sinks
  uint64_t dropped = 0;  // frames skipped (capture->processing and processing->sinks)
  int disconnects = 0;   // the source failed while streaming (reconnect on)
  int reconnects = 0;    // ... and was opened again
  bool source_ended = false;
  double wall_s = 0;
  // Frame arrival -> every sink done with it, over the delivered frames.
  double latency_median_ms = std::numeric_limits<double>::quiet_NaN();
  double latency_p95_ms = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> recordings;  // files recorded (each with its .json sidecar)
};

class Puppeteer {
 public:
  // `input`: the source already opened (so that a bad one fails before any
  // window); `reopen` opens it again for reconnect and loop (may be empty
  // when neither is on).
  Puppeteer(PuppeteerOptions options, OpenedInput input, SourceOpener reopen,
            FramePipeline pipeline);
  ~Puppeteer();
  Puppeteer(const Puppeteer&) = delete;
  Puppeteer& operator=(const Puppeteer&) = delete;

  // Any thread, before or during Run.
  RequestQueue& requests() { return requests_; }

  // Runs until a stop (request, options.stop, options.seconds), the end of
  // the source (without loop) or an error; then Finish(complete) on every
  // sink (complete: the source ended and no error). Each LiveSink gets
  // Poll/Show, any other FrameSink Write. Returns the figures, or the first
  // error (source, pipeline, recording or sink). Once only.
  Expected<PuppeteerStats> Run(const std::vector<FrameSink*>& sinks);

 private:
  struct Impl;
  PuppeteerOptions options_;
  RequestQueue requests_;
  std::unique_ptr<Impl> impl_;
};

// The n-th recording's path: `first` for n = 0, else with "-<n+1>" before
// the extension; empty `first`: out/recordings/live-<n+1>.mkv.
std::string RecordingPath(const std::string& first, int n);

}  // namespace padface::runtime
