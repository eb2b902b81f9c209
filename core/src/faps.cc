// The MPEG-4 FAP table (ISO/IEC 14496-2 Annex C), as reconstructed with
// sources in shared/reference/mpeg4-pad-reference.md section 1.2:
// names and meanings from the visage|SDK header, unit / positive direction /
// FDP from Greta's AU-library editor, direction vectors from XFace, U/B flags
// from memory of the standard (FAPs 3 and 14 certainly unidirectional).
#include "padface/core/faps.h"

#include "padface/core/status.h"
#include "padface/core/text.h"

namespace padface {
namespace {

using U = FapuKind;
constexpr FapMotion T = FapMotion::kTranslation;
constexpr FapMotion R = FapMotion::kRotation;
constexpr FapMotion O = FapMotion::kOther;
constexpr std::array<int, 3> kNone{0, 0, 0};
constexpr std::array<int, 3> kLeft{1, 0, 0};    // toward the face's left
constexpr std::array<int, 3> kRight{-1, 0, 0};  // toward the face's right
constexpr std::array<int, 3> kUp{0, 1, 0};
constexpr std::array<int, 3> kDown{0, -1, 0};
constexpr std::array<int, 3> kFwd{0, 0, 1};
// Rotation axes (right-handed, MPEG frame):
constexpr std::array<int, 3> kYawLeft{0, 1, 0};   // +z turns toward +x
constexpr std::array<int, 3> kPitchDown{1, 0, 0}; // +z turns toward -y
constexpr std::array<int, 3> kRollRight{0, 0, 1}; // +y turns toward -x

// number, name, meaning, unit, bidirectional, motion, direction, group, fdp, mirror
const std::array<FapInfo, kFapCount> kTable = {{
    {1, "viseme", "viseme (high level)", U::kNone, false, O, kNone, 0, "", 0},
    {2, "expression", "expression (high level)", U::kNone, false, O, kNone, 0, "", 0},
    {3, "open_jaw", "vertical jaw displacement", U::kMns, false, T, kDown, 2, "2.1", 0},
    {4, "lower_t_midlip", "vertical top middle inner lip", U::kMns, true, T, kDown, 2, "2.2", 0},
    {5, "raise_b_midlip", "vertical bottom middle inner lip", U::kMns, true, T, kUp, 2, "2.3", 0},
    {6, "stretch_l_cornerlip", "horizontal left inner lip corner", U::kMw, true, T, kLeft, 2, "2.4", 7},
    {7, "stretch_r_cornerlip", "horizontal right inner lip corner", U::kMw, true, T, kRight, 2, "2.5", 6},
    {8, "lower_t_lip_lm", "vertical top inner lip, left middle", U::kMns, true, T, kDown, 2, "2.6", 9},
    {9, "lower_t_lip_rm", "vertical top inner lip, right middle", U::kMns, true, T, kDown, 2, "2.7", 8},
    {10, "raise_b_lip_lm", "vertical bottom inner lip, left middle", U::kMns, true, T, kUp, 2, "2.8", 11},
    {11, "raise_b_lip_rm", "vertical bottom inner lip, right middle", U::kMns, true, T, kUp, 2, "2.9", 10},
    {12, "raise_l_cornerlip", "vertical left inner lip corner", U::kMns, true, T, kUp, 2, "2.4", 13},
    {13, "raise_r_cornerlip", "vertical right inner lip corner", U::kMns, true, T, kUp, 2, "2.5", 12},
    {14, "thrust_jaw", "depth jaw displacement", U::kMns, false, T, kFwd, 2, "2.1", 0},
    {15, "shift_jaw", "side to side jaw displacement", U::kMw, true, T, kRight, 2, "2.1", 0},
    {16, "push_b_lip", "depth bottom middle lip", U::kMns, true, T, kFwd, 2, "2.3", 0},
    {17, "push_t_lip", "depth top middle lip", U::kMns, true, T, kFwd, 2, "2.2", 0},
    {18, "depress_chin", "upward compressing chin movement", U::kMns, true, T, kUp, 2, "2.10", 0},
    {19, "close_t_l_eyelid", "vertical top left eyelid", U::kIrisd, true, T, kDown, 3, "3.1", 20},
    {20, "close_t_r_eyelid", "vertical top right eyelid", U::kIrisd, true, T, kDown, 3, "3.2", 19},
    {21, "close_b_l_eyelid", "vertical bottom left eyelid", U::kIrisd, true, T, kUp, 3, "3.3", 22},
    {22, "close_b_r_eyelid", "vertical bottom right eyelid", U::kIrisd, true, T, kUp, 3, "3.4", 21},
    {23, "yaw_l_eyeball", "horizontal orientation of left eyeball", U::kAu, true, R, kYawLeft, 3, "3.5", 24},
    {24, "yaw_r_eyeball", "horizontal orientation of right eyeball", U::kAu, true, R, kYawLeft, 3, "3.6", 23},
    {25, "pitch_l_eyeball", "vertical orientation of left eyeball", U::kAu, true, R, kPitchDown, 3, "3.5", 26},
    {26, "pitch_r_eyeball", "vertical orientation of right eyeball", U::kAu, true, R, kPitchDown, 3, "3.6", 25},
    {27, "thrust_l_eyeball", "depth displacement of left eyeball", U::kEs, true, T, kFwd, 3, "3.5", 28},
    {28, "thrust_r_eyeball", "depth displacement of right eyeball", U::kEs, true, T, kFwd, 3, "3.6", 27},
    {29, "dilate_l_pupil", "dilation of left pupil", U::kIrisd, true, O, kNone, 3, "3.5", 30},
    {30, "dilate_r_pupil", "dilation of right pupil", U::kIrisd, true, O, kNone, 3, "3.6", 29},
    {31, "raise_l_i_eyebrow", "vertical left inner eyebrow", U::kEns, true, T, kUp, 4, "4.1", 32},
    {32, "raise_r_i_eyebrow", "vertical right inner eyebrow", U::kEns, true, T, kUp, 4, "4.2", 31},
    {33, "raise_l_m_eyebrow", "vertical left middle eyebrow", U::kEns, true, T, kUp, 4, "4.3", 34},
    {34, "raise_r_m_eyebrow", "vertical right middle eyebrow", U::kEns, true, T, kUp, 4, "4.4", 33},
    {35, "raise_l_o_eyebrow", "vertical left outer eyebrow", U::kEns, true, T, kUp, 4, "4.5", 36},
    {36, "raise_r_o_eyebrow", "vertical right outer eyebrow", U::kEns, true, T, kUp, 4, "4.6", 35},
    {37, "squeeze_l_eyebrow", "horizontal left eyebrow (toward midline)", U::kEs, true, T, kRight, 4, "4.1", 38},
    {38, "squeeze_r_eyebrow", "horizontal right eyebrow (toward midline)", U::kEs, true, T, kLeft, 4, "4.2", 37},
    {39, "puff_l_cheek", "horizontal left cheek", U::kEs, true, T, kLeft, 5, "5.1", 40},
    {40, "puff_r_cheek", "horizontal right cheek", U::kEs, true, T, kRight, 5, "5.2", 39},
    {41, "lift_l_cheek", "vertical left cheek", U::kEns, false, T, kUp, 5, "5.3", 42},
    {42, "lift_r_cheek", "vertical right cheek", U::kEns, false, T, kUp, 5, "5.4", 41},
    {43, "shift_tongue_tip", "horizontal tongue tip", U::kMw, true, T, kRight, 6, "6.1", 0},
    {44, "raise_tongue_tip", "vertical tongue tip", U::kMns, true, T, kUp, 6, "6.1", 0},
    {45, "thrust_tongue_tip", "depth tongue tip", U::kMw, true, T, kFwd, 6, "6.1", 0},
    {46, "raise_tongue", "vertical tongue body", U::kMns, true, T, kUp, 6, "6.2", 0},
    {47, "tongue_roll", "rolling of the tongue into U shape", U::kAu, false, O, kNone, 6, "6.3", 0},
    {48, "head_pitch", "head pitch angle from top of spine", U::kAu, true, R, kPitchDown, 7, "7.1", 0},
    {49, "head_yaw", "head yaw angle from top of spine", U::kAu, true, R, kYawLeft, 7, "7.1", 0},
    {50, "head_roll", "head roll angle from top of spine", U::kAu, true, R, kRollRight, 7, "7.1", 0},
    {51, "lower_t_midlip_o", "vertical top middle outer lip", U::kMns, true, T, kDown, 8, "8.1", 0},
    {52, "raise_b_midlip_o", "vertical bottom middle outer lip", U::kMns, true, T, kUp, 8, "8.2", 0},
    {53, "stretch_l_cornerlip_o", "horizontal left outer lip corner", U::kMw, true, T, kLeft, 8, "8.3", 54},
    {54, "stretch_r_cornerlip_o", "horizontal right outer lip corner", U::kMw, true, T, kRight, 8, "8.4", 53},
    {55, "lower_t_lip_lm_o", "vertical top outer lip, left middle", U::kMns, true, T, kDown, 8, "8.5", 56},
    {56, "lower_t_lip_rm_o", "vertical top outer lip, right middle", U::kMns, true, T, kDown, 8, "8.6", 55},
    {57, "raise_b_lip_lm_o", "vertical bottom outer lip, left middle", U::kMns, true, T, kUp, 8, "8.7", 58},
    {58, "raise_b_lip_rm_o", "vertical bottom outer lip, right middle", U::kMns, true, T, kUp, 8, "8.8", 57},
    {59, "raise_l_cornerlip_o", "vertical left outer lip corner", U::kMns, true, T, kUp, 8, "8.3", 60},
    {60, "raise_r_cornerlip_o", "vertical right outer lip corner", U::kMns, true, T, kUp, 8, "8.4", 59},
    {61, "stretch_l_nose", "horizontal left side of nose", U::kEns, true, T, kLeft, 9, "9.1", 62},
    {62, "stretch_r_nose", "horizontal right side of nose", U::kEns, true, T, kRight, 9, "9.2", 61},
    {63, "raise_nose", "vertical nose tip", U::kEns, true, T, kUp, 9, "9.3", 0},
    {64, "bend_nose", "horizontal nose tip", U::kEns, true, T, kRight, 9, "9.3", 0},
    {65, "raise_l_ear", "vertical left ear", U::kEns, true, T, kUp, 10, "10.1", 66},
    {66, "raise_r_ear", "vertical right ear", U::kEns, true, T, kUp, 10, "10.2", 65},
    {67, "pull_l_ear", "horizontal left ear", U::kEns, true, T, kLeft, 10, "10.3", 68},
    {68, "pull_r_ear", "horizontal right ear", U::kEns, true, T, kRight, 10, "10.4", 67},
}};

}  // namespace

const FapInfo& FapTable(int number) {
  PADFACE_CHECK(number >= 1 && number <= kFapCount, "FAP number out of 1..68");
  return kTable[number - 1];
}

std::optional<int> FapFromName(std::string_view name) {
  for (const FapInfo& f : kTable) {
    if (f.name == name) return f.number;
  }
  return std::nullopt;
}

double& Faps::operator[](int n) {
  PADFACE_CHECK(n >= 1 && n <= kFapCount, "FAP number out of 1..68");
  return v_[n];
}

double Faps::operator[](int n) const {
  PADFACE_CHECK(n >= 1 && n <= kFapCount, "FAP number out of 1..68");
  return v_[n];
}

int Faps::NonZeroCount() const {
  int c = 0;
  for (int n = 1; n <= kFapCount; ++n) c += (v_[n] != 0.0);
  return c;
}

Expected<Faps> ParseFapAssignments(const std::string& text) {
  Faps f;
  for (const std::string& part : SplitTrim(text, ',')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos) return Error{"expected N=V, got '" + part + "'"};
    auto n = ParseInt(Trim(part.substr(0, eq)));
    if (!n || *n < 1 || *n > kFapCount) return Error{"FAP number must be 1..68 in '" + part + "'"};
    auto v = ParseDouble(Trim(part.substr(eq + 1)));
    if (!v) return Error{"bad value in '" + part + "': " + v.error().message};
    f[static_cast<int>(*n)] = *v;
  }
  return f;
}

}  // namespace padface
