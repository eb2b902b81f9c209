#include "padface/synth/forward.h"

#include <algorithm>
#include <cmath>

#include "padface/core/text.h"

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

ExpressionGain GainOf(const PepFapTemplates& templates) {
  ExpressionGain g;
  g.global = templates.avatar.gain;
  g.group = templates.avatar.group_gain;
  g.pep = templates.avatar.pep_gain;
  return g;
}

Expected<ExpressionGain> ParseGain(const std::string& text, const ExpressionGain& base) {
  ExpressionGain g = base;
  const auto items = SplitTrim(text, ',');
  if (items.empty() || (items.size() == 1 && items[0].empty()))
    return Error{"--gain: expected G or GROUP=G items (groups: brow, eye, gaze, mouth, jaw), got '" + text + "'"};
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    const std::string value = eq == std::string::npos ? item : Trim(item.substr(eq + 1));
    auto v = ParseDouble(value);
    if (!v) return Error{"--gain: bad value in '" + item + "': " + v.error().message};
    if (!(std::isfinite(*v) && *v > 0.0 && *v <= 4.0))
      return Error{"--gain: '" + item + "': a gain must be in (0, 4]"};
    if (eq == std::string::npos) {
      g.global = *v;
      continue;
    }
    const std::string name = Trim(item.substr(0, eq));
    int group = -1;
    std::vector<PepId> peps;
    if (!ParseGainKey(name, &group, &peps))
      return Error{"--gain: unknown PEP group '" + name + "' in '" + item +
                   "' (groups: brow, eye, gaze, mouth, jaw, or a PEP code without side such as 1.3)"};
    if (group >= 0) g.group[group] = *v;
    for (PepId id : peps) g.pep[Index(id)] = *v;
  }
  return g;
}

Status ApplyGain(const std::string& text, PepFapTemplates* templates) {
  if (text.empty()) return Status::Ok();
  auto g = ParseGain(text, GainOf(*templates));
  if (!g) return g.error();
  templates->avatar.gain = g->global;
  templates->avatar.group_gain = g->group;
  templates->avatar.pep_gain = g->pep;
  return Status::Ok();
}

Faps AvatarFaps(const PepFapTemplates& templates, const Peps& peps, const ExpressionGain& gain,
                bool secondary) {
  Faps faps;
  for (const FapValue& r : templates.avatar.rest) faps[r.fap] += r.value;
  for (int i = 0; i < kPepCount; ++i) {
    const PepId id = PepAt(i);
    const double pep = peps[id];
    if (!std::isfinite(pep) || pep == 0.0) continue;
    const double g = gain.Of(id);
    const PepFapTemplate& t = templates.by_pep[i];
    AddPep(t, g * pep, &faps);
    if (!secondary) continue;
    const auto& sec = pep > 0 ? t.secondary_positive : t.secondary_negative;
    for (const FapValue& f : sec) faps[f.fap] += g * std::abs(pep) * f.value;
  }
  return faps;
}

Faps AvatarFaps(const PepFapTemplates& templates, const Peps& peps) {
  return AvatarFaps(templates, peps, GainOf(templates));
}

}  // namespace padface
