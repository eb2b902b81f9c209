#pragma once
// The batch runner behind `padface analyze`: inputs expanded (a folder of
// videos -> its videos; a folder of images stays one image sequence), one
// job per input on a pool of threads, an input's failure reported without
// stopping the others, a stop flag honoured between and inside inputs, and
// resume: <stem>.done, written last when an input finished, holds the
// digests of the settings, the input and every output, so that a re-run
// skips exactly the inputs whose results are still the ones it would write.
// An advisory lock on the output folder keeps a second run out of it.
// What is done to one input (the pipeline and its sinks) is the caller's
// BatchWork; the runner owns the bookkeeping around it.
// THREAD SAFETY: RunBatch calls `work` and `on_done` from its worker threads
// (on_done serialised); `work` must be safe to run on several inputs at once.

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "padface/core/pad.h"
#include "padface/core/status.h"

namespace padface::runtime {

// One input's outcome.
struct BatchResult {
  std::string input;
  int frames = 0, tracked = 0;  // frames processed; with a face used
  Pad mean{};                   // mean PAD over the tracked frames
  std::string error;            // empty: no error
  bool interrupted = false;     // the stop came while it ran (its rows kept, not marked done)
  bool skipped = false;         // already done by an earlier run with these settings
  bool not_started = false;     // the stop came before it began
  bool second_read = false;     // analyze owed it a second read (its clip qualified; read twice
                                // unless a stop or an error came first)
};

struct BatchOptions {
  std::string output_dir = ".";
  bool force = false;  // redo inputs an earlier run finished
  int jobs = 0;        // inputs in parallel; 0: the cores (never more than the inputs)
  const std::atomic<bool>* stop = nullptr;
  // What the results depend on besides the input (settings, models), one
  // "key value" a line: part of <stem>.done, so other settings redo an input.
  std::string settings;
  // The outputs of an input that its <stem>.done vouches for (their digests).
  std::function<std::vector<std::string>(const std::string& input)> outputs;
  // After each input, in the order they finish: progress. `finished` counts
  // from 1 to `total`.
  std::function<void(const BatchResult& result, size_t finished, size_t total)> on_done;
};

// The threads RunBatch uses for `inputs` inputs: `requested` (0: the cores),
// never more than the inputs, at least 1.
int BatchJobs(int requested, size_t inputs);

// One input's work (the pipeline through its sinks): frames, tracked, mean,
// error, interrupted of the result; the runner fills in the rest.
using BatchWork = std::function<BatchResult(const std::string& input)>;

// Called by `work` while RunBatch runs it: 1 if this input holds one of the
// batch's requested jobs (BatchOptions::jobs; 0: the cores) that would
// otherwise idle, else 0. Idle jobs are those started for no input (fewer
// inputs than jobs) and those whose worker found no input left; an input
// claims one when it is taken and gives it back when done, so inputs at
// work plus the jobs they hold never exceed the jobs requested (one clip
// with -j 2: 1; with -j 1: 0; the last inputs of a batch: 1 if another job
// has already finished). A job `work` may use for this input
// (RunPipelineStaged, staged_run.h). 0 outside RunBatch. Thread-safe.
int BatchSpareJobs();

// Folders holding video files expand to those files (sorted by name); other
// inputs stay as they are (a folder of images is one image sequence).
std::vector<std::string> ExpandInputs(const std::vector<std::string>& inputs);
// --shard K/N: a deterministic share of the expanded inputs, for spreading
// one corpus over N machines (a Slurm array): input i (1-based, in the order
// given, which ExpandInputs sorts) belongs to shard ((i - 1) mod N) + 1, so
// the N shards cover every input once.
struct Shard {
  int k = 1, n = 1;  // 1 <= k <= n
};
// Parses "K/N" (1 <= K <= N <= 100000); errors say what is wrong.
Expected<Shard> ParseShard(const std::string& text);
std::vector<std::string> ShardOf(const std::vector<std::string>& inputs, const Shard& shard);

// Outputs are named by the input's stem: fails naming a stem two inputs share.
Status CheckDistinctStems(const std::vector<std::string>& inputs);
// output_dir / (stem of input + suffix).
std::string BatchOutputPath(const std::string& output_dir, const std::string& input,
                            const std::string& suffix);

// True when an earlier run with the same settings finished this very input
// and every output asked for now is the one it wrote (an image folder has no
// digest: never done).
bool AlreadyDone(const BatchOptions& options, const std::string& input);

// Creates output_dir, takes its lock, runs every input (skipping those
// already done unless force) and writes <stem>.done for each that finished
// with frames and no error. Results are in input order. Fails only before
// any input: the folder cannot be created, or another run holds its lock.
Expected<std::vector<BatchResult>> RunBatch(const std::vector<std::string>& inputs,
                                            const BatchOptions& options, const BatchWork& work);

}  // namespace padface::runtime
