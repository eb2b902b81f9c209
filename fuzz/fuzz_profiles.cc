// Fuzz target: the files a user hands to the neutral-face stages: a neutral
// profile (`calibrate -o`, `--neutral me.neutral.json`), a stranger model
// (`--stranger-model`, `neutral train -o`), the shape samples CSV (`neutral
// shapes` / `neutral train`), and a VMC blendshape mapping (`--vmc-mapping`).
// Oracle beyond "no crash": whatever parses must write out as text that
// parses again (a profile or model the program accepted and then saved must
// stay readable).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "padface/runtime/vmc.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/stranger_model.h"

namespace {
void Require(bool ok, const char* what, const std::string& why) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_profiles: %s did not read back: %s\n", what, why.c_str());
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace t = padface::tracking;
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (auto face = t::ParseNeutralProfile(text, "fuzz.json")) {
    auto again = t::ParseNeutralProfile(t::NeutralProfileJson(*face, "fuzz"), "again.json");
    Require(again.ok(), "a neutral profile", again.ok() ? "" : again.error().message);
  }
  if (auto model = t::ParseStrangerNeutralModel(text, "fuzz.json")) {
    auto again = t::ParseStrangerNeutralModel(t::ToJson(*model), "again.json");
    Require(again.ok(), "a stranger model", again.ok() ? "" : again.error().message);
  }
  if (auto samples = t::ParseShapeSamplesCsv(text, "fuzz.csv")) {
    auto again = t::ParseShapeSamplesCsv(t::FormatShapeSamplesCsv(*samples), "again.csv");
    Require(again.ok(), "shape samples", again.ok() ? "" : again.error().message);
  }
  (void)padface::runtime::ParseVmcMapping(text, "fuzz.json");
  return 0;
}
