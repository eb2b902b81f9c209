#include "padface/core/frame_columns.h"

#include <algorithm>
#include <cctype>
#include <set>

#include "padface/core/peps.h"

namespace padface {
namespace {

constexpr int kLandmarks = 68;  // dlib's 68-point annotation

// Levenshtein distance, for "did you mean".
size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t sub = prev[j - 1] + (std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                                                std::tolower(static_cast<unsigned char>(b[j - 1]))
                                            ? 0
                                            : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

bool IsPepCode(std::string_view s) {
  for (const PepInfo& p : PepTable())
    if (p.code == s) return true;
  return false;
}

bool IsLandmark(std::string_view s) {
  if (s.size() < 5 || s.substr(0, 2) != "lm") return false;
  const std::string_view tail = s.substr(s.size() - 2);
  if (tail != "_x" && tail != "_y") return false;
  const std::string_view digits = s.substr(2, s.size() - 4);
  if (digits.empty() || digits.size() > 2 || (digits.size() == 2 && digits[0] == '0')) return false;
  int n = 0;
  for (char c : digits) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    n = n * 10 + (c - '0');
  }
  return n < kLandmarks;
}

// Every concrete column name (families expanded), for "did you mean".
const std::vector<std::string>& AllNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const FrameColumn& c : FrameColumns()) {
      if (c.name == "<PEP>") {
        for (int i = 0; i < kPepCount; ++i) v.push_back(PepColumn(i));
      } else if (c.name == "conf_<PEP>") {
        for (int i = 0; i < kPepCount; ++i) v.push_back(PepConfidenceColumn(i));
      } else if (c.name == "lm<i>_x" || c.name == "lm<i>_y") {
        for (int i = 0; i < kLandmarks; ++i)
          v.push_back("lm" + std::to_string(i) + std::string(c.name.substr(5)));
      } else {
        v.emplace_back(c.name);
      }
    }
    return v;
  }();
  return names;
}

}  // namespace

const std::vector<FrameColumn>& FrameColumns() {
  static const std::vector<FrameColumn> table = {
      {"frame", "-", "frame index in the source, from 0"},
      {"timestamp", "s", "frame time from the start of the source"},
      {"time", "s", "key-frame time of a hand-written trajectory (render --trajectory)"},
      {"state", "-", "tracking state: lost, tracking or reacquired"},
      {"confidence", "[0, 1]", "the tracker's confidence in the face"},
      {"tracking_ok", "0/1", "1 when a face was tracked and its PEPs used (estimate)"},
      {"yaw_deg", "deg", "head yaw (turn), the subject's left positive; empty without a face"},
      {"pitch_deg", "deg", "head pitch (nod); empty without a face"},
      {"roll_deg", "deg", "head roll (tilt); empty without a face"},
      {"tx_mm", "mm", "head position in the camera frame, x"},
      {"ty_mm", "mm", "head position in the camera frame, y"},
      {"tz_mm", "mm", "head position in the camera frame, z (distance)"},
      {"lm<i>_x", "px", "landmark i (0-67, dlib's 68 points), x in the image; empty without a face"},
      {"lm<i>_y", "px", "landmark i, y in the image (down)"},
      {"<PEP>", "[-1, 1]",
       "PEP value, one column per code 1.1L ... 4.2 (paper Table 1); empty: not measured"},
      {"conf_<PEP>", "[0, 1]", "confidence of that PEP (0: not observed)"},
      {"P", "[-1, 1]", "pleasure of the PAD estimate (or of the trajectory)"},
      {"A", "[-1, 1]", "arousal"},
      {"D", "[-1, 1]", "dominance"},
      {"sigma_P", "PAD units", "posterior standard deviation of P"},
      {"sigma_A", "PAD units", "posterior standard deviation of A"},
      {"sigma_D", "PAD units", "posterior standard deviation of D"},
      {"residual", "PEP units", "RMS PEP residual of the fit; empty when no PEP was observed"},
      {"observed_peps", "count", "PEPs used by the estimate"},
      {"outlier_peps", "count", "PEPs the robust loss down-weighted"},
      {"nearest_word", "-", "the emotion word nearest the PAD estimate"},
      {"neutral_mode", "-", "which neutral face the PEPs are measured against"},
  };
  return table;
}

std::string PepColumn(int pep_index) { return std::string(PepTable()[pep_index].code); }
std::string PepConfidenceColumn(int pep_index) { return "conf_" + PepColumn(pep_index); }

const FrameColumn* FindFrameColumn(std::string_view name) {
  std::string_view family = name;
  if (IsPepCode(name)) {
    family = "<PEP>";
  } else if (name.substr(0, 5) == "conf_" && IsPepCode(name.substr(5))) {
    family = "conf_<PEP>";
  } else if (IsLandmark(name)) {
    family = name.back() == 'x' ? "lm<i>_x" : "lm<i>_y";
  } else if (name.find('<') != std::string_view::npos) {
    return nullptr;  // a family's own name is not a column
  }
  for (const FrameColumn& c : FrameColumns())
    if (c.name == family) return &c;
  return nullptr;
}

Status CheckFrameColumns(const CsvTable& table, bool allow_extra) {
  std::set<std::string> seen;
  const std::vector<std::string>& header = table.header();
  for (size_t c = 0; c < header.size(); ++c) {
    const std::string& name = header[c];
    const std::string where =
        table.origin() + ": header: column " + std::to_string(c + 1) + " '" + name + "'";
    if (!seen.insert(name).second) return Error{where + ": appears twice"};
    if (allow_extra || FindFrameColumn(name)) continue;
    const std::string* best = nullptr;
    size_t best_d = 0;
    for (const std::string& known : AllNames()) {
      const size_t d = EditDistance(name, known);
      if (!best || d < best_d) best = &known, best_d = d;
    }
    std::string hint;
    if (best && best_d <= std::max<size_t>(3, name.size() / 3)) hint = *best;
    // The old track spelling 1.1L_conf.
    if (name.size() > 5 && name.substr(name.size() - 5) == "_conf" &&
        IsPepCode(name.substr(0, name.size() - 5)))
      hint = "conf_" + name.substr(0, name.size() - 5);
    if (!hint.empty()) hint = " (did you mean '" + hint + "'?)";
    return Error{where + " is not a per-frame column" + hint};
  }
  return Status::Ok();
}

std::string FrameColumnsMarkdown() {
  std::string out = "| column | unit | meaning |\n|---|---|---|\n";
  for (const FrameColumn& c : FrameColumns()) {
    out += "| `" + std::string(c.name) + "` | " + std::string(c.unit) + " | " +
           std::string(c.meaning) + " |\n";
  }
  return out;
}

}  // namespace padface
