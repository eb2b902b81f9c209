// Foundation tests: value types, tables, questionnaire, emotion words.
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "padface/core/csv.h"
#include "padface/core/frame_columns.h"
#include "padface/core/emotion_words.h"
#include "padface/core/faps.h"
#include "padface/core/fapu.h"
#include "padface/core/pad.h"
#include "padface/core/peps.h"
#include "padface/core/questionnaire.h"
#include "test_support.h"

namespace padface {
namespace {

TEST(Peps, CodesRoundTripAndParseVariants) {
  for (const PepInfo& p : PepTable()) {
    ASSERT_EQ(PepFromCode(p.code), p.id);
    EXPECT_EQ(Index(p.id), &p - &PepTable()[0]);
  }
  EXPECT_EQ(PepFromCode("1.1l"), PepId::k1_1L);
  EXPECT_EQ(PepFromCode("PEP3.2"), PepId::k3_2);
  EXPECT_FALSE(PepFromCode("1.1"));
  EXPECT_FALSE(PepFromCode("5.1"));
  EXPECT_EQ(PaperPeps().size(), 12u);
}

TEST(Peps, KeyFapsAndGroupsFollowPaperTable2) {
  // Table 2 key FAPs, split per side as in DESIGN.md section 2.
  const std::pair<const char*, int> keys[] = {
      {"1.1L", 33}, {"1.1R", 34}, {"1.2L", 37}, {"1.2R", 38}, {"1.3L", 31}, {"1.3R", 32},
      {"2.1L", 19}, {"2.1R", 20}, {"2.2L", 23}, {"2.2R", 24}, {"2.3L", 25}, {"2.3R", 26},
      {"3.1", 5},   {"3.2", 12},  {"3.3", 16},  {"3.4", 6},   {"4.1", 3},   {"4.2", 15}};
  for (const auto& [code, fap] : keys) {
    const PepInfo& info = Info(*PepFromCode(code));
    EXPECT_EQ(info.key_fap, fap) << code;
    EXPECT_TRUE(InGroup(info.id, fap)) << code;
  }
  // Table 2 group sizes, with the per-side brow/eye groups half of the paper's.
  int total = 0;
  for (const PepInfo& p : PepTable()) {
    for (int f : p.group) total += f != 0;
  }
  EXPECT_EQ(total, 3 + 3 + 1 + 1 + 3 + 3 + 2 + 2 + 1 + 1 + 1 + 1 + 12 + 4 + 2 + 4 + 1 + 1);
  // Mirrored PEPs have mirrored groups.
  for (const PepInfo& p : PepTable()) {
    const PepInfo& m = Info(p.mirror);
    EXPECT_EQ(m.mirror, p.id);
    if (m.id == p.id) continue;
    for (int f : p.group) {
      if (f == 0) continue;
      EXPECT_TRUE(InGroup(m.id, FapTable(f).mirror)) << p.code << " F" << f;
    }
  }
}

TEST(Peps, SetGetAndAssignments) {
  Peps peps;
  ASSERT_TRUE(peps.Set("3.1", 0.25).ok());
  EXPECT_DOUBLE_EQ(*peps.Get("3.1"), 0.25);
  EXPECT_FALSE(peps.Set("9.9", 1.0).ok());
  auto parsed = ParsePepAssignments("1.1L=0.5, 4.2=-1");
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  EXPECT_DOUBLE_EQ((*parsed)[PepId::k1_1L], 0.5);
  EXPECT_DOUBLE_EQ((*parsed)[PepId::k4_2], -1.0);
  EXPECT_DOUBLE_EQ((*parsed)[PepId::k3_1], 0.0);
  EXPECT_FALSE(ParsePepAssignments("1.1L").ok());
  EXPECT_FALSE(ParsePepAssignments("1.1L=abc").ok());
  EXPECT_FALSE(ParsePepAssignments("7.7=0.1").ok());
}

TEST(Faps, Assignments) {
  auto parsed = ParseFapAssignments("3=400, 33=-200");
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  EXPECT_DOUBLE_EQ((*parsed)[3], 400.0);
  EXPECT_DOUBLE_EQ((*parsed)[33], -200.0);
  EXPECT_EQ(parsed->NonZeroCount(), 2);
  for (const char* bad : {"3", "0=1", "69=1", "x=1", "3=abc", "3=nan", "3=inf", "3=1e400"}) {
    auto r = ParseFapAssignments(bad);
    EXPECT_FALSE(r.ok()) << bad;
    if (!r.ok()) {
      EXPECT_NE(r.error().message.find(bad), std::string::npos) << r.error().message;
    }
  }
}

TEST(Faps, TableIsCompleteAndConsistent) {
  std::set<std::string_view> names;
  for (int n = 1; n <= kFapCount; ++n) {
    const FapInfo& f = FapTable(n);
    EXPECT_EQ(f.number, n);
    EXPECT_TRUE(names.insert(f.name).second) << "duplicate name " << f.name;
    EXPECT_EQ(FapFromName(f.name), n);
    if (f.mirror != 0) {
      const FapInfo& m = FapTable(f.mirror);
      EXPECT_EQ(m.mirror, n) << n;
      EXPECT_EQ(m.unit, f.unit) << n;
      if (f.motion == FapMotion::kTranslation) {
        // Mirroring in the sagittal plane flips x only.
        EXPECT_EQ(m.direction[0], -f.direction[0]) << n;
        EXPECT_EQ(m.direction[1], f.direction[1]) << n;
        EXPECT_EQ(m.direction[2], f.direction[2]) << n;
      }
    }
    if (f.motion != FapMotion::kOther) {
      const int len = std::abs(f.direction[0]) + std::abs(f.direction[1]) + std::abs(f.direction[2]);
      EXPECT_EQ(len, 1) << n;
    }
  }
}

TEST(Faps, SignConventionsFromReference) {
  // Reference section 1.2, "sign facts that are easy to get wrong".
  EXPECT_EQ(FapTable(19).direction, (std::array<int, 3>{0, -1, 0}));  // upper lid down
  EXPECT_EQ(FapTable(21).direction, (std::array<int, 3>{0, 1, 0}));   // lower lid up
  EXPECT_EQ(FapTable(23).direction, FapTable(24).direction);          // both eyes: left
  EXPECT_EQ(FapTable(37).direction, (std::array<int, 3>{-1, 0, 0}));  // left brow to midline
  EXPECT_EQ(FapTable(38).direction, (std::array<int, 3>{1, 0, 0}));   // right brow to midline
  EXPECT_EQ(FapTable(37).unit, FapuKind::kEs);
  EXPECT_EQ(FapTable(6).direction, (std::array<int, 3>{1, 0, 0}));    // left corner outward
  EXPECT_EQ(FapTable(12).direction, (std::array<int, 3>{0, 1, 0}));   // corner up = smile
  EXPECT_EQ(FapTable(3).direction, (std::array<int, 3>{0, -1, 0}));   // open_jaw down
  EXPECT_FALSE(FapTable(3).bidirectional);
  EXPECT_FALSE(FapTable(14).bidirectional);
  EXPECT_EQ(FapTable(5).unit, FapuKind::kMns);
  EXPECT_EQ(FapTable(19).unit, FapuKind::kIrisd);
  EXPECT_EQ(FapTable(48).unit, FapuKind::kAu);
  Faps faps;
  faps[68] = 2.0;
  EXPECT_EQ(faps.NonZeroCount(), 1);
}

TEST(Fapu, FromReferenceDistances) {
  auto f = Fapu::FromReferenceDistances(10.24, 62.0, 40.96, 20.48, 51.2);
  ASSERT_TRUE(f.ok());
  EXPECT_DOUBLE_EQ(f->Unit(FapuKind::kIrisd), 0.01);
  EXPECT_DOUBLE_EQ(f->Unit(FapuKind::kEns), 0.04);
  EXPECT_DOUBLE_EQ(f->Unit(FapuKind::kMns), 0.02);
  EXPECT_DOUBLE_EQ(f->Unit(FapuKind::kMw), 0.05);
  EXPECT_DOUBLE_EQ(f->Unit(FapuKind::kEs), 62.0 / 1024);
  EXPECT_DOUBLE_EQ(f->Unit(FapuKind::kAu), 1e-5);
  auto bad = Fapu::FromReferenceDistances(10, 0.0, 40, 20, 50);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("ES0"), std::string::npos);
  EXPECT_FALSE(Fapu::FromReferenceDistances(NAN, 1, 1, 1, 1).ok());
}

TEST(Pad, ParseAndFormat) {
  auto p = ParsePad(" 0.5, -0.25 ,1");
  ASSERT_TRUE(p.ok());
  EXPECT_DOUBLE_EQ(p->p, 0.5);
  EXPECT_DOUBLE_EQ(p->a, -0.25);
  EXPECT_DOUBLE_EQ(p->d, 1.0);
  EXPECT_EQ(FormatPad(*p), "0.50 -0.25 1.00");
  EXPECT_FALSE(ParsePad("0.5,0.2").ok());
  EXPECT_FALSE(ParsePad("0.5,x,0.2").ok());
  EXPECT_FALSE(ParsePad("0.5,nan,0.2").ok());
  EXPECT_FALSE(ParsePad("0.5,inf,0.2").ok());
  EXPECT_FALSE((Pad{1.5, 0, 0}).InUnitBox());
}

// Table 8 of the paper, exactly as printed (with Hostile from its caption and
// Optimism from Figure 8).
TEST(EmotionWords, PaperTable8Values) {
  const struct { const char* word; Pad pad; } table8[] = {
      {"Happy", {0.55, 0.24, 0.28}},    {"Surprise", {0.34, 0.34, 0.04}},
      {"Sad", {-0.18, 0.03, -0.14}},    {"Scared", {-0.19, 0.26, -0.13}},
      {"Angry", {-0.40, 0.22, 0.12}},   {"Disgusting", {-0.36, 0.08, 0.13}},
      {"Hostile", {-0.42, 0.20, 0.22}}, {"Optimism", {0.50, 0.21, 0.35}},
  };
  for (const auto& row : table8) {
    auto w = FindWord(std::string("paper:") + row.word);
    ASSERT_TRUE(w.ok()) << row.word;
    EXPECT_DOUBLE_EQ(w->pad.p, row.pad.p) << row.word;
    EXPECT_DOUBLE_EQ(w->pad.a, row.pad.a) << row.word;
    EXPECT_DOUBLE_EQ(w->pad.d, row.pad.d) << row.word;
  }
  EXPECT_EQ(Words(Vocabulary::kPaper).size(), 14u);
  EXPECT_EQ(Words(Vocabulary::kJaffe).size(), 7u);
}

TEST(EmotionWords, LookupPrecedenceAndAliases) {
  // Unqualified words prefer the paper's vocabulary.
  EXPECT_DOUBLE_EQ(FindWord("happy")->pad.p, 0.55);
  EXPECT_DOUBLE_EQ(FindWord("rm:happy")->pad.p, 0.81);
  EXPECT_DOUBLE_EQ(FindWord("jaffe:HAP")->pad.p, 0.63);
  EXPECT_EQ(FindWord("disgust")->name, "Disgusting");
  EXPECT_EQ(FindWord("neutral")->name, "NEU");
  EXPECT_EQ(FindWord("Fearful")->vocabulary, Vocabulary::kRussellMehrabian);
  EXPECT_FALSE(FindWord("flabbergasted").ok());
  EXPECT_FALSE(FindWord("xx:happy").ok());
}

TEST(EmotionWords, NearestWords) {
  // Every word is its own nearest neighbour.
  for (Vocabulary v : {Vocabulary::kPaper, Vocabulary::kJaffe, Vocabulary::kRussellMehrabian}) {
    for (const EmotionWord& w : Words(v)) {
      const auto near = NearestWords(w.pad, v, 1);
      ASSERT_EQ(near.size(), 1u);
      EXPECT_EQ(near[0].word.name, w.name);
      EXPECT_DOUBLE_EQ(near[0].distance, 0.0);
    }
  }
  // (0.5, 0.2, 0.3): Optimism at 0.051, Happy at 0.067, by hand.
  const auto near = NearestWords({0.5, 0.2, 0.3}, Vocabulary::kPaper, 2);
  ASSERT_EQ(near.size(), 2u);
  EXPECT_EQ(near[0].word.name, "Optimism");
  EXPECT_NEAR(near[0].distance, std::sqrt(0.0 + 0.01 * 0.01 + 0.05 * 0.05), 1e-12);
  EXPECT_EQ(near[1].word.name, "Happy");
  EXPECT_LE(near[0].distance, near[1].distance);
}

TEST(Questionnaire, ScoringOnHandComputedAnswers) {
  // All right-hand adjectives (+4): odd items +4, even items -4 contribute.
  // P = (4 - 4 + 4 - 4)/16 = 0, A = (-4 + 4 - 4 + 4)/16 = 0, D = 0.
  auto flat = ScoreQuestionnaireText("4,4,4,4,4,4,4,4,4,4,4,4");
  ASSERT_TRUE(flat.ok());
  EXPECT_DOUBLE_EQ(flat->p, 0.0);
  EXPECT_DOUBLE_EQ(flat->a, 0.0);
  EXPECT_DOUBLE_EQ(flat->d, 0.0);
  // Maximum on every dimension: odd +4, even -4.
  auto top = ScoreQuestionnaireText("4,-4,4,-4,4,-4,4,-4,4,-4,4,-4");
  ASSERT_TRUE(top.ok());
  // A's items are 2 (reverse), 5, 8 (reverse), 11: (-(-4) + 4 - (-4) + 4)/16 = 1.
  EXPECT_DOUBLE_EQ(top->p, 1.0);
  EXPECT_DOUBLE_EQ(top->a, 1.0);
  EXPECT_DOUBLE_EQ(top->d, 1.0);
  // Mixed: Q1=3, Q4=-1, Q7=2, Q10=0 -> P = (3 + 1 + 2 - 0)/16 = 0.375;
  // Q2=1, Q5=2, Q8=-2, Q11=0 -> A = (-1 + 2 + 2 + 0)/16 = 0.1875;
  // Q3=-4, Q6=2, Q9=-1, Q12=3 -> D = (-4 - 2 - 1 - 3)/16 = -0.625.
  auto mixed = ScoreQuestionnaireText("3,1,-4,-1,2,2,2,-2,-1,0,0,3");
  ASSERT_TRUE(mixed.ok());
  EXPECT_DOUBLE_EQ(mixed->p, 0.375);
  EXPECT_DOUBLE_EQ(mixed->a, 0.1875);
  EXPECT_DOUBLE_EQ(mixed->d, -0.625);
  EXPECT_FALSE(ScoreQuestionnaireText("5,0,0,0,0,0,0,0,0,0,0,0").ok());
  EXPECT_FALSE(ScoreQuestionnaireText("0,0,0").ok());
  EXPECT_FALSE(ScoreQuestionnaireText("0,0,0,0,0,0,0,0,0,0,0,1.5").ok());
  // Item table: odd items direct, even items reversed; 4 per dimension.
  int per_dim[3] = {0, 0, 0};
  for (const QuestionnaireItem& item : QuestionnaireItems()) {
    EXPECT_EQ(item.sign, item.number % 2 == 1 ? 1 : -1) << item.number;
    per_dim[item.dimension == 'P' ? 0 : item.dimension == 'A' ? 1 : 2]++;
  }
  EXPECT_EQ(per_dim[0], 4);
  EXPECT_EQ(per_dim[1], 4);
  EXPECT_EQ(per_dim[2], 4);
}

TEST(Csv, ParsesQuotesCommentsAndRejectsRaggedRows) {
  auto t = CsvTable::Parse("# comment\nname,v\n\"a,b\",1\n\"say \"\"hi\"\"\",2\n", "x.csv");
  ASSERT_TRUE(t.ok()) << t.error().message;
  ASSERT_EQ(t->rows(), 2u);
  EXPECT_EQ(t->At(0, 0), "a,b");
  EXPECT_EQ(t->At(1, 0), "say \"hi\"");
  EXPECT_EQ(t->LineOf(1), 4u);
  EXPECT_EQ(*t->Column("v"), 1u);
  auto bad = CsvTable::Parse("a,b\n1,2,3\n", "y.csv");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("y.csv:2"), std::string::npos);
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
}

