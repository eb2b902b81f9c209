// Forward path timings: PAD -> PEP (Eq. 3) and PEP -> FAP (Eq. 1).
#include <benchmark/benchmark.h>

#include "padface/core/model_files.h"
#include "padface/synth/forward.h"

namespace {

void BM_PadToPeps(benchmark::State& state) {
  const padface::PadPepModel& model = padface::DefaultPadPepModel();
  padface::Pad pad{0.3, -0.2, 0.1};
  for (auto _ : state) {
    benchmark::DoNotOptimize(padface::synth::PadToPeps(model, pad));
    pad.p = -pad.p;
  }
}
BENCHMARK(BM_PadToPeps);

void BM_PepsToFaps(benchmark::State& state) {
  const padface::PepFapTemplates& t = padface::DefaultPepFapTemplates();
  const padface::Peps peps = padface::synth::PadToPeps(padface::DefaultPadPepModel(), {0.5, 0.2, 0.3});
  for (auto _ : state) benchmark::DoNotOptimize(padface::synth::PepsToFaps(t, peps));
}
BENCHMARK(BM_PepsToFaps);

}  // namespace

BENCHMARK_MAIN();
