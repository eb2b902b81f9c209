#include "padface/runtime/frame_sink.h"

#include <cerrno>
#include <cstring>

#include "padface/synth/forward.h"

namespace padface::runtime {
using synth::PadToPeps;
using synth::PepsToFaps;

using capture::Frame;
using capture::FrameSource;

TextRowSink::TextRowSink(std::ostream* out, const std::string& header, RowFunction row)
    : out_(out), row_(row) {
  *out_ << header;
}

Expected<std::unique_ptr<TextRowSink>> TextRowSink::Open(const std::string& path,
                                                         const std::string& header,
                                                         RowFunction row, int flush_every) {
  std::unique_ptr<TextRowSink> s(new TextRowSink(row));
  s->file_.open(path, std::ios::out | std::ios::trunc);
  if (!s->file_) return Error{path + ": cannot open for writing: " + std::strerror(errno)};
  s->out_ = &s->file_;
  s->path_ = path;
  s->flush_every_ = flush_every;
  *s->out_ << header;
  return s;
}

Status TextRowSink::Write(const Frame& frame, const PipelineFrame& p) {
  *out_ << row_(frame, p);
  if (flush_every_ > 0 && ++rows_ % flush_every_ == 0) out_->flush();
  return Status::Ok();
}

Status TextRowSink::Finish(bool) {
  if (path_.empty()) return out_->good() ? Status::Ok() : Status(Error{"row stream: write failed"});
  file_.close();
  if (!file_) return Error{path_ + ": write failed"};
  return Status::Ok();
}

std::string PadJsonLine(const Frame& frame, const PipelineFrame& p) {
  return PadJsonRow(frame, p).dump() + "\n";
}

FapSink::FapSink(std::string path, std::string name, double fps, const PepFapTemplates& templates,
                 const PadPepModel& model)
    : path_(std::move(path)), templates_(&templates), model_(&model) {
  stream_.name = std::move(name);
  stream_.fps = fps;
}

Status FapSink::Write(const Frame& frame, const PipelineFrame& p) {
  FapFrame ff;
  ff.number = frame.index;
  ff.faps = PepsToFaps(*templates_, PadToPeps(*model_, p.estimate.pad));
  stream_.frames.push_back(std::move(ff));
  return Status::Ok();
}

Status FapSink::Finish(bool complete) {
  if (!complete) return Status::Ok();
  return SaveFapFile(path_, stream_);
}

RunStats RunPipeline(FrameSource& source, FramePipeline& pipeline,
                     const std::vector<FrameSink*>& sinks, const RunOptions& options) {
  RunStats s;
  while (!(options.stop && options.stop->load())) {
    auto next = source.Next();
    if (!next) {
      s.error = next.error();
      break;
    }
    if (!next->has_value()) break;
    const Frame& f = **next;
    auto processed = pipeline.Process(f);
    if (!processed) {
      s.error = processed.error();
      break;
    }
    if (!DeliverFrame(f, *processed, sinks, options, &s)) break;
  }
  EndRun(sinks, options, &s);
  return s;
}

bool DeliverFrame(const Frame& f, const PipelineFrame& processed,
                  const std::vector<FrameSink*>& sinks, const RunOptions& options, RunStats* s) {
  ++s->frames;
  for (FrameSink* sink : sinks) {
    if (Status st = sink->Write(f, processed); !st) {
      s->error = st.error();
      return false;
    }
  }
  if (processed.ok) {
    ++s->tracked;
    for (int d = 0; d < 3; ++d) s->mean_pad[d] += processed.estimate.pad[d];
  }
  if (options.on_frame) options.on_frame(f, processed);
  return true;
}

void EndRun(const std::vector<FrameSink*>& sinks, const RunOptions& options, RunStats* s) {
  s->stopped = options.stop && options.stop->load();
  if (s->tracked > 0)
    for (int d = 0; d < 3; ++d) s->mean_pad[d] /= s->tracked;
  const bool complete = !s->error && !s->stopped && s->frames > 0;
  for (FrameSink* sink : sinks) {
    if (Status st = sink->Finish(complete); !st && !s->error) s->error = st.error();
  }
}

}  // namespace padface::runtime
