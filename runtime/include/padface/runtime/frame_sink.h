#pragma once
// Frame sinks and the one loop over a source: a FrameSource's frames through
// a FramePipeline, every processed frame handed to each sink in turn. The
// outputs of `analyze` and `replay` (CSV, JSON Lines, the MPEG-4 .fap
// animation, and the commands' own sinks: the re-synthesised video, the
// report) implement FrameSink, so a new output (an OSC sender, a socket) is
// one more class, not one more copy of the loop.
// THREAD SAFETY: a run, its pipeline and its sinks belong to one thread.

#include <atomic>
#include <fstream>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/core/fap_file.h"
#include "padface/core/model_files.h"
#include "padface/runtime/frame_pipeline.h"

namespace padface::runtime {

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  // One processed frame, in order. An error stops the run.
  virtual Status Write(const capture::Frame& frame, const PipelineFrame& p) = 0;
  // After the last frame, always (complete: every frame of the source was
  // processed without an error or a stop). A sink that writes at the end
  // writes only when complete; a streaming one closes and checks its file.
  virtual Status Finish(bool complete) {
    (void)complete;
    return Status::Ok();
  }
};

// One line of text per frame after an optional header, to a caller's
// stream, or streamed to a file that keeps the rows written so far when the
// run stops early (flushed every `flush_every` rows).
class TextRowSink : public FrameSink {
 public:
  using RowFunction = std::string (*)(const capture::Frame&, const PipelineFrame&);
  TextRowSink(std::ostream* out, const std::string& header, RowFunction row);
  // Fails naming the path and the reason when it cannot be created.
  static Expected<std::unique_ptr<TextRowSink>> Open(const std::string& path,
                                                     const std::string& header, RowFunction row,
                                                     int flush_every = 25);
  Status Write(const capture::Frame& frame, const PipelineFrame& p) override;
  Status Finish(bool complete) override;

 private:
  TextRowSink(RowFunction row) : row_(row) {}
  std::ofstream file_;
  std::ostream* out_ = nullptr;
  std::string path_;  // empty: a caller's stream
  RowFunction row_;
  int flush_every_ = 0, rows_ = 0;
};

// The per-frame CSV (PadCsvHeader / PadCsvRow).
class CsvSink : public TextRowSink {
 public:
  explicit CsvSink(std::ostream* out) : TextRowSink(out, PadCsvHeader(), &PadCsvRow) {}
  static Expected<std::unique_ptr<TextRowSink>> Open(const std::string& path, int flush_every = 25) {
    return TextRowSink::Open(path, PadCsvHeader(), &PadCsvRow, flush_every);
  }
};

// One JSON object per frame (PadJsonRow), a line each.
std::string PadJsonLine(const capture::Frame& frame, const PipelineFrame& p);
struct JsonlSink {
  static Expected<std::unique_ptr<TextRowSink>> Open(const std::string& path, int flush_every = 25) {
    return TextRowSink::Open(path, "", &PadJsonLine, flush_every);
  }
};

// The re-synthesised animation (estimated PAD -> PEPs by Eq. 3 -> FAPs by
// Eq. 1) as an MPEG-4 .fap file, written atomically when the run completes.
class FapSink : public FrameSink {
 public:
  FapSink(std::string path, std::string name, double fps, const PepFapTemplates& templates,
          const PadPepModel& model);
  Status Write(const capture::Frame& frame, const PipelineFrame& p) override;
  Status Finish(bool complete) override;

 private:
  std::string path_;
  FapStream stream_;
  const PepFapTemplates* templates_;
  const PadPepModel* model_;
};

struct RunOptions {
  // Checked before every frame: true stops the run (not an error).
  const std::atomic<bool>* stop = nullptr;
  // After every frame (e.g. progress).
  std::function<void(const capture::Frame&, const PipelineFrame&)> on_frame;
};

struct RunStats {
  int frames = 0;
  int tracked = 0;               // frames with a face whose PEPs were used
  Pad mean_pad;                  // over the tracked frames
  bool stopped = false;          // RunOptions::stop ended it
  std::optional<Error> error;    // the first error (source, pipeline or sink)
};

// Every frame of `source` through `pipeline` and each sink; then Finish on
// every sink (complete when no error or stop, and at least one frame).
// Returns the counts so far whatever happened: an error is in `error`.
RunStats RunPipeline(capture::FrameSource& source, FramePipeline& pipeline,
                     const std::vector<FrameSink*>& sinks, const RunOptions& options = {});

// The two halves of a run that RunPipeline and RunPipelineStaged share.
// DeliverFrame: one processed frame to every sink, counted in `s`, then
// options.on_frame; false (the error in s->error) when a sink failed.
// EndRun: the mean over the tracked frames, the stop, and Finish on every
// sink (complete when no error or stop and at least one frame).
bool DeliverFrame(const capture::Frame& f, const PipelineFrame& processed,
                  const std::vector<FrameSink*>& sinks, const RunOptions& options, RunStats* s);
void EndRun(const std::vector<FrameSink*>& sinks, const RunOptions& options, RunStats* s);

}  // namespace padface::runtime
