#include "padface/core/fap_file.h"

#include <cmath>
#include <sstream>

#include "padface/core/io.h"
#include "padface/core/text.h"

namespace padface {
namespace {

std::vector<std::string> Tokens(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

}  // namespace

std::string FormatFapFile(const FapStream& stream) {
  std::ostringstream out;
  out << "# MPEG-4 FAP stream written by padface " << PADFACE_VERSION << "\n";
  out << stream.version << " " << stream.name << " " << stream.fps << " " << stream.frames.size()
      << "\n";
  for (const FapFrame& f : stream.frames) {
    std::ostringstream values;
    values << f.number;
    for (int n = 1; n <= kFapCount; ++n) {
      const long v = (n <= 2) ? 0 : std::lround(f.faps[n]);
      const bool present = n > 2 && (v != 0 || f.mask[n]);
      out << (present ? 1 : 0) << (n < kFapCount ? " " : "\n");
      if (present) values << " " << v;
    }
    out << values.str() << "\n";
  }
  return out.str();
}

Expected<FapStream> ParseFapFile(const std::string& text, const std::string& origin) {
  FapStream s;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool header = false;
  size_t declared = 0;
  std::vector<std::string> mask_tokens;
  int mask_line = 0;
  auto fail = [&](const std::string& what) {
    return Error{origin + ":" + std::to_string(line_no) + ": " + what};
  };
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::vector<std::string> tok = Tokens(t);
    if (!header) {
      if (tok.size() != 4) return fail("header must be '<version> <name> <fps> <frames>'");
      auto fps = ParseDouble(tok[2]);
      auto count = ParseInt(tok[3]);
      if (!fps || *fps <= 0) return fail("frame rate must be a positive number, got '" + tok[2] + "'");
      if (!count || *count < 0) return fail("frame count must be a non-negative integer");
      s.version = tok[0];
      s.name = tok[1];
      s.fps = *fps;
      declared = static_cast<size_t>(*count);
      header = true;
      continue;
    }
    if (mask_tokens.empty()) {
      if (tok.size() != kFapCount) {
        return fail("mask line must hold 68 values, got " + std::to_string(tok.size()));
      }
      for (const std::string& m : tok) {
        if (m != "0" && m != "1") return fail("mask values must be 0 or 1, got '" + m + "'");
      }
      mask_tokens = tok;
      mask_line = line_no;
      continue;
    }
    FapFrame f;
    auto number = ParseInt(tok[0]);
    if (!number) return fail("values line must start with the frame number");
    f.number = static_cast<int>(*number);
    size_t k = 1;
    for (int n = 1; n <= kFapCount; ++n) {
      if (mask_tokens[n - 1] != "1") continue;
      f.mask[n] = true;
      const size_t width = n == 1 ? 4 : (n == 2 ? 6 : 1);
      if (k + width > tok.size()) {
        return fail("values line ends before FAP " + std::to_string(n) + " (mask on line " +
                    std::to_string(mask_line) + ")");
      }
      if (n > 2) {
        auto v = ParseDouble(tok[k]);
        if (!v) return fail("FAP " + std::to_string(n) + ": " + v.error().message);
        f.faps[n] = *v;
      }
      k += width;
    }
    if (k != tok.size()) {
      return fail("values line has " + std::to_string(tok.size() - k) +
                  " values more than its mask (line " + std::to_string(mask_line) + ")");
    }
    s.frames.push_back(f);
    mask_tokens.clear();
  }
  if (!header) return Error{origin + ": no header line (empty FAP file)"};
  if (!mask_tokens.empty()) return Error{origin + ": the file ends after a mask line"};
  if (s.frames.size() != declared) {
    return Error{origin + ": the header declares " + std::to_string(declared) + " frames, found " +
                 std::to_string(s.frames.size())};
  }
  return s;
}

Expected<FapStream> LoadFapFile(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return text.error();
  return ParseFapFile(*text, path);
}

Status SaveFapFile(const std::string& path, const FapStream& stream) {
  return WriteFileAtomic(path, FormatFapFile(stream));
}

}  // namespace padface
