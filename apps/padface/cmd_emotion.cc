// padface emotion WORD | P,A,D  and  padface questionnaire.
#include <array>
#include <iostream>
#include <optional>
#include <string>

#include <fmt/core.h>

#include "commands.h"
#include "padface/core/emotion_words.h"
#include "padface/core/questionnaire.h"

namespace padface::app {
namespace {

struct EmotionOptions {
  std::string query;
  std::string vocab = "paper";
  int count = 3;
  bool list = false;
  bool verbose = false;
};

int RunEmotion(const EmotionOptions& o) {
  std::vector<Vocabulary> vocabs;
  if (o.vocab == "all") {
    vocabs = {Vocabulary::kPaper, Vocabulary::kJaffe, Vocabulary::kRussellMehrabian};
  } else if (auto v = VocabularyFromName(o.vocab)) {
    vocabs = {*v};
  } else {
    std::cerr << "padface emotion: unknown vocabulary '" << o.vocab
              << "' (use paper, rm, jaffe or all)\n";
    return kExitUsage;
  }
  if (o.list) {
    for (Vocabulary v : vocabs) {
      for (const EmotionWord& w : Words(v)) {
        fmt::print("{:<6} {:<12} {:6.2f} {:6.2f} {:6.2f}  {}\n", VocabularyName(v), w.name,
                   w.pad.p, w.pad.a, w.pad.d, w.note);
      }
    }
    return kExitOk;
  }
  if (o.query.empty()) {
    std::cerr << "padface emotion: give a word (happy) or a PAD (0.5,0.2,0.3), or --list\n";
    return kExitUsage;
  }
  // A PAD triple gets the nearest words; anything else is looked up as a word.
  if (o.query.find(',') != std::string::npos) {
    auto pad = ParsePad(o.query);
    if (!pad) {
      std::cerr << "padface emotion: " << pad.error().message << "\n";
      return kExitUsage;
    }
    fmt::print("{:<6} {:<12} {:>6} {:>6} {:>6} {:>9}\n", "vocab", "word", "P", "A", "D",
               "distance");
    for (Vocabulary v : vocabs) {
      for (const WordMatch& m : NearestWords(*pad, v, o.count)) {
        fmt::print("{:<6} {:<12} {:6.2f} {:6.2f} {:6.2f} {:9.3f}\n", VocabularyName(v),
                   m.word.name, m.word.pad.p, m.word.pad.a, m.word.pad.d, m.distance);
      }
    }
    return kExitOk;
  }
  auto word = FindWord(o.query);
  if (!word) {
    std::cerr << "padface emotion: " << word.error().message << "\n";
    return kExitFailure;
  }
  std::cout << FormatPad(word->pad) << "\n";
  if (o.verbose) {
    std::cout << word->name << " (" << VocabularyName(word->vocabulary) << ": " << word->note
              << ")\n";
  }
  return kExitOk;
}

int RunQuestionnaire(const std::optional<std::string>& answers) {
  Expected<Pad> pad = Error{""};
  if (answers) {
    pad = ScoreQuestionnaireText(*answers);
  } else {
    std::array<int, kQuestionnaireItems> a{};
    std::cerr << "Rate each pair from -4 (left word) to +4 (right word), 0 = neither.\n";
    for (const QuestionnaireItem& item : QuestionnaireItems()) {
      while (true) {
        std::cerr << fmt::format("{:2}. {:>12} -4 ... +4 {:<12}: ", item.number, item.left,
                                 item.right);
        std::string line;
        if (!std::getline(std::cin, line)) {
          std::cerr << "\npadface questionnaire: input ended after " << item.number - 1
                    << " of 12 answers\n";
          return kExitFailure;
        }
        try {
          size_t used = 0;
          const int v = std::stoi(line, &used);
          if (line.find_first_not_of(" \t", used) == std::string::npos && v >= -4 && v <= 4) {
            a[item.number - 1] = v;
            break;
          }
        } catch (const std::exception&) {
        }
        std::cerr << "  please enter an integer from -4 to 4\n";
      }
    }
    pad = ScoreQuestionnaire(a);
  }
  if (!pad) {
    std::cerr << "padface questionnaire: " << pad.error().message << "\n";
    return kExitUsage;
  }
  std::cout << FormatPad(*pad, 4) << "\n";
  return kExitOk;
}

}  // namespace

void AddEmotionCommand(CLI::App& app, int* rc) {
  auto opts = std::make_shared<EmotionOptions>();
  CLI::App* sub = app.add_subcommand(
      "emotion", "PAD of an emotion word, or the emotion words nearest to a PAD");
  sub->add_option("query", opts->query, "an emotion word (happy, rm:angry, jaffe:SUR) or P,A,D");
  sub->add_option("--vocab", opts->vocab,
                  "vocabulary for nearest words and --list: paper, rm, jaffe or all")
      ->capture_default_str();
  sub->add_option("-n,--count", opts->count, "how many nearest words per vocabulary")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  sub->add_flag("--list", opts->list, "list the words of the vocabulary with their PAD");
  sub->add_flag("-v,--verbose", opts->verbose, "also print the word matched and its source");
  sub->callback([opts, rc] { *rc = RunEmotion(*opts); });
}

void AddQuestionnaireCommand(CLI::App& app, int* rc) {
  auto answers = std::make_shared<std::optional<std::string>>();
  CLI::App* sub = app.add_subcommand(
      "questionnaire",
      "score the 12-item PAD questionnaire (paper Table 5); asks the items when no --answers");
  sub->add_option_function<std::string>(
      "--answers", [answers](const std::string& s) { *answers = s; },
      "q1,...,q12, each an integer in -4..4");
  sub->callback([answers, rc] { *rc = RunQuestionnaire(*answers); });
}

}  // namespace padface::app
