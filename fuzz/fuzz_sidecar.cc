// Fuzz target: recording sidecars (<clip>.json).
#include <cstddef>
#include <cstdint>
#include <string>

#include "padface/capture/recording.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)padface::capture::ParseRecordingSidecar(text, "fuzz.json");
  return 0;
}
