#pragma once
// The 12-item abbreviated PAD questionnaire (paper Table 5; Li, Fu and Deng
// 2008), with its scoring (reference section 3).
//
// Each item is a pair of adjectives rated from -4 (left adjective) to +4
// (right adjective). Odd items score their dimension directly, even items in
// reverse:
//   P = ( Q1 - Q4 + Q7 - Q10) / 16,  A = (-Q2 + Q5 - Q8 + Q11) / 16,
//   D = ( Q3 - Q6 + Q9 - Q12) / 16   (each in [-1, 1]).
// THREAD SAFETY: immutable table; pure functions.

#include <array>
#include <string_view>

#include "padface/core/pad.h"

namespace padface {

inline constexpr int kQuestionnaireItems = 12;

struct QuestionnaireItem {
  int number;                 // 1..12
  std::string_view left;      // -4
  std::string_view right;     // +4
  char dimension;             // 'P', 'A' or 'D'
  int sign;                   // +1 or -1 (reverse-scored)
};

const std::array<QuestionnaireItem, kQuestionnaireItems>& QuestionnaireItems();

// Requires nothing; fails when an answer is outside -4..4.
Expected<Pad> ScoreQuestionnaire(const std::array<int, kQuestionnaireItems>& answers);

// Parses "q1,q2,...,q12" (integers in -4..4) and scores it.
Expected<Pad> ScoreQuestionnaireText(const std::string& text);

}  // namespace padface
