#pragma once
// Partial Expression Parameters (Zhang et al., ACII 2007, Tables 1-3).
//
// WHAT THIS REPRESENTS: 18 scalars, each in [-1, 1] with 0 the subject's
// neutral face, that describe one local movement each (brow raise, mouth
// open, ...). L/R are the subject's own left/right. PepInfo is the static
// description of one PEP (its code such as "1.1L", the meaning of -1 and +1,
// its key FAP and FAP group of Table 2 split per side, the FAPU it is
// measured in and whether the paper extracted it); Peps holds one value per
// PEP, addressable by PepId or by code.
// THREAD SAFETY: the table is immutable; Peps is a plain value type.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "padface/core/fapu.h"
#include "padface/core/status.h"

namespace padface {

enum class PepId : int {
  k1_1L, k1_1R, k1_2L, k1_2R, k1_3L, k1_3R,
  k2_1L, k2_1R, k2_2L, k2_2R, k2_3L, k2_3R,
  k3_1, k3_2, k3_3, k3_4,
  k4_1, k4_2,
};
inline constexpr int kPepCount = 18;

struct PepInfo {
  PepId id;
  std::string_view code;           // "1.1L"
  std::string_view minus_meaning;  // meaning of -1 (Table 1)
  std::string_view plus_meaning;   // meaning of +1 (Table 1)
  int key_fap;                     // Table 2, per side
  std::array<int, 12> group;       // FAP group including the key FAP, 0-padded
  FapuKind unit;                   // Table 3
  std::string_view measured_from;  // Table 3 / DESIGN.md section 2
  bool extracted_in_paper;         // one of the paper's 12
  PepId mirror;                    // other side's PEP (itself when central)
};

// All 18 in PepId order.
const std::array<PepInfo, kPepCount>& PepTable();
const PepInfo& Info(PepId id);
inline int Index(PepId id) { return static_cast<int>(id); }
inline PepId PepAt(int index) { return static_cast<PepId>(index); }
// "1.1L" (also "1.1l", "PEP1.1L"); nullopt when unknown.
std::optional<PepId> PepFromCode(std::string_view code);
// Whether `fap` belongs to the FAP group of `id`.
bool InGroup(PepId id, int fap);
// The 12 PEPs the paper extracted (Table 3), in PepId order.
std::vector<PepId> PaperPeps();

class Peps {
 public:
  double& operator[](PepId id) { return v_[Index(id)]; }
  double operator[](PepId id) const { return v_[Index(id)]; }
  // By code; fails with a message naming the code when it is unknown.
  Expected<double> Get(std::string_view code) const;
  Status Set(std::string_view code, double value);
  const std::array<double, kPepCount>& values() const { return v_; }
  std::array<double, kPepCount>& values() { return v_; }

 private:
  std::array<double, kPepCount> v_{};
};

// A measurement of all 18 PEPs: each value with a confidence in [0, 1]
// (0: not observed / missing, 1: fully trusted). Produced by tracking,
// consumed by the inverse.
//
// Correlated noise (issue 13, seventeenth round): the noise of PEP i has
// the variance sigma_i^2 / c_i the inverse weighs it with (sigma_i the PAD
// model's residual spread, c_i its confidence). Without `correlated_noise`
// the PEPs' noises are independent (the default, and what every measurement
// against a known neutral is). With it, a share s_i in [0, 1) of that
// variance is an error the PEPs have in common (a stranger's predicted
// neutral: one identity shape moves several PEPs), correlated across PEPs
// by `correlation` (row-major 18 x 18 in PepId order, symmetric, unit
// diagonal, positive semi-definite): the noise of the normalised residuals
// z_i = (f_i(x) - y_i) / sigma_i then has the covariance
//   C_ii = 1 / c_i,   C_ij = correlation_ij sqrt(s_i s_j / (c_i c_j)),
// and the inverse weighs them by C^-1 (generalised least squares,
// estimator.h). correlation = identity gives back the independent weights
// exactly.
struct PepNoiseCorrelation {
  Peps share;                                           // s_i
  std::array<double, kPepCount * kPepCount> correlation{};  // R_ij
};

struct PepObservation {
  Peps value;
  Peps confidence;
  // Shared (immutable once made; copies of an observation share it).
  std::shared_ptr<const PepNoiseCorrelation> correlated_noise;
};

// Parses "1.1L=0.5,3.1=-0.2" into a Peps (others zero).
Expected<Peps> ParsePepAssignments(const std::string& text);

}  // namespace padface
