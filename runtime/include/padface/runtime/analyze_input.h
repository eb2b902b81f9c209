// One input of `padface analyze`, end to end: the input opened (one or two
// passes), its outputs as frame sinks (the per-frame CSV, JSON Lines, the
// .fap animation, the re-synthesised video, the report page, and any sink
// the caller adds, e.g. VMC), the frame loop, and what the batch runner
// records. No flags and no printing: progress and the result go to the
// caller, which maps errors to its own words and exit codes.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "padface/core/model_files.h"
#include "padface/core/status.h"
#include "padface/report/analysis_page.h"
#include "padface/runtime/analysis_outputs.h"
#include "padface/runtime/batch.h"
#include "padface/runtime/frame_pipeline.h"
#include "padface/runtime/frame_sink.h"

namespace padface::runtime {

// Which files an input writes, named by its stem in output_dir.
struct AnalyzeOutputs {
  std::string output_dir = ".";
  bool jsonl = false;   // <stem>.pad.jsonl
  bool fap = false;     // <stem>.fap
  bool report = false;  // <stem>.html and its keyframe images
  int keyframes = 5;
  std::string resynth;  // a video of the input | its landmarks | the avatar (one input); empty: none
};

// The files of `input` that its <stem>.done vouches for: the CSV first.
std::vector<std::string> AnalyzeOutputFiles(const AnalyzeOutputs& outputs,
                                            const std::string& input);

struct AnalyzeInputOptions {
  AnalyzeOutputs outputs;
  PipelineOptions pipeline;
  // Video files without a given neutral: the two-pass read (kClipState: the
  // causal read first, then, for a clip whose first pass shows calm face and
  // expression, a second read against its calm frames' neutral with every
  // output rewritten), the one-pass causal read, or the clip posterior
  // (OpenAnalysisInput's first pass, then the read).
  TwoPass two_pass = TwoPass::kClipState;
  bool decode_ahead = false;  // decode on a thread of its own (pays with a core to spare)
  // Inside RunBatch, with a job to spare for this input (BatchSpareJobs() >
  // 0: one clip with -j 2, the last input of a batch): its frames run in
  // two stages on two threads (RunPipelineStaged: the same rows).
  bool staged_when_spare = false;
  // Every input of the batch: no output may name one of them.
  std::vector<std::string> inputs;
  // A further sink per input (e.g. VMC to a VTuber app); null: none. An
  // error fails the input.
  std::function<Expected<std::unique_ptr<FrameSink>>()> extra_sink;
  // After each frame: the input, frames done so far and the input's frame
  // count (<= 0: unknown), for progress. One options object serves every
  // input of a batch (its jobs call this concurrently).
  std::function<void(const std::string& input, int frames, int64_t frame_count)> on_frame;
  // When the default two passes read an input again (its clip shows calm
  // face and expression): on_frame then counts that read's frames from 1.
  // The second read is written beside the causal read's outputs and
  // replaces them only once it has finished, so a stop or an error during
  // it keeps the causal read's files whole (not marked done; should a
  // rename fail part-way, the error says which files hold which read).
  std::function<void(const std::string& input)> on_second_read;
  const std::atomic<bool>* stop = nullptr;
};

// Runs one input through the pipeline into its sinks. `rendering` (the
// avatar shared by the batch's jobs) is needed for the report and resynth
// outputs only. Never throws; a failure is in the result's `error`.
BatchResult AnalyzeInput(const std::string& input, const AnalyzeInputOptions& options,
                         const PepFapTemplates& templates, const PadPepModel& model,
                         AvatarRendering* rendering);

// What an input's results depend on besides the input itself, as
// `<stem>.done` records it (BatchOptions::settings): a re-run with other
// settings redoes the input. `pad_pep`, `pep_fap`: the model files' paths
// (empty: the shipped ones); `gain`: the avatar's --gain.
std::string AnalyzeSettings(const PipelineOptions& pipeline, TwoPass two_pass,
                            const std::string& pad_pep, const std::string& pep_fap,
                            const std::string& gain);

// The inputs of one `analyze` run, checked before anything is read: their
// stems distinct (the outputs are named by them), `resynth` (may be empty)
// naming none of them and given for exactly one input. Errors are usage
// errors naming the option.
Status CheckAnalyzeInputs(const std::vector<std::string>& inputs, const AnalyzeOutputs& outputs);

// One line of progress for a finished input ("[2/6] clip.mp4: done, ...").
std::string BatchProgressLine(const BatchResult& result, size_t finished, size_t total);

// The summary table printed after a batch (input, frames, tracked, mean PAD,
// CSV path), one line per input, header first.
std::string BatchSummaryTable(const std::vector<BatchResult>& results,
                              const AnalyzeOutputs& outputs);

// The batch's index page entries, one per input (links the pages that exist).
std::vector<report::IndexEntry> BatchIndexEntries(const std::vector<BatchResult>& results,
                                                  const AnalyzeOutputs& outputs);

// Writes the batch's index page, `outputs.output_dir`/index.html (atomic),
// from BatchIndexEntries.
Status WriteBatchIndex(const std::vector<BatchResult>& results, const AnalyzeOutputs& outputs);

// Progress by tenths: after frame `frames` of `frame_count` (<= 0: unknown),
// the percentage (10, 20, ... 100) whose tenth this frame passed, else 0
// (also past the end of an underestimated frame count: never above 100).
int TenthPassed(int64_t frames, int64_t frame_count);

}  // namespace padface::runtime
