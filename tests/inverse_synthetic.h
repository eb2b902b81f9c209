#pragma once
// Synthetic models and observations for the inverse tests (the shipped
// default model is a hand-made placeholder; these are random, seeded).
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"
#include "padface/synth/forward.h"

namespace padface::test {

// a ~ U(-quad, quad), b ~ U(-1, 1), d ~ U(-0.2, 0.2), residual_sd ~ U(sd_lo, sd_hi).
inline PadPepModel RandomModel(std::mt19937_64& rng, double quad, double sd_lo, double sd_hi) {
  std::uniform_real_distribution<double> qa(-quad, quad), lb(-1.0, 1.0), cd(-0.2, 0.2),
      sd(sd_lo, sd_hi);
  PadPepModel m;
  m.order = quad > 0 ? 2 : 1;
  for (auto& c : m.by_pep) {
    for (int k = 0; k < 3; ++k) {
      c.a[k] = quad > 0 ? qa(rng) : 0.0;
      c.b[k] = lb(rng);
    }
    c.d = cd(rng);
    c.residual_sd = sd_lo == sd_hi ? sd_lo : sd(rng);
  }
  return m;
}

inline Pad RandomPad(std::mt19937_64& rng, double half_width) {
  std::uniform_real_distribution<double> u(-half_width, half_width);
  const double p = u(rng), a = u(rng), d = u(rng);
  return Pad{p, a, d};
}

// PadToPeps (clamped) + Gaussian noise of noise_factor * residual_sd per PEP,
// clamped again to [-1, 1] (as tracking reports PEPs); confidence 1.
inline PepObservation Observe(const PadPepModel& model, const Pad& pad, double noise_factor,
                              std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const Peps clean = synth::PadToPeps(model, pad);
  PepObservation o;
  for (int i = 0; i < kPepCount; ++i) {
    const double v = clean[PepAt(i)] + noise_factor * model.by_pep[i].residual_sd * g(rng);
    o.value[PepAt(i)] = std::clamp(v, -1.0, 1.0);
    o.confidence[PepAt(i)] = 1.0;
  }
  return o;
}

// Replaces `count` distinct PEPs by wild values: at least 0.5 away from the
// clean value, on the other side of zero (a tracking glitch). Returns them.
inline std::vector<int> AddOutliers(PepObservation* o, int count, std::mt19937_64& rng) {
  std::vector<int> idx(kPepCount);
  for (int i = 0; i < kPepCount; ++i) idx[i] = i;
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(count);
  std::uniform_real_distribution<double> u(0.5, 1.0);
  for (int i : idx) {
    double& v = o->value[PepAt(i)];
    v = v > 0 ? -u(rng) : u(rng);
  }
  return idx;
}

inline void DropPeps(PepObservation* o, int count, std::mt19937_64& rng) {
  std::vector<int> idx(kPepCount);
  for (int i = 0; i < kPepCount; ++i) idx[i] = i;
  std::shuffle(idx.begin(), idx.end(), rng);
  for (int j = 0; j < count; ++j) o->confidence[PepAt(idx[j])] = 0.0;
}

}  // namespace padface::test
