#include "padface/synth/forward.h"

#include <algorithm>

namespace padface {

double PredictPep(const PadPepCoefficients& c, const Pad& pad) {
  double v = c.d;
  for (int k = 0; k < 3; ++k) v += c.a[k] * pad[k] * pad[k] + c.b[k] * pad[k];
  return v;
}

Peps PadToPeps(const PadPepModel& model, const Pad& pad) {
  Peps peps;
  for (int i = 0; i < kPepCount; ++i) {
    peps[PepAt(i)] = std::clamp(PredictPep(model.by_pep[i], pad), -1.0, 1.0);
  }
  return peps;
}

namespace {
void AddPep(const PepFapTemplate& t, double pep, Faps* faps) {
  const double key = pep * t.fmax;
  (*faps)[t.key_fap] += key;
  for (const FapAlpha& a : t.alphas) (*faps)[a.fap] += a.alpha * key;
}
}  // namespace

Faps PepsToFaps(const PepFapTemplates& templates, const Peps& peps) {
  Faps faps;
  for (int i = 0; i < kPepCount; ++i) AddPep(templates.by_pep[i], peps[PepAt(i)], &faps);
  return faps;
}

Faps PepToFaps(const PepFapTemplates& templates, PepId id, double pep) {
  Faps faps;
  AddPep(templates.by_pep[Index(id)], pep, &faps);
  return faps;
}

}  // namespace padface
