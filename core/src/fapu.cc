#include "padface/core/fapu.h"

#include <cmath>

namespace padface {

std::string_view FapuName(FapuKind kind) {
  switch (kind) {
    case FapuKind::kIrisd: return "IRISD";
    case FapuKind::kEs: return "ES";
    case FapuKind::kEns: return "ENS";
    case FapuKind::kMns: return "MNS";
    case FapuKind::kMw: return "MW";
    case FapuKind::kAu: return "AU";
    case FapuKind::kNone: return "-";
  }
  return "?";
}

Expected<Fapu> Fapu::FromReferenceDistances(double irisd0, double es0,
                                            double ens0, double mns0,
                                            double mw0) {
  const struct { const char* name; double v; } all[] = {
      {"IRISD0", irisd0}, {"ES0", es0}, {"ENS0", ens0}, {"MNS0", mns0}, {"MW0", mw0}};
  for (const auto& x : all) {
    if (!std::isfinite(x.v) || x.v <= 0.0) {
      return Error{std::string("FAPU reference distance ") + x.name +
                   " must be finite and positive, got " + std::to_string(x.v)};
    }
  }
  Fapu f;
  f.irisd = irisd0 / 1024.0;
  f.es = es0 / 1024.0;
  f.ens = ens0 / 1024.0;
  f.mns = mns0 / 1024.0;
  f.mw = mw0 / 1024.0;
  return f;
}

double Fapu::Unit(FapuKind kind) const {
  switch (kind) {
    case FapuKind::kIrisd: return irisd;
    case FapuKind::kEs: return es;
    case FapuKind::kEns: return ens;
    case FapuKind::kMns: return mns;
    case FapuKind::kMw: return mw;
    case FapuKind::kAu: return au;
    case FapuKind::kNone: break;
  }
  PADFACE_CHECK(false, "Fapu::Unit of a FAP without a unit");
  return 0.0;
}

}  // namespace padface
