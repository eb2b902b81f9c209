// RunPipelineStaged: see staged_run.h.
#include "padface/runtime/staged_run.h"

#include <algorithm>
#include <exception>
#include <thread>

#include "padface/core/bounded_queue.h"

namespace padface::runtime {
namespace {

using capture::Frame;
using capture::FrameSource;

// What the reading thread hands over, in order: a tracked frame, then the
// source's end, its error, or an exception of the first stage.
struct Item {
  enum Kind { kFrame, kEnd, kError, kException } kind = kEnd;
  Frame frame;
  tracking::TrackedFrame tracked;
  std::optional<Error> error;
  std::exception_ptr exception;
};

// The queue between the two stages (the consumer closes it when it leaves).
using Handover = BoundedQueue<Item>;

// The first stage: every frame of the source read and tracked, in order,
// until the end, an error, an exception, or the consumer leaving.
void ReadAndTrack(FrameSource& source, FramePipeline& pipeline, Handover& out) {
  while (!out.closed()) {
    Item item;
    try {
      auto next = source.Next();
      if (!next) {
        item.kind = Item::kError;
        item.error = next.error();
      } else if (!next->has_value()) {
        item.kind = Item::kEnd;
      } else {
        item.kind = Item::kFrame;
        item.frame = std::move(**next);
        item.tracked = pipeline.Track(item.frame);
      }
    } catch (...) {
      item.kind = Item::kException;
      item.exception = std::current_exception();
    }
    const bool last = item.kind != Item::kFrame;
    if (!out.Push(std::move(item)) || last) return;
  }
}

}  // namespace

RunStats RunPipelineStaged(FrameSource& source, FramePipeline& pipeline,
                           const std::vector<FrameSink*>& sinks, const RunOptions& options,
                           int ahead) {
  if (pipeline.is_still()) return RunPipeline(source, pipeline, sinks, options);
  Handover handover(static_cast<size_t>(std::max(1, ahead)));
  std::thread reader([&] { ReadAndTrack(source, pipeline, handover); });
  // However this thread leaves (the end, an error, a stop, an exception),
  // the reader is released and joined first.
  struct Join {
    Handover& h;
    std::thread& t;
    ~Join() {
      h.Close();
      if (t.joinable()) t.join();
    }
  } join{handover, reader};

  // From here on, RunPipeline's loop with Next() + Process() replaced by
  // the handed-over item + Finish().
  RunStats s;
  while (!(options.stop && options.stop->load())) {
    Item item = handover.Pop();
    if (item.kind == Item::kException) std::rethrow_exception(item.exception);
    if (item.kind == Item::kError) {
      s.error = item.error;
      break;
    }
    if (item.kind == Item::kEnd) break;
    const Frame& f = item.frame;
    auto processed = pipeline.Finish(f, std::move(item.tracked));
    if (!processed) {
      s.error = processed.error();
      break;
    }
    if (!DeliverFrame(f, *processed, sinks, options, &s)) break;
  }
  handover.Close();
  reader.join();
  EndRun(sinks, options, &s);
  return s;
}

}  // namespace padface::runtime
