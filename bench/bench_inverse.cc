// Estimator timings: microseconds per frame of PadEstimator / PadFilter on
// one thread, multi-start included, with and without the covariance.
// Prints median and p90 over a fixed set of synthetic frames (seeded):
// a random quadratic model, PADs uniform in [-0.9, 0.9]^3, PEP noise of the
// model's residual_sd, 1 outlier PEP in every 5th frame, 2 missing PEPs in
// every 3rd. Not a test: the machine is shared; compare figures within a run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include "padface/core/model_files.h"
#include "padface/inverse/estimator.h"
#include "padface/synth/forward.h"

namespace {

using padface::Pad;
using padface::PadPepModel;
using padface::PepObservation;

PadPepModel RandomModel(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> qa(-0.5, 0.5), lb(-1.0, 1.0), cd(-0.2, 0.2),
      sd(0.05, 0.15);
  PadPepModel m;
  m.order = 2;
  for (auto& c : m.by_pep) {
    for (int k = 0; k < 3; ++k) {
      c.a[k] = qa(rng);
      c.b[k] = lb(rng);
    }
    c.d = cd(rng);
    c.residual_sd = sd(rng);
  }
  return m;
}

// smooth: PAD follows a slow closed path (a clip at 30 fps) instead of
// independent uniform draws.
std::vector<PepObservation> Frames(const PadPepModel& model, int count, std::mt19937_64& rng,
                                   bool smooth = false) {
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, padface::kPepCount - 1);
  std::vector<PepObservation> frames;
  for (int f = 0; f < count; ++f) {
    const double t = f / 30.0;
    const Pad pad = smooth ? Pad{0.7 * std::sin(0.9 * t), 0.6 * std::sin(1.3 * t + 1.0),
                                 0.5 * std::sin(0.7 * t + 2.0)}
                           : Pad{u(rng), u(rng), u(rng)};
    const padface::Peps clean = padface::synth::PadToPeps(model, pad);
    PepObservation o;
    for (int i = 0; i < padface::kPepCount; ++i) {
      const double v = clean[padface::PepAt(i)] + model.by_pep[i].residual_sd * g(rng);
      o.value[padface::PepAt(i)] = std::clamp(v, -1.0, 1.0);
      o.confidence[padface::PepAt(i)] = 1.0;
    }
    if (f % 5 == 0) o.value[padface::PepAt(pick(rng))] = 1.0;
    if (f % 3 == 0) {
      o.confidence[padface::PepAt(pick(rng))] = 0.0;
      o.confidence[padface::PepAt(pick(rng))] = 0.0;
    }
    frames.push_back(o);
  }
  return frames;
}

double ThreadCpuMicros() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

struct Figures {
  double median_us, p90_us;          // wall clock
  double cpu_median_us, cpu_p90_us;  // this thread's CPU time (excludes being descheduled)
  double mean_solves;
  double mean_iterations;
};

template <typename F>
Figures Time(const std::vector<PepObservation>& frames, F&& estimate) {
  std::vector<double> us, cpu;
  double solves = 0, iterations = 0;
  for (int rep = 0; rep < 2; ++rep) {  // first pass warms caches
    us.clear();
    cpu.clear();
    solves = 0;
    iterations = 0;
    for (const PepObservation& o : frames) {
      const double c0 = ThreadCpuMicros();
      const auto t0 = std::chrono::steady_clock::now();
      const padface::inverse::PadEstimate e = estimate(o);
      const auto t1 = std::chrono::steady_clock::now();
      cpu.push_back(ThreadCpuMicros() - c0);
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      solves += e.solver.local_solves;
      iterations += e.solver.iterations;
    }
  }
  std::sort(us.begin(), us.end());
  std::sort(cpu.begin(), cpu.end());
  return {us[us.size() / 2],        us[us.size() * 9 / 10], cpu[cpu.size() / 2],
          cpu[cpu.size() * 9 / 10], solves / frames.size(), iterations / frames.size()};
}

