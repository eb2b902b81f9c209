// Fuzz target: the regression check's inputs. The input is either a manifest
// (recordings/regression.json: fields, paths, tolerances) or, split at the
// first form feed, a golden and a replay CSV that are compared as
// `replay --compare` does (drift per quantity, NaN and infinite cells,
// missing columns, frame-count mismatch) with the default tolerances.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "padface/core/csv.h"
#include "padface/runtime/regression.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const size_t split = text.find('\f');
  if (split == std::string::npos) {
    std::vector<std::string> missing;
    (void)padface::runtime::ParseManifest(text, "/nonexistent/fuzz/regression.json",
                                          "/nonexistent/fuzz-data", &missing);
    return 0;
  }
  auto golden = padface::CsvTable::Parse(text.substr(0, split), "golden.csv");
  auto actual = padface::CsvTable::Parse(text.substr(split + 1), "actual.csv");
  if (!golden || !actual) return 0;
  auto c = padface::runtime::Compare(*golden, *actual);
  if (c) (void)padface::runtime::Failures(*c, padface::runtime::DefaultTolerances());
  return 0;
}
