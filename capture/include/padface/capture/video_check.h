#pragma once
// Checks a video file a writer just closed: OpenCV's writers report no
// failure on close (a full disk leaves a file without its index), so the
// file is opened again and its first frame and frame count are checked.

#include <string>

#include "padface/core/status.h"

namespace padface::capture {

// Requires: `path` is a closed video file that should hold `frames` frames.
// Ensures: ok when it opens, its first frame decodes and the container's
// frame count (decoded in full where the container states none) is within 2
// frames or 2% of `frames`;
// otherwise an Error naming `label` (the user's path) and what is wrong.
Status VerifyVideoFile(const std::string& path, const std::string& label, int frames);

}  // namespace padface::capture
