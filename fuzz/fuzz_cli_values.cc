// Fuzz target: the CLI's value parsers: P,A,D, PEP lists (3.1=0.6,1.1L=0.5),
// numbers and integers, and comma lists (--tol).
#include <cstddef>
#include <cstdint>
#include <string>

#include "padface/core/pad.h"
#include "padface/core/peps.h"
#include "padface/core/text.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)padface::ParsePad(text);
  (void)padface::ParsePepAssignments(text);
  (void)padface::ParseDouble(text);
  (void)padface::ParseInt(text);
  for (const std::string& part : padface::SplitTrim(text, ',')) {
    const size_t eq = part.find('=');
    if (eq != std::string::npos) (void)padface::ParseDouble(part.substr(eq + 1));
  }
  (void)padface::CheckJsonNesting(text, padface::kMaxJsonNesting, "fuzz");
  return 0;
}
