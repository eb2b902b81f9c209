// Fuzz target: the neutral-face profile (the stranger prior's JSON).
#include <cstddef>
#include <cstdint>
#include <string>

#include "padface/tracking/neutral.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto p = padface::tracking::ParseNeutralFacePrior(text, "fuzz.json");
  if (p) (void)padface::tracking::ToJson(*p);
  return 0;
}
