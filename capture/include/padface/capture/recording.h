#pragma once
// Recordings: a video (FFV1 in Matroska as `padface record` writes it, but any
// video OpenCV decodes) with an optional sidecar JSON at <video path>.json that
// holds the recorded timestamps.
//
// WHAT THIS REPRESENTS: the reading side of a recording. OpenRecording gives a
// FrameSource whose frames carry the RECORDED timestamps (sidecar
// timestamps_s, made relative to the first one), so that replaying a clip
// runs the pipeline on the times the camera gave, not on the container's.
// Without a sidecar it falls back to the container's timestamps, as
// OpenFrameSource does.
//
// SIDECAR FORMAT (version 1; the writer is `padface record`):
//   {"schema": "padface.recording", "version": 1, "padface_version": "...",
//    "source": {"kind": "camera"|"file", "path": "...", "pixel_format": "...",
//               "width": W, "height": H, "fps": F, "camera": {...}},
//    "codec": "FFV1", "container": "matroska", "frame_count": N,
//    "timestamps_s": [N increasing numbers], "source_frame_index": [N ints]}
// A sidecar with another schema or version, a missing or mistyped field,
// frame_count != len(timestamps_s) (or != len(source_frame_index)), or
// timestamps that do not increase is rejected with a message naming the file
// and the field. The decoded frame count is checked against frame_count as
// the video is read: Next() fails at the first frame past frame_count, or at
// the end when fewer frames decoded.
//
// THREAD SAFETY: as FrameSource (one thread per source).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/core/status.h"

namespace padface::capture {

struct RecordingSidecar {
  std::string padface_version;
  std::string source_kind;  // "camera" or "file"
  std::string source_path;
  std::string pixel_format;  // as recorded (may be empty)
  int width_px = 0;
  int height_px = 0;
  double fps = 0.0;
  std::string camera_json;  // the "camera" object as JSON text; empty if absent
  std::string codec;
  std::string container;
  int frame_count = 0;
  std::vector<double> timestamps_s;         // frame_count entries, increasing
  std::vector<int64_t> source_frame_index;  // frame_count entries (empty if absent)
};

// <video path>.json
std::string RecordingSidecarPath(const std::string& video_path);

// Parses and validates a sidecar; `origin` names the file in messages.
Expected<RecordingSidecar> ParseRecordingSidecar(const std::string& json_text,
                                                 const std::string& origin);

// Opens `video_path` and, when <video_path>.json exists, its sidecar (which
// must then be valid). SourceInfo::frame_count and fps come from the sidecar
// when there is one.
Expected<std::unique_ptr<FrameSource>> OpenRecording(const std::string& video_path,
                                                     const SourceOptions& options = {});

// True when OpenRecording found a sidecar for `video_path` (for messages).
bool HasRecordingSidecar(const std::string& video_path);

}  // namespace padface::capture
