// Fuzz target: the CSV reader and the readers built on it: PEP rows
// (estimate), PAD + PEP samples (fit, train) and cell numbers.
#include <cstddef>
#include <cstdint>
#include <string>

#include "padface/core/csv.h"
#include "padface/inverse/fit.h"
#include "padface/inverse/pep_rows.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto t = padface::CsvTable::Parse(text, "fuzz.csv");
  if (!t) return 0;
  for (size_t r = 0; r < t->rows() && r < 16; ++r)
    for (size_t c = 0; c < t->header().size(); ++c) {
      (void)t->Number(r, c);
      (void)padface::CsvField(t->At(r, c));
    }
  (void)padface::inverse::ParsePepRows(*t);
  (void)padface::inverse::SamplesFromTable(*t);
  return 0;
}
