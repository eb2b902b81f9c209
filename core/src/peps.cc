// The 18 PEPs: Tables 1-3 of Zhang et al. (ACII 2007), split per side as in
// shared/DESIGN.md section 2.
#include "padface/core/peps.h"

#include <algorithm>
#include <cctype>

#include "padface/core/text.h"

namespace padface {
namespace {

using P = PepId;
using U = FapuKind;

const std::array<PepInfo, kPepCount> kPeps = {{
    {P::k1_1L, "1.1L", "brow lowered", "brow raised", 33, {33, 31, 35}, U::kEns,
     "left brow middle 4.3 height", true, P::k1_1R},
    {P::k1_1R, "1.1R", "brow lowered", "brow raised", 34, {34, 32, 36}, U::kEns,
     "right brow middle 4.4 height", true, P::k1_1L},
    {P::k1_2L, "1.2L", "brow relaxed", "brows squeezed", 37, {37}, U::kEs,
     "left inner brow 4.1 horizontal, toward midline", true, P::k1_2R},
    {P::k1_2R, "1.2R", "brow relaxed", "brows squeezed", 38, {38}, U::kEs,
     "right inner brow 4.2 horizontal, toward midline", true, P::k1_2L},
    {P::k1_3L, "1.3L", "brow \"\\ /\" (inner low)", "brow \"/\\\" (inner high)", 31,
     {31, 35, 33}, U::kAu, "signed slant of left inner-outer brow 4.1-4.5", true, P::k1_3R},
    {P::k1_3R, "1.3R", "brow \"\\ /\" (inner low)", "brow \"/\\\" (inner high)", 32,
     {32, 36, 34}, U::kAu, "signed slant of right inner-outer brow 4.2-4.6", true, P::k1_3L},
    {P::k2_1L, "2.1L", "eyelid closed", "eyelid wide open", 19, {19, 21}, U::kIrisd,
     "left upper-to-lower lid distance", true, P::k2_1R},
    {P::k2_1R, "2.1R", "eyelid closed", "eyelid wide open", 20, {20, 22}, U::kIrisd,
     "right upper-to-lower lid distance", true, P::k2_1L},
    {P::k2_2L, "2.2L", "look right", "look left", 23, {23}, U::kAu,
     "left pupil offset in the eye, horizontal", false, P::k2_2R},
    {P::k2_2R, "2.2R", "look right", "look left", 24, {24}, U::kAu,
     "right pupil offset in the eye, horizontal", false, P::k2_2L},
    {P::k2_3L, "2.3L", "look up", "look down", 25, {25}, U::kAu,
     "left pupil offset in the eye, vertical", false, P::k2_3R},
    {P::k2_3R, "2.3R", "look up", "look down", 26, {26}, U::kAu,
     "right pupil offset in the eye, vertical", false, P::k2_3L},
    {P::k3_1, "3.1", "mouth closed", "mouth open", 5,
     {5, 10, 11, 52, 57, 58, 4, 8, 9, 51, 55, 56}, U::kMns,
     "lip opening 8.1-8.2", true, P::k3_1},
    {P::k3_2, "3.2", "corners bent down", "corners bent up", 12, {12, 13, 59, 60},
     U::kMns, "corner height vs lip middle (8.3.y+8.4.y)/2-(8.1.y+8.2.y)/2", true,
     P::k3_2},
    {P::k3_3, "3.3", "lips sipped in", "lips pouted", 16, {16, 17}, U::kMns,
     "lip depth (protrusion)", false, P::k3_3},
    {P::k3_4, "3.4", "mouth stretched in", "mouth stretched out", 6, {6, 7, 53, 54},
     U::kMw, "mouth width 8.3-8.4", true, P::k3_4},
    {P::k4_1, "4.1", "jaw up", "jaw lowered", 3, {3}, U::kMns, "chin 2.1 height",
     true, P::k4_1},
    {P::k4_2, "4.2", "jaw right", "jaw left", 15, {15}, U::kMw,
     "chin 2.1 horizontal", false, P::k4_2},
}};

}  // namespace

const std::array<PepInfo, kPepCount>& PepTable() { return kPeps; }

const PepInfo& Info(PepId id) { return kPeps[Index(id)]; }

std::optional<PepId> PepFromCode(std::string_view code) {
  std::string c = Trim(code);
  if (c.size() > 3 && ToLower(c.substr(0, 3)) == "pep") c = c.substr(3);
  if (!c.empty()) c.back() = static_cast<char>(std::toupper(static_cast<unsigned char>(c.back())));
  for (const PepInfo& p : kPeps) {
    if (p.code == c) return p.id;
  }
  return std::nullopt;
}

bool InGroup(PepId id, int fap) {
  if (fap <= 0) return false;
  const auto& g = Info(id).group;
  return std::find(g.begin(), g.end(), fap) != g.end();
}

std::vector<PepId> PaperPeps() {
  std::vector<PepId> out;
  for (const PepInfo& p : kPeps) {
    if (p.extracted_in_paper) out.push_back(p.id);
  }
  return out;
}

Expected<double> Peps::Get(std::string_view code) const {
  auto id = PepFromCode(code);
  if (!id) return Error{"unknown PEP code '" + std::string(code) + "'"};
  return (*this)[*id];
}

Status Peps::Set(std::string_view code, double value) {
  auto id = PepFromCode(code);
  if (!id) return Error{"unknown PEP code '" + std::string(code) + "'"};
  (*this)[*id] = value;
  return Status::Ok();
}

Expected<Peps> ParsePepAssignments(const std::string& text) {
  Peps peps;
  for (const std::string& item : SplitTrim(text, ',')) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) {
      return Error{"expected CODE=VALUE, got '" + item + "'"};
    }
    auto v = ParseDouble(item.substr(eq + 1));
    if (!v) return Error{"PEP " + item.substr(0, eq) + ": " + v.error().message};
    Status s = peps.Set(Trim(item.substr(0, eq)), *v);
    if (!s) return s.error();
  }
  return peps;
}

}  // namespace padface
