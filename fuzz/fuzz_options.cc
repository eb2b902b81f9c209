// Fuzz target: the option values parsed beyond P,A,D and PEP lists
// (fuzz_cli_values): --gain (global, per group, per PEP), --fap lists,
// --shard K/N, db evaluate --ridge, --vmc-names.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "padface/core/faps.h"
#include "padface/database/db_tools.h"
#include "padface/runtime/batch.h"
#include "padface/runtime/vmc.h"
#include "padface/synth/forward.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // The documented ranges are the oracle: a gain that parses is in (0, 4]
  // for every PEP once combined with an identity base, a shard has
  // 1 <= K <= N, ridge values are finite and >= 0.
  if (auto g = padface::synth::ParseGain(text, padface::synth::ExpressionGain{})) {
    auto check = [](double v) {
      if (std::isfinite(v) && v > 0 && v <= 4) return;
      std::fprintf(stderr, "fuzz_options: a gain of %g accepted\n", v);
      std::abort();
    };
    check(g->global);
    for (double v : g->group) check(v);
    for (double v : g->pep) check(v);
  }
  (void)padface::ParseFapAssignments(text);
  if (auto s = padface::runtime::ParseShard(text)) {
    if (!(1 <= s->k && s->k <= s->n)) {
      std::fprintf(stderr, "fuzz_options: shard %d/%d accepted\n", s->k, s->n);
      std::abort();
    }
  }
  if (auto r = padface::database::ParseRidgeCandidates(text)) {
    for (double v : *r)
      if (!(std::isfinite(v) && v >= 0)) {
        std::fprintf(stderr, "fuzz_options: a ridge of %g accepted\n", v);
        std::abort();
      }
  }
  (void)padface::runtime::ParseVmcNameSet(text);
  return 0;
}
