#include "padface/core/emotion_words.h"

#include <algorithm>

#include "padface/core/text.h"

namespace padface {
namespace {

// Li et al. 2008 raw values (-4..4) / 5, rounded: reference section 4.2. The
// eight words the paper prints (Happy, Surprise, Sad, Scared, Angry,
// Disgusting, Hostile, Optimism) match Table 8 exactly; the other six are the
// same rule applied to Li's values (Relax, Mildness, Dependent and Scornful
// raw values are marked [M] in the reference).
const std::vector<EmotionWord> kPaperWords = {
    {"Happy", Vocabulary::kPaper, {0.55, 0.24, 0.28}, "xiyue, Li (2.77, 1.21, 1.42)"},
    {"Optimism", Vocabulary::kPaper, {0.50, 0.21, 0.35}, "leguan, Li (2.48, 1.05, 1.75)"},
    {"Relax", Vocabulary::kPaper, {0.44, -0.13, 0.21}, "qingsong, Li (2.19, -0.66, 1.05)"},
    {"Surprise", Vocabulary::kPaper, {0.34, 0.34, 0.04}, "jingqi, Li (1.72, 1.71, 0.22)"},
    {"Mildness", Vocabulary::kPaper, {0.31, -0.16, 0.08}, "wenhe, Li (1.57, -0.79, 0.38)"},
    {"Dependent", Vocabulary::kPaper, {0.08, -0.16, -0.30}, "yilai, Li (0.39, -0.81, -1.48)"},
    {"Bored", Vocabulary::kPaper, {-0.11, -0.25, -0.17}, "wuliao, Li (-0.53, -1.25, -0.84)"},
    {"Sad", Vocabulary::kPaper, {-0.18, 0.03, -0.14}, "beishang, Li (-0.89, 0.17, -0.70)"},
    {"Scared", Vocabulary::kPaper, {-0.19, 0.26, -0.13}, "kongju, Li (-0.93, 1.30, -0.64)"},
    {"Anxious", Vocabulary::kPaper, {-0.19, 0.06, -0.13}, "jiaolv, Li (-0.95, 0.32, -0.63)"},
    {"Scornful", Vocabulary::kPaper, {-0.32, 0.06, 0.20}, "miaoshi, Li (-1.58, 0.32, 1.02)"},
    {"Disgusting", Vocabulary::kPaper, {-0.36, 0.08, 0.13}, "yanwu, Li (-1.80, 0.40, 0.67)"},
    {"Angry", Vocabulary::kPaper, {-0.40, 0.22, 0.12}, "fennu, Li (-1.98, 1.10, 0.60)"},
    {"Hostile", Vocabulary::kPaper, {-0.42, 0.20, 0.22}, "diyi, Li (-2.08, 1.00, 1.12)"},
};

const std::vector<EmotionWord> kRmWords = {
    {"Happy", Vocabulary::kRussellMehrabian, {0.81, 0.51, 0.46}, "R&M 31"},
    {"Joyful", Vocabulary::kRussellMehrabian, {0.76, 0.48, 0.35}, "R&M"},
    {"Friendly", Vocabulary::kRussellMehrabian, {0.69, 0.35, 0.30}, "R&M"},
    {"In love", Vocabulary::kRussellMehrabian, {0.82, 0.65, -0.05}, "R&M 49"},
    {"Carefree", Vocabulary::kRussellMehrabian, {0.78, 0.25, 0.41}, "R&M 33"},
    {"Untroubled", Vocabulary::kRussellMehrabian, {0.79, -0.01, 0.33}, "R&M 60"},
    {"Interested", Vocabulary::kRussellMehrabian, {0.64, 0.51, 0.17}, "R&M 8"},
    {"Thankful", Vocabulary::kRussellMehrabian, {0.61, 0.10, -0.13}, "R&M 44"},
    {"Hopeful", Vocabulary::kRussellMehrabian, {0.51, 0.23, 0.14}, "R&M 18"},
    {"Respectful", Vocabulary::kRussellMehrabian, {0.38, 0.13, -0.08}, "R&M 45"},
    {"Surprised", Vocabulary::kRussellMehrabian, {0.40, 0.67, -0.13}, "R&M 52"},
    {"Arrogant", Vocabulary::kRussellMehrabian, {0.00, 0.34, 0.48}, "R&M 9"},
    {"Shy", Vocabulary::kRussellMehrabian, {-0.15, 0.06, -0.34}, "R&M 117"},
    {"Angry", Vocabulary::kRussellMehrabian, {-0.51, 0.59, 0.25}, "R&M 82"},
    {"Enraged", Vocabulary::kRussellMehrabian, {-0.44, 0.72, 0.32}, "R&M"},
    {"Frustrated", Vocabulary::kRussellMehrabian, {-0.64, 0.52, 0.35}, "R&M"},
    {"Disgusted", Vocabulary::kRussellMehrabian, {-0.60, 0.35, 0.11}, "R&M 75"},
    {"Fearful", Vocabulary::kRussellMehrabian, {-0.64, 0.60, -0.43}, "R&M 101"},
    {"Humiliated", Vocabulary::kRussellMehrabian, {-0.63, 0.43, -0.38}, "R&M 99"},
    {"Confused", Vocabulary::kRussellMehrabian, {-0.53, 0.27, -0.32}, "R&M"},
    {"Displeased", Vocabulary::kRussellMehrabian, {-0.55, 0.16, -0.05}, "R&M 109"},
    {"Regretful", Vocabulary::kRussellMehrabian, {-0.52, 0.02, -0.21}, "R&M 123"},
    {"Shamed", Vocabulary::kRussellMehrabian, {-0.57, 0.01, -0.34}, "R&M 108"},
    {"Discouraged", Vocabulary::kRussellMehrabian, {-0.61, -0.15, -0.29}, "R&M 150"},
    {"Sad", Vocabulary::kRussellMehrabian, {-0.63, -0.27, -0.33}, "R&M 151"},
    {"Depressed", Vocabulary::kRussellMehrabian, {-0.72, -0.29, -0.41}, "R&M"},
    {"Bored", Vocabulary::kRussellMehrabian, {-0.65, -0.62, -0.33}, "R&M"},
};

// Table 6 of the paper (category means of the PAD annotation).
const std::vector<EmotionWord> kJaffeWords = {
    {"ANG", Vocabulary::kJaffe, {-0.59, 0.08, 0.47}, "anger (P sign restored)"},
    {"DIS", Vocabulary::kJaffe, {-0.59, -0.01, 0.40}, "disgust"},
    {"FEAR", Vocabulary::kJaffe, {-0.08, 0.18, -0.39}, "fear"},
    {"HAP", Vocabulary::kJaffe, {0.63, 0.40, 0.29}, "happiness"},
    {"NEU", Vocabulary::kJaffe, {0.03, -0.04, -0.07}, "neutral"},
    {"SAD", Vocabulary::kJaffe, {-0.28, -0.12, -0.37}, "sadness"},
    {"SUR", Vocabulary::kJaffe, {0.41, 0.55, 0.19}, "surprise"},
};

struct Alias {
  const char* alias;
  Vocabulary vocabulary;
  const char* word;
};
const Alias kAliases[] = {
    {"disgust", Vocabulary::kPaper, "Disgusting"},
    {"disgusted", Vocabulary::kPaper, "Disgusting"},
    {"surprised", Vocabulary::kPaper, "Surprise"},
    {"scared", Vocabulary::kPaper, "Scared"},
    {"fear", Vocabulary::kPaper, "Scared"},
    {"afraid", Vocabulary::kPaper, "Scared"},
    {"anger", Vocabulary::kPaper, "Angry"},
    {"happiness", Vocabulary::kPaper, "Happy"},
    {"joy", Vocabulary::kPaper, "Happy"},
    {"sadness", Vocabulary::kPaper, "Sad"},
    {"relaxed", Vocabulary::kPaper, "Relax"},
    {"optimistic", Vocabulary::kPaper, "Optimism"},
    {"neutral", Vocabulary::kJaffe, "NEU"},
    {"ne", Vocabulary::kJaffe, "NEU"},
    {"an", Vocabulary::kJaffe, "ANG"},
    {"di", Vocabulary::kJaffe, "DIS"},
    {"fe", Vocabulary::kJaffe, "FEAR"},
    {"ha", Vocabulary::kJaffe, "HAP"},
    {"sa", Vocabulary::kJaffe, "SAD"},
    {"su", Vocabulary::kJaffe, "SUR"},
    {"sup", Vocabulary::kJaffe, "SUR"},
};

std::optional<EmotionWord> FindIn(Vocabulary v, const std::string& lower) {
  for (const EmotionWord& w : Words(v)) {
    if (ToLower(w.name) == lower) return w;
  }
  return std::nullopt;
}

}  // namespace

std::string_view VocabularyName(Vocabulary v) {
  switch (v) {
    case Vocabulary::kPaper: return "paper";
    case Vocabulary::kRussellMehrabian: return "rm";
    case Vocabulary::kJaffe: return "jaffe";
  }
  return "?";
}

std::optional<Vocabulary> VocabularyFromName(std::string_view name) {
  const std::string n = ToLower(name);
  if (n == "paper") return Vocabulary::kPaper;
  if (n == "rm" || n == "russell" || n == "russell-mehrabian") return Vocabulary::kRussellMehrabian;
  if (n == "jaffe") return Vocabulary::kJaffe;
  return std::nullopt;
}

const std::vector<EmotionWord>& Words(Vocabulary v) {
  switch (v) {
    case Vocabulary::kPaper: return kPaperWords;
    case Vocabulary::kRussellMehrabian: return kRmWords;
    case Vocabulary::kJaffe: return kJaffeWords;
  }
  return kPaperWords;
}

Expected<EmotionWord> FindWord(std::string_view query) {
  std::string q = ToLower(Trim(query));
  const size_t colon = q.find(':');
  if (colon != std::string::npos) {
    auto v = VocabularyFromName(q.substr(0, colon));
    if (!v) {
      return Error{"unknown vocabulary '" + q.substr(0, colon) +
                   "' (use paper, rm or jaffe)"};
    }
    const std::string word = Trim(q.substr(colon + 1));
    if (auto w = FindIn(*v, word)) return *w;
    for (const Alias& a : kAliases) {
      if (a.vocabulary == *v && word == a.alias) return *FindIn(*v, ToLower(a.word));
    }
    return Error{"no emotion word '" + word + "' in vocabulary " +
                 std::string(VocabularyName(*v))};
  }
  if (auto w = FindIn(Vocabulary::kPaper, q)) return *w;
  for (const Alias& a : kAliases) {
    if (q == a.alias) return *FindIn(a.vocabulary, ToLower(a.word));
  }
  if (auto w = FindIn(Vocabulary::kJaffe, q)) return *w;
  if (auto w = FindIn(Vocabulary::kRussellMehrabian, q)) return *w;
  return Error{"unknown emotion word '" + std::string(query) +
               "' (try 'padface emotion --list')"};
}

std::vector<WordMatch> NearestWords(const Pad& pad, Vocabulary v, int count) {
  std::vector<WordMatch> all;
  for (const EmotionWord& w : Words(v)) all.push_back({w, Distance(pad, w.pad)});
  std::stable_sort(all.begin(), all.end(), [](const WordMatch& x, const WordMatch& y) {
    return x.distance < y.distance;
  });
  if (count >= 0 && static_cast<size_t>(count) < all.size()) all.resize(count);
  return all;
}

}  // namespace padface
