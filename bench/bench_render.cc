// Avatar timings: per-frame FAP deformation (CPU) and render + readback at
// 640x480 (EGL surfaceless, Mesa llvmpipe: a software rasteriser, so the
// render figure is a CPU figure too). Build time is a one-off.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "padface/core/model_files.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"

namespace {

using namespace padface;
using namespace padface::synth;

const Avatar& TheAvatar() {
  static const Avatar* a = new Avatar(std::move(*Avatar::Build()));
  return *a;
}

Faps HappyFaps() {
  return AvatarFaps(DefaultPepFapTemplates(), PadToPeps(DefaultPadPepModel(), Pad{0.55, 0.24, 0.28}));
}

void BM_AvatarBuild(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(Avatar::Build());
}
BENCHMARK(BM_AvatarBuild)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_DeformPerFrame(benchmark::State& state) {
  const Avatar& a = TheAvatar();
  AvatarFrame frame = a.NeutralFrame();
  Faps f = HappyFaps();
  f[3] = 300;  // jaw too
  f[49] = 8000;  // and a head turn
  for (auto _ : state) {
    a.Deform(f, &frame);
    benchmark::DoNotOptimize(frame.head_positions.data());
  }
  state.counters["vertices"] = static_cast<double>(frame.head_positions.size());
  state.counters["skin_weights"] = static_cast<double>(a.weight_count());
}
BENCHMARK(BM_DeformPerFrame)->Unit(benchmark::kMicrosecond);

void BM_ProjectLandmarks(benchmark::State& state) {
  const Avatar& a = TheAvatar();
  const AvatarFrame frame = a.NeutralFrame();
  const Camera cam{CameraOptions{}};
  for (auto _ : state) benchmark::DoNotOptimize(ProjectLandmarks(a, frame, cam));
}
BENCHMARK(BM_ProjectLandmarks)->Unit(benchmark::kMicrosecond);

void BM_RenderReadback640x480(benchmark::State& state) {
  const Avatar& a = TheAvatar();
  RenderOptions ro;
  ro.samples = static_cast<int>(state.range(0));
  auto hr = HeadlessRenderer::Create(a, ro);
  if (!hr) {
    state.SkipWithError(hr.error().message.c_str());
    return;
  }
  AvatarFrame frame = a.NeutralFrame();
  a.Deform(HappyFaps(), &frame);
  const Camera cam{CameraOptions{}};  // 640x480
  for (auto _ : state) {
    auto img = hr->Render(frame, cam);
    benchmark::DoNotOptimize(img);
  }
  state.SetLabel(hr->context().Describe());
}
BENCHMARK(BM_RenderReadback640x480)->Arg(4)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