// What CsvField writes, CsvTable reads back: line breaks (LF, CRLF, CR),
// quotes and commas inside a field, and the line numbers after them.
TEST(Csv, QuotedNewlinesRoundTrip) {
  const std::vector<std::string> fields = {"two\nlines", "crlf\r\nhere", "cr\ronly",
                                           "quote \" and, comma", " edge space "};
  std::string text = "name,v\n";
  for (size_t i = 0; i < fields.size(); ++i)
    text += CsvField(fields[i]) + "," + std::to_string(i) + "\n";
  text += "last,9\n";
  auto t = CsvTable::Parse(text, "nl.csv");
  ASSERT_TRUE(t.ok()) << t.error().message;
  ASSERT_EQ(t->rows(), fields.size() + 1);
  for (size_t i = 0; i < fields.size(); ++i) {
    EXPECT_EQ(t->At(i, 0), fields[i]) << i;
    EXPECT_EQ(t->At(i, 1), std::to_string(i));
  }
  // Header line 1; rows on lines 2, 4, 6, 8, 9; "last" on 10.
  EXPECT_EQ(t->LineOf(1), 4u);
  EXPECT_EQ(t->LineOf(fields.size()), 10u);
  EXPECT_EQ(t->At(fields.size(), 0), "last");
}

// The per-frame schema: every name the writers use is in it, families
// resolve, a misspelt name is refused with the nearest one.
TEST(FrameColumns, KnowsTheWritersNamesAndRefusesOthers) {
  for (const char* name : {"frame", "timestamp", "state", "confidence", "yaw_deg", "tz_mm", "lm0_x",
                           "lm67_y", "1.1L", "4.2", "conf_3.1", "P", "sigma_D", "residual",
                           "nearest_word", "neutral_mode", "tracking_ok", "time"}) {
    const FrameColumn* c = FindFrameColumn(name);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_FALSE(c->unit.empty()) << name;
    EXPECT_FALSE(c->meaning.empty()) << name;
  }
  EXPECT_EQ(FindFrameColumn("lm0_x")->unit, "px");
  EXPECT_EQ(FindFrameColumn("conf_2.1R")->name, "conf_<PEP>");
  for (const char* name : {"lm68_x", "lm01_x", "conf_9.9", "1.1l", "<PEP>", "Timestamp", ""})
    EXPECT_EQ(FindFrameColumn(name), nullptr) << name;
  EXPECT_EQ(PepConfidenceColumn(0), "conf_1.1L");

  auto table = [](const std::string& header) {
    return *CsvTable::Parse(header + "\n", "h.csv");
  };
  EXPECT_TRUE(CheckFrameColumns(table("frame,timestamp,1.1L,conf_1.1L,P,A,D"), false).ok());
  const struct {
    const char* header;
    const char* expect;
  } bad[] = {
      {"frame,timestamp_s", "h.csv: header: column 2 'timestamp_s' is not a per-frame column "
                            "(did you mean 'timestamp'?)"},
      {"1.1L,1.1L_conf", "column 2 '1.1L_conf' is not a per-frame column (did you mean "
                         "'conf_1.1L'?)"},
      {"P,sigmaP", "(did you mean 'sigma_P'?)"},
      {"P,P", "column 2 'P': appears twice"},
  };
  for (const auto& b : bad) {
    Status s = CheckFrameColumns(table(b.header), false);
    ASSERT_FALSE(s.ok()) << b.header;
    EXPECT_NE(s.error().message.find(b.expect), std::string::npos) << s.error().message;
  }
  EXPECT_TRUE(CheckFrameColumns(table("frame,my_note"), true).ok());
  EXPECT_FALSE(CheckFrameColumns(table("P,P"), true).ok());
  // The README table lists every entry.
  const std::string md = FrameColumnsMarkdown();
  for (const FrameColumn& c : FrameColumns())
    EXPECT_NE(md.find("| `" + std::string(c.name) + "` |"), std::string::npos) << c.name;
}

}  // namespace
}  // namespace padface

namespace padface {
namespace {

// The data root resolves (PADFACE_DATA or the CMake option) and holds the
// JAFFE images the later stages use: 213 TIFFs of 10 subjects.
TEST(DataRoot, SharedJaffeImagesAreReachable) {
  PADFACE_REQUIRE_DATA_PATH(dir, "jaffe/images");
  int tiffs = 0;
  std::set<std::string> subjects;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".tiff") {
      ++tiffs;
      subjects.insert(e.path().filename().string().substr(0, 2));
    }
  }
  EXPECT_EQ(tiffs, 213);
  EXPECT_EQ(subjects.size(), 10u);
}

}  // namespace
}  // namespace padface
