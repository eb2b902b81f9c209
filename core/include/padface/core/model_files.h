#pragma once
// The two versioned model files of the layered model, and their loaders.
//
// PepFapTemplates (models/pep_fap.json, schema "padface.pep_fap"): per PEP the
// linear PEP-to-FAP template of Eq. 1 of the paper:
//   F_key = PEP * fmax,   F_j = alpha_j * F_key  (j a non-key FAP of the group)
// fmax is signed: its sign maps PEP = +1 onto the FAP direction that Table 1
// describes (e.g. PEP 2.1 = +1 opens the eye, a negative F19).
//
// PadPepModel (models/pad_pep.json, schema "padface.pad_pep"): per PEP the
// quadratic PAD-to-PEP model of Eq. 3:
//   PEP_i = a_i . [P^2, A^2, D^2] + b_i . [P, A, D] + d_i
// plus residual_sd, the standard deviation of that PEP's residual on
// validation data, which the inverse uses as that PEP's weight, and
// optionally the category prior: the training labels' PAD as a mixture of
// one Gaussian per expression category (the inverse's optional per-frame
// prior, EstimatorOptions::prior).
//
// Loading validates every field and fails with "FILE: FIELD: what is wrong".
// Unknown fields are rejected too, so that a typo cannot silently fall back
// to a default. THREAD SAFETY: plain value types; loaders are reentrant.

#include <array>
#include <string>
#include <vector>

#include "padface/core/peps.h"
#include "padface/core/status.h"