void Print(const char* what, const Figures& f) {
  std::printf(
      "%-58s wall median %6.1f us p90 %6.1f us | thread CPU median %6.1f us p90 %6.1f us"
      " (%.2f descents, %.1f iterations/frame)\n",
      what, f.median_us, f.p90_us, f.cpu_median_us, f.cpu_p90_us, f.mean_solves, f.mean_iterations);
}

}  // namespace

int main() {
  std::mt19937_64 rng(20261214);
  const PadPepModel model = RandomModel(rng);
  const std::vector<PepObservation> frames = Frames(model, 2000, rng);
  std::printf("padface_bench_inverse: %zu frames, 18 PEPs, one thread\n", frames.size());
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {  // the machine is shared: say how busy
    char line[128] = {0};
    if (std::fgets(line, sizeof(line), f)) std::printf("load average at start: %s", line);
    std::fclose(f);
  }

  for (bool cov : {true, false}) {
    padface::inverse::EstimatorOptions o;
    o.compute_covariance = cov;
    const auto est = padface::inverse::PadEstimator::Create(model, o);
    if (!est) {
      std::fprintf(stderr, "%s\n", est.error().message.c_str());
      return 1;
    }
    Print(cov ? "per frame, multi-start, with covariance"
              : "per frame, multi-start, without covariance",
          Time(frames, [&](const PepObservation& obs) { return est->Estimate(obs); }));
  }
  {
    padface::inverse::EstimatorOptions o;
    o.covariance_method = padface::inverse::CovarianceMethod::kCeres;
    const auto est = padface::inverse::PadEstimator::Create(model, o);
    Print("per frame, multi-start, covariance by ceres::Covariance",
          Time(frames, [&](const PepObservation& obs) { return est->Estimate(obs); }));
  }
  {
    const auto est = padface::inverse::PadEstimator::Create(model, {});
    padface::inverse::PadFilterOptions fo;
    fo.temporal = true;
    auto filter = padface::inverse::PadFilter::Create(*est, fo);
    double t = 0.0;
    const std::vector<PepObservation> clip = Frames(model, 2000, rng, true);
    Print("PadFilter temporal, a smooth 30 fps clip, with covariance",
          Time(clip, [&](const PepObservation& obs) {
            t += 1.0 / 30.0;
            return *filter->Update(t, obs, true);
          }));
  }
  {
    const auto est = padface::inverse::PadEstimator::Create(padface::DefaultPadPepModel(), {});
    std::mt19937_64 rng2(7);
    const std::vector<PepObservation> f2 = Frames(padface::DefaultPadPepModel(), 2000, rng2);
    Print("per frame, shipped default model, with covariance",
          Time(f2, [&](const PepObservation& obs) { return est->Estimate(obs); }));
    padface::inverse::EstimatorOptions categories;
    categories.prior = padface::inverse::PriorKind::kCategories;
    const auto cat = padface::inverse::PadEstimator::Create(padface::DefaultPadPepModel(), categories);
    if (cat) {
      std::printf("(category prior: %zu components, one screening descent each; full solves within 1 of the best)\n",
                  cat->CategoryPrior().components.size());
      Print("per frame, shipped model, category prior",
            Time(f2, [&](const PepObservation& obs) { return cat->Estimate(obs); }));
      // Over time: a smooth 30 fps clip of the shipped model, the weak
      // temporal prior against the category filter, in the same run.
      std::mt19937_64 rng3(8);
      const std::vector<PepObservation> clip =
          Frames(padface::DefaultPadPepModel(), 2000, rng3, true);
      for (bool category : {false, true}) {
        padface::inverse::PadFilterOptions fo;
        fo.temporal = true;
        auto filter = padface::inverse::PadFilter::Create(category ? *cat : *est, fo);
        double t = 0.0;
        Print(category ? "category filter, shipped model, smooth 30 fps clip"
                       : "PadFilter temporal, shipped model, smooth 30 fps clip",
              Time(clip, [&](const PepObservation& obs) {
                t += 1.0 / 30.0;
                return *filter->Update(t, obs, true);
              }));
      }
    }
  }
  return 0;
}
