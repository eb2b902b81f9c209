#pragma once
// File helpers: whole-file reads and atomic writes.

#include <string>

#include "padface/core/status.h"

namespace padface {

// Reads a whole file; fails with a message naming the path.
Expected<std::string> ReadFile(const std::string& path);

// Writes `contents` to a temporary file beside `path`, flushes it to disk and
// renames it over `path`, so readers see the old or the new file, never a
// partial one.
Status WriteFileAtomic(const std::string& path, const std::string& contents);

}  // namespace padface
