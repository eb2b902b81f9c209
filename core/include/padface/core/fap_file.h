#pragma once
// MPEG-4 FAP files: the plain-text animation format that MPEG-4 face players
// (e.g. Xface) read.
//
// Layout: '#' lines are comments. The first other line is the header
//   <version> <name> <frame rate> <frame count>
// then, per frame, two lines:
//   a mask line of 68 integers (1: the FAP is present in this frame, else 0)
//   a values line: the frame number, then one value per masked FAP, in FAP
//   order, each in that FAP's own unit (a multiple of the face's FAPU).
// Values are written rounded to integers, as players expect. FAPs 1 (viseme)
// and 2 (expression) are high-level composites: the reader skips their
// tokens (4 and 6) and padface never writes them.
// THREAD SAFETY: pure functions.

#include <string>
#include <vector>

#include "padface/core/faps.h"
#include "padface/core/status.h"

namespace padface {

struct FapFrame {
  int number = 0;  // frame number as written
  Faps faps;       // FAPs not in the mask are 0
  std::array<bool, kFapCount + 1> mask{};  // index 1..68: present in the file
};

struct FapStream {
  std::string version = "2.1";
  std::string name = "padface";
  double fps = 25.0;
  std::vector<FapFrame> frames;
};

// Text of a FAP file. A FAP is masked in a frame when its rounded value is
// non-zero, or when `frame.mask` marks it.
std::string FormatFapFile(const FapStream& stream);
Expected<FapStream> ParseFapFile(const std::string& text, const std::string& origin);
Expected<FapStream> LoadFapFile(const std::string& path);
// Written atomically.
Status SaveFapFile(const std::string& path, const FapStream& stream);

}  // namespace padface
