// MPEG-4 FAP files: round trip through padface's writer and reader, and
// malformed files rejected with the line named.
#include <cmath>

#include <gtest/gtest.h>

#include "padface/core/emotion_words.h"
#include "padface/core/fap_file.h"
#include "padface/core/model_files.h"
#include "padface/synth/forward.h"

namespace padface {
using synth::PadToPeps;
using synth::PepsToFaps;
namespace {

Pad FindWordPad(const char* w) { return FindWord(w)->pad; }

TEST(FapFile, RoundTripOfTheForwardPath) {
  FapStream s;
  s.fps = 29.97;
  const char* words[] = {"happy", "sad", "surprise"};
  for (int i = 0; i < 3; ++i) {
    FapFrame f;
    f.number = i;
    f.faps = PepsToFaps(DefaultPepFapTemplates(),
                        PadToPeps(DefaultPadPepModel(), FindWordPad(words[i])));
    s.frames.push_back(f);
  }
  const std::string text = FormatFapFile(s);
  auto back = ParseFapFile(text, "rt.fap");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_DOUBLE_EQ(back->fps, 29.97);
  ASSERT_EQ(back->frames.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back->frames[i].number, i);
    for (int n = 3; n <= kFapCount; ++n) {
      EXPECT_EQ(back->frames[i].faps[n], std::round(s.frames[i].faps[n])) << "frame " << i << " F" << n;
      EXPECT_EQ(back->frames[i].mask[n], std::lround(s.frames[i].faps[n]) != 0);
    }
  }
  // Writing what was read gives the same text.
  EXPECT_EQ(FormatFapFile(*back), text);
}

TEST(FapFile, ReadsHighLevelFapsAndComments) {
  std::string mask(68 * 2, ' ');
  for (int i = 0; i < 68; ++i) mask[2 * i] = (i == 0 || i == 1 || i == 2) ? '1' : '0';
  const std::string text = "# comment\n2.1 other 25 1\n" + mask + "\n7 1 2 0 1 1 30 2 40 1 0 -120\n";
  auto s = ParseFapFile(text, "hl.fap");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->frames[0].number, 7);
  EXPECT_EQ(s->frames[0].faps[3], -120);
  EXPECT_TRUE(s->frames[0].mask[1]);
}

TEST(FapFile, RejectsMalformedFiles) {
  std::string zeros;
  for (int i = 0; i < 68; ++i) zeros += i ? " 0" : "1";
  const struct { std::string text; std::string what; } cases[] = {
      {"", "no header"},
      {"2.1 x 25\n", ":1: header"},
      {"2.1 x -3 1\n", "frame rate"},
      {"2.1 x 25 1\n1 0 1\n", ":2: mask line must hold 68"},
      {"2.1 x 25 1\n" + std::string(67 * 2, ' ') + "2 1\n", "mask"},
      {"2.1 x 25 1\n" + zeros + "\n", "ends after a mask line"},
      {"2.1 x 25 1\n" + zeros + "\n0\n", ":3: values line ends before FAP 1"},
      {"2.1 x 25 2\n", "declares 2 frames, found 0"},
  };
  for (const auto& c : cases) {
    auto r = ParseFapFile(c.text, "bad.fap");
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_NE(r.error().message.find(c.what), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().message.rfind("bad.fap", 0), 0u);
  }
  std::string m3;
  for (int i = 0; i < 68; ++i) m3 += std::string(i ? " " : "") + (i == 2 ? "1" : "0");
  auto extra = ParseFapFile("2.1 x 25 1\n" + m3 + "\n0 10 11\n", "bad.fap");
  ASSERT_FALSE(extra.ok());
  EXPECT_NE(extra.error().message.find("more than its mask"), std::string::npos);
  auto nan = ParseFapFile("2.1 x 25 1\n" + m3 + "\n0 nan\n", "bad.fap");
  ASSERT_FALSE(nan.ok());
}

}  // namespace
}  // namespace padface
