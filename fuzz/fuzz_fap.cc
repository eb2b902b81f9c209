// Fuzz target: the MPEG-4 .fap text reader, and the writer on what it read.
#include <cstddef>
#include <cstdint>
#include <string>

#include "padface/core/fap_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto s = padface::ParseFapFile(text, "fuzz.fap");
  if (s) (void)padface::FormatFapFile(*s);
  return 0;
}
