#pragma once
// Emotion words with their PAD coordinates, and nearest-word labelling.
//
// WHAT THIS REPRESENTS: three vocabularies, each with its source:
//  - kPaper: the paper's 14 candidate words (section 6.2). PAD = Li Xiaoming
//    et al. (2008) Chinese abbreviated-scale values divided by 5, rounded to
//    two decimals, which reproduces all eight values the paper prints in
//    Table 8 and Figure 8 (reference section 4.2).
//  - kRussellMehrabian: Russell & Mehrabian (1977) mean ratings of 27 terms
//    on [-1, 1] (reference section 4.1).
//  - kJaffe: the 7 expression categories of the pseudo expression database
//    with the paper's Table 6 category means (DESIGN.md section 3; the sign
//    of ANG's P is lost in the OCR text and taken as negative).
// THREAD SAFETY: immutable tables.

#include <optional>
#include <string_view>
#include <vector>

#include "padface/core/pad.h"

namespace padface {

enum class Vocabulary { kPaper, kRussellMehrabian, kJaffe };

std::string_view VocabularyName(Vocabulary v);  // "paper", "rm", "jaffe"
std::optional<Vocabulary> VocabularyFromName(std::string_view name);

struct EmotionWord {
  std::string_view name;     // as printed by the source ("Happy", "HAP")
  Vocabulary vocabulary;
  Pad pad;
  std::string_view note;     // e.g. the Chinese word or R&M term number
};

const std::vector<EmotionWord>& Words(Vocabulary v);

// Case-insensitive look-up. "rm:happy" or "jaffe:hap" selects a vocabulary;
// without a prefix the paper's words are tried first, then the JAFFE
// categories (also by full name: "anger", "fear", ...), then Russell &
// Mehrabian. Common aliases ("disgust", "scared"/"fear", "surprised", ...) map
// to the paper's words.
Expected<EmotionWord> FindWord(std::string_view query);

struct WordMatch {
  EmotionWord word;
  double distance;  // Euclidean in PAD space
};

// The `count` words of vocabulary `v` nearest to `pad`, nearest first.
std::vector<WordMatch> NearestWords(const Pad& pad, Vocabulary v, int count = 1);

}  // namespace padface
