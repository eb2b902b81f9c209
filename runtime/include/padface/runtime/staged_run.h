#pragma once
// RunPipelineStaged: RunPipeline (frame_sink.h) on two threads for one
// input, for when a core would otherwise idle (one clip with -j 2, a
// batch's last inputs: BatchSpareJobs). A thread of its own reads the source
// and runs the first stage of every frame (FramePipeline::Track: the tracker
// and the head pose), `ahead` frames queued plus the one being tracked
// ahead of the second stage; the caller's thread runs the
// second (FramePipeline::Finish: pupils, neutral, PEPs, PAD) and the sinks,
// in frame order. Each stage stays sequential and the two share no mutable
// state (by construction: FaceAnalyzer's Observe and Measure touch disjoint
// members; equal rows in the RuntimeStaged tests are a check, not a proof of
// the absence of a race), so the rows, the sinks' calls, the counts, the
// stop and the first error are RunPipeline's.
// Stills (FramePipeline::is_still) run as RunPipeline runs them, on the
// caller's thread.
// THREAD SAFETY: while it runs, `source` and the pipeline's first stage
// belong to its reading thread, the pipeline's second stage and the sinks
// to the caller's; the caller must not touch any of them until it returns.
// `options.on_frame` and `options.stop` are used from the caller's thread
// only (after a stop the reader may have tracked up to `ahead` + 1 frames more,
// which are dropped, as are the frames read after an error of the second
// stage). An exception of either stage reaches the caller after the frames
// before it, as with RunPipeline (test: RuntimeStaged.AnExceptionOfEither
// StageReachesTheCallerAfterTheFramesBeforeIt).

#include "padface/runtime/frame_sink.h"

namespace padface::runtime {

RunStats RunPipelineStaged(capture::FrameSource& source, FramePipeline& pipeline,
                           const std::vector<FrameSink*>& sinks, const RunOptions& options = {},
                           int ahead = 4);

}  // namespace padface::runtime