namespace padface {

inline constexpr int kModelSchemaVersion = 1;

struct FapAlpha {
  int fap = 0;       // a FAP of the PEP's group other than the key FAP
  double alpha = 0;  // in [-1, 1]
};

// A FAP and a value in that FAP's own unit.
struct FapValue {
  int fap = 0;       // 1..68
  double value = 0;  // finite, |value| <= 2000
};

struct PepFapTemplate {
  int key_fap = 0;              // must equal Info(pep).key_fap
  double fmax = 0;              // signed, non-zero, in the key FAP's unit
  std::vector<FapAlpha> alphas; // non-key FAPs, ascending FAP number
  std::string source;           // provenance, e.g. "hand" or "calibrated"
  // Avatar only (optional "secondary" in the file): the FAPs outside Eq. 1
  // that a real face moves with this PEP (e.g. the cheek raise of a smile),
  // any FAP group. `positive` holds each FAP's value at PEP = +1 (scaled by
  // the PEP), `negative` at PEP = -1 (scaled by |PEP|); a FAP of Eq. 1
  // (the key FAP or an alpha one) may appear too: its secondary value adds
  // to that FAP for that sign only (e.g. corners pulled further down than
  // up). The avatar's
  // expression synthesis (synth/forward.h AvatarFaps) adds them; the
  // tracker's measurement, the calibration and PepsToFaps (Eq. 1) do not.
  std::vector<FapValue> secondary_positive;  // ascending FAP number
  std::vector<FapValue> secondary_negative;  // ascending FAP number
  std::string secondary_note;                // why these FAPs ("why" in the file)
};

// The groups of PEPs an expressiveness gain can address.
enum class PepGroup : int { kBrow, kEye, kGaze, kMouth, kJaw };
inline constexpr int kPepGroupCount = 5;
// "brow" (1.x), "eye" (2.1), "gaze" (2.2, 2.3), "mouth" (3.x), "jaw" (4.x).
PepGroup GroupOf(PepId id);
const char* GroupName(PepGroup g);

// A gain key of the template file's "avatar.group_gain" or of --gain: a
// group name ("brow", "eye", "gaze", "mouth", "jaw") or a PEP code without
// its side ("1.3" means 1.3L and 1.3R; "3.2"). Fills `group` or the PEPs
// (one or two) and returns false for an unknown key.
bool ParseGainKey(const std::string& key, int* group, std::vector<PepId>* peps);

// Avatar only (optional "avatar" object of the template file): how
// expressive the avatar is. Every PEP's FAPs (Eq. 1 and its secondaries) are
// multiplied by gain * group_gain[group of the PEP] * pep_gain[PEP]; `rest`
// FAPs are added to every face the avatar shows (its relaxed resting face on
// top of the MPEG-4 neutral, whose lids are tangent to the iris).
struct AvatarExpressionProfile {
  double gain = 1.0;                                  // in (0, 4]
  std::array<double, kPepGroupCount> group_gain{1.0, 1.0, 1.0, 1.0, 1.0};  // each in (0, 4]
  std::array<double, kPepCount> pep_gain = [] {       // each in (0, 4]; L and R equal
    std::array<double, kPepCount> a{};
    a.fill(1.0);
    return a;
  }();
  std::vector<FapValue> rest;                         // ascending FAP number
  std::string note;                                   // why these values ("why")
  // "signatures" (tenth round of issue 14): the FACS prototype of disgust
  // (AU9/10 with AU16/17, the brows lowered but less squeezed, the eye
  // narrowed by the cheek) and of anger (AU4+5+7+23/24: squeezed brows, no
  // upper-lip raise, no nose wrinkle) that a strong brow squeeze 1.2 draws,
  // weighted by a soft responsibility of the brow slant 1.3 (disgust flat,
  // anger '\ /'); each FAP's value at full weight, ascending FAP number.
  // Empty: none (synth/src/forward.cc, models/README.md).
  std::vector<FapValue> disgust_signature;
  std::vector<FapValue> anger_signature;
  std::string signature_note;                         // "signatures.why"
  // "measured_group_gain": the group / PEP factors for PEPs measured on a
  // face (the raw path, e.g. render --peps-of) in place of group_gain and
  // the PEP factors (keys as group_gain's, absent keys 1; the global gain
  // applies to both). Absent: measured PEPs are drawn as PAD-driven ones.
  bool has_measured_gain = false;
  std::array<double, kPepGroupCount> measured_group_gain{1.0, 1.0, 1.0, 1.0, 1.0};
  std::array<double, kPepCount> measured_pep_gain = [] {
    std::array<double, kPepCount> a{};
    a.fill(1.0);
    return a;
  }();
};

struct PepFapTemplates {
  std::string description;
  std::array<PepFapTemplate, kPepCount> by_pep;  // indexed by PepId
  bool has_avatar = false;          // the file has an "avatar" object
  AvatarExpressionProfile avatar;   // identity (gain 1, no rest) when absent
};

struct PadPepCoefficients {
  std::array<double, 3> a{};  // quadratic, for P^2, A^2, D^2
  std::array<double, 3> b{};  // linear, for P, A, D
  double d = 0.0;             // constant
  double residual_sd = 1.0;   // > 0
};

// One component of the category prior: the PAD labels of one expression
// category of the training data.
struct CategoryPriorComponent {
  std::string category;                // e.g. "HAP"; unique within the prior
  double weight = 0.0;                 // > 0: the category's share of the images
  std::array<double, 3> mean{};        // P, A, D, in [-1, 1]
  std::array<double, 9> covariance{};  // row-major 3x3, symmetric positive definite
  // The category's PEP signature under the model, per PEP (PepId order),
  // when the model was trained with category PEP offsets ('padface train
  // --category-pep-offsets'): the o with mean clamp(f(label PAD) + o) = the
  // mean PEP of the category's training images (mean PEP - f(label PAD)
  // where nothing reaches the clamp); under this component the inverse
  // explains the PEPs as clamp(f(x) + pep_offset).
  // Optional in the file ("pep_offset", an object of PEP code -> value);
  // all zero when absent.
  std::array<double, kPepCount> pep_offset{};
};

struct PadPepModel {
  std::string description;
  int order = 2;  // 1: a is all zero; 2: quadratic
  std::array<PadPepCoefficients, kPepCount> by_pep;  // indexed by PepId
  // Per dimension (P, A, D), the spread of the inverse's error on validation
  // data beyond what its fit covariance explains (model misfit: label noise,
  // PEP errors shared across PEPs). Added to the reported sigmas so that they
  // stay honest on real data. Optional in the file ("pad_misfit_sd"); 0 when
  // absent.
  std::array<double, 3> pad_misfit_sd{};
  // The category prior (optional in the file: "category_prior" with
  // "components" and its own "pad_misfit_sd", the misfit of estimates under
  // that prior, measured the same way). Empty when absent.
  std::vector<CategoryPriorComponent> category_prior;
  std::array<double, 3> category_prior_misfit_sd{};
};

// Parse from JSON text; `origin` names the file in messages.
Expected<PepFapTemplates> ParsePepFapTemplates(const std::string& json_text,
                                               const std::string& origin);
Expected<PadPepModel> ParsePadPepModel(const std::string& json_text,
                                       const std::string& origin);
// Read a file and parse it.
Expected<PepFapTemplates> LoadPepFapTemplates(const std::string& path);
Expected<PadPepModel> LoadPadPepModel(const std::string& path);

// Serialise (pretty-printed JSON, keys in PEP order).
std::string ToJson(const PepFapTemplates& templates);
std::string ToJson(const PadPepModel& model);

// The defaults shipped in models/, compiled into the binary.
const PepFapTemplates& DefaultPepFapTemplates();
const PadPepModel& DefaultPadPepModel();

}  // namespace padface
