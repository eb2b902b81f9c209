#include "padface/inverse/pad_labels.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "padface/core/emotion_words.h"
#include "padface/core/text.h"

namespace padface::inverse {
namespace {

// Table 6 name of the category each rated emotion stands for.
constexpr std::array<const char*, kRatedEmotions> kRatedCategory = {"HAP", "SAD", "SUR",
                                                                     "ANG", "DIS", "FEAR"};

Pad CategoryPad(const std::string& canonical) {
  auto w = FindWord("jaffe:" + canonical);
  PADFACE_CHECK(w.ok(), "Table 6 category missing from the JAFFE vocabulary");
  return w->pad;
}

}  // namespace

Expected<std::string> CanonicalCategory(const std::string& name) {
  const std::string n = ToLower(Trim(name));
  static const std::map<std::string, std::string> kNames = {
      {"an", "ANG"},   {"ang", "ANG"},      {"anger", "ANG"},    {"angry", "ANG"},
      {"di", "DIS"},   {"dis", "DIS"},      {"disgust", "DIS"},  {"disgusted", "DIS"},
      {"fe", "FEAR"},  {"fea", "FEAR"},     {"fear", "FEAR"},    {"fearful", "FEAR"},
      {"ha", "HAP"},   {"hap", "HAP"},      {"happy", "HAP"},    {"happiness", "HAP"},
      {"ne", "NEU"},   {"neu", "NEU"},      {"neutral", "NEU"},  {"sa", "SAD"},
      {"sad", "SAD"},  {"sadness", "SAD"},  {"su", "SUR"},       {"sur", "SUR"},
      {"sup", "SUR"},  {"surprise", "SUR"}, {"surprised", "SUR"},
  };
  auto it = kNames.find(n);
  if (it == kNames.end()) {
    return Error{"unknown expression category '" + name +
                 "' (use AN DI FE HA NE SA SU or anger, disgust, fear, happy, neutral, sad, "
                 "surprise)"};
  }
  return it->second;
}

Expected<std::vector<Pad>> GradedPadLabels(const std::vector<LabelItem>& items,
                                           const LabelOptions& options) {
  PADFACE_CHECK(std::isfinite(options.gain) && options.gain >= 0, "gain must be >= 0");
  std::vector<std::string> cats;
  for (size_t i = 0; i < items.size(); ++i) {
    auto c = CanonicalCategory(items[i].category);
    if (!c) return Error{"item " + std::to_string(i + 1) + ": " + c.error().message};
    cats.push_back(*c);
    if (items[i].ratings) {
      for (double r : *items[i].ratings) {
        if (!std::isfinite(r) || r < 1.0 || r > 5.0) {
          return Error{"item " + std::to_string(i + 1) + ": rating " + std::to_string(r) +
                       " outside the 1..5 scale"};
        }
      }
    }
  }
  // Mean ratings per category over its rated items.
  std::map<std::string, std::array<double, kRatedEmotions>> sum;
  std::map<std::string, int> count;
  for (size_t i = 0; i < items.size(); ++i) {
    if (!items[i].ratings) continue;
    auto& s = sum[cats[i]];
    for (int k = 0; k < kRatedEmotions; ++k) s[k] += (*items[i].ratings)[k];
    count[cats[i]]++;
  }
  const Pad neutral = CategoryPad("NEU");
  std::vector<Pad> out;
  for (size_t i = 0; i < items.size(); ++i) {
    const Pad base = CategoryPad(cats[i]);
    Pad pad = base;
    if (items[i].ratings) {
      const auto& s = sum[cats[i]];
      const int n = count[cats[i]];
      for (int k = 0; k < kRatedEmotions; ++k) {
        const double dev = ((*items[i].ratings)[k] - s[k] / n) / 4.0;
        const bool own = cats[i] == kRatedCategory[k];
        const Pad target = own ? neutral : CategoryPad(kRatedCategory[k]);
        // Mixture: toward C_k; intensity: along C_c - C_NEU.
        const double sign = own ? -1.0 : 1.0;
        for (int d = 0; d < 3; ++d) {
          pad[d] += options.gain * dev * sign * (target[d] - base[d]);
        }
      }
      for (int d = 0; d < 3; ++d) pad[d] = std::clamp(pad[d], -1.0, 1.0);
    }
    out.push_back(pad);
  }
  return out;
}

}  // namespace padface::inverse
