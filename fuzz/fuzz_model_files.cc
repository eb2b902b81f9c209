// Fuzz target: the versioned model files (PEP -> FAP templates, PAD -> PEP
// model): both parsers on every input, and the writer on what they accept.
#include <cstddef>
#include <cstdint>
#include <string>

#include "padface/core/model_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (auto m = padface::ParsePadPepModel(text, "fuzz.json")) (void)padface::ToJson(*m);
  if (auto t = padface::ParsePepFapTemplates(text, "fuzz.json")) (void)padface::ToJson(*t);
  return 0;
}
