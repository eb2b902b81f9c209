#include "padface/core/questionnaire.h"

#include <vector>

#include "padface/core/text.h"

namespace padface {
namespace {

const std::array<QuestionnaireItem, kQuestionnaireItems> kItems = {{
    {1, "Angry", "Activated", 'P', +1},
    {2, "Wide-awake", "Sleepy", 'A', -1},
    {3, "Controlled", "Controlling", 'D', +1},
    {4, "Friendly", "Scornful", 'P', -1},
    {5, "Calm", "Excited", 'A', +1},
    {6, "Dominant", "Submissive", 'D', -1},
    {7, "Cruel", "Joyful", 'P', +1},
    {8, "Interested", "Relaxed", 'A', -1},
    {9, "Guided", "Autonomous", 'D', +1},
    {10, "Excited", "Enraged", 'P', -1},
    {11, "Relaxed", "Hopeful", 'A', +1},
    {12, "Influential", "Influenced", 'D', -1},
}};

}  // namespace

const std::array<QuestionnaireItem, kQuestionnaireItems>& QuestionnaireItems() {
  return kItems;
}

Expected<Pad> ScoreQuestionnaire(const std::array<int, kQuestionnaireItems>& answers) {
  Pad pad;
  for (int i = 0; i < kQuestionnaireItems; ++i) {
    const int q = answers[i];
    if (q < -4 || q > 4) {
      return Error{"questionnaire item " + std::to_string(i + 1) +
                   " must be an integer in -4..4, got " + std::to_string(q)};
    }
    const QuestionnaireItem& item = kItems[i];
    const double contribution = item.sign * q / 16.0;
    if (item.dimension == 'P') pad.p += contribution;
    if (item.dimension == 'A') pad.a += contribution;
    if (item.dimension == 'D') pad.d += contribution;
  }
  return pad;
}

Expected<Pad> ScoreQuestionnaireText(const std::string& text) {
  const std::vector<std::string> parts = SplitTrim(text, ',');
  if (parts.size() != kQuestionnaireItems) {
    return Error{"expected 12 comma-separated answers, got " +
                 std::to_string(parts.size())};
  }
  std::array<int, kQuestionnaireItems> answers{};
  for (int i = 0; i < kQuestionnaireItems; ++i) {
    auto v = ParseInt(parts[i]);
    if (!v) return Error{"questionnaire item " + std::to_string(i + 1) + ": " + v.error().message};
    if (*v < -4 || *v > 4) {
      return Error{"questionnaire item " + std::to_string(i + 1) +
                   " must be an integer in -4..4, got " + std::to_string(*v)};
    }
    answers[i] = static_cast<int>(*v);
  }
  return ScoreQuestionnaire(answers);
}

}  // namespace padface
