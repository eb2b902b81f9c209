// Stills are stills, and the neutral profile, end to end through the padface
// binary on real photos (skips without ../shared/data):
//   - a folder of two unrelated faces gives each image the PAD it gets alone
//     (no tracking state, temporal prior, filter or neutral carried over);
//   - --prior categories works on a folder of stills without --no-temporal;
//   - padface calibrate writes a profile that --neutral accepts; a bad one is
//     refused naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "test_support.h"

namespace padface {
namespace {
namespace fs = std::filesystem;

int RunPadface(const std::string& args, std::string* out) {
  return test::RunCommand(std::string(PADFACE_BIN) + " " + args, out);
}

class StillsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("padface_stills_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // P, A, D (as written) of every row of a CSV, in order.
  static std::vector<std::string> PadRows(const fs::path& csv) {
    auto t = CsvTable::Load(csv.string());
    EXPECT_TRUE(t.ok()) << csv;
    std::vector<std::string> out;
    if (!t.ok()) return out;
    for (size_t r = 0; r < t->rows(); ++r) {
      out.push_back(t->At(r, *t->Column("P")) + "," + t->At(r, *t->Column("A")) + "," +
                    t->At(r, *t->Column("D")) + "," + t->At(r, *t->Column("state")));
    }
    return out;
  }
  fs::path dir_;
};

TEST_F(StillsCli, FolderOfTwoUnrelatedFacesGivesEachItsOwnPad) {
  PADFACE_REQUIRE_DATA_PATH(faces, "faces/london/smiling");
  PADFACE_REQUIRE_DATA_PATH(jaffe, "jaffe/images");
  const fs::path a = fs::path(faces) / "001_08.jpg";
  const fs::path b = fs::path(jaffe) / "KA.SU1.36.tiff";
  ASSERT_TRUE(fs::exists(a) && fs::exists(b));
  const fs::path folder = dir_ / "two";
  fs::create_directories(folder);
  fs::create_symlink(a, folder / "a_london.jpg");
  fs::create_symlink(b, folder / "b_jaffe.tiff");
  std::string log;
  for (const std::string prior : {"neutral", "categories"}) {
    const fs::path out = dir_ / prior;
    ASSERT_EQ(RunPadface("analyze " + folder.string() + " --prior " + prior + " -o " + out.string(), &log), 0)
        << log;
    ASSERT_EQ(RunPadface("analyze " + (folder / "a_london.jpg").string() + " " +
                             (folder / "b_jaffe.tiff").string() + " --prior " + prior + " -o " +
                             out.string(),
                         &log),
              0)
        << log;
    const auto together = PadRows(out / "two.pad.csv");
    const auto alone_a = PadRows(out / "a_london.pad.csv");
    const auto alone_b = PadRows(out / "b_jaffe.pad.csv");
    ASSERT_EQ(together.size(), 2u);
    ASSERT_EQ(alone_a.size(), 1u);
    ASSERT_EQ(alone_b.size(), 1u);
    EXPECT_EQ(together[0], alone_a[0]) << prior;
    EXPECT_EQ(together[1], alone_b[0]) << prior;
    // And the two faces do read differently (the comparison is not vacuous).
    EXPECT_NE(together[0], together[1]);
  }
  // --sequence opts in to one face over time: accepted on a folder.
  ASSERT_EQ(RunPadface("analyze " + folder.string() + " --sequence -o " + (dir_ / "seq").string(), &log), 0)
      << log;
  EXPECT_EQ(PadRows(dir_ / "seq" / "two.pad.csv").size(), 2u);
}

// Issue 13, seventeenth round: --neutral-noise-full-covariance on a still
// read without its neutral (the stranger's predicted neutral) changes the
// read (the PEPs weighed by generalised least squares), and with the
// person's own neutral photo it changes nothing (a known neutral keeps its
// weights).
TEST_F(StillsCli, FullCovarianceWeighsOnlyTheStrangerNeutral) {
  PADFACE_REQUIRE_DATA_PATH(neutral, "faces/london/neutral");
  PADFACE_REQUIRE_DATA_PATH(smiling, "faces/london/smiling");
  const fs::path still = fs::path(smiling) / "001_08.jpg";
  const fs::path own = fs::path(neutral) / "001_03.jpg";
  ASSERT_TRUE(fs::exists(still) && fs::exists(own));
  std::string log;
  const auto read = [&](const std::string& flags, const std::string& name) {
    const fs::path out = dir_ / name;
    EXPECT_EQ(RunPadface("analyze " + still.string() + " " + flags + " -o " + out.string(), &log), 0)
        << log;
    return PadRows(out / "001_08.pad.csv");
  };
  const auto stranger = read("", "stranger");
  const auto stranger_full = read("--neutral-noise-full-covariance", "stranger_full");
  ASSERT_EQ(stranger.size(), 1u);
  ASSERT_EQ(stranger_full.size(), 1u);
  EXPECT_NE(stranger[0], stranger_full[0]);
  const auto given = read("--neutral " + own.string(), "given");
  const auto given_full = read("--neutral " + own.string() + " --neutral-noise-full-covariance", "given_full");
  ASSERT_EQ(given.size(), 1u);
  EXPECT_EQ(given, given_full);
}

// Issue 13, eighteenth round: --mixture-evidence (the category by the PEPs'
// marginal likelihood) changes the category read of a weak smile without
// its neutral (London 019: the joint MAP's HAP, P +0.54, the evidence's
// NEU, P +0.06, with the shipped models in session 18), and a
// run with it into the output folder of a run without it is analysed
// again, not resumed (the flag is in the outputs' digest).
TEST_F(StillsCli, MixtureEvidenceChangesTheReadAndIsNotResumedOver) {
  PADFACE_REQUIRE_DATA_PATH(smiling, "faces/london/smiling");
  const fs::path still = fs::path(smiling) / "019_08.jpg";
  ASSERT_TRUE(fs::exists(still));
  std::string log;
  const fs::path out = dir_ / "evidence";
  ASSERT_EQ(RunPadface("analyze " + still.string() + " -o " + out.string(), &log), 0) << log;
  const auto map = PadRows(out / "019_08.pad.csv");
  ASSERT_EQ(RunPadface("analyze " + still.string() + " --mixture-evidence -o " + out.string(), &log), 0)
      << log;
  const auto evidence = PadRows(out / "019_08.pad.csv");
  ASSERT_EQ(RunPadface("analyze " + still.string() + " --mixture-evidence -o " + (dir_ / "fresh").string(), &log),
            0)
      << log;
  ASSERT_EQ(map.size(), 1u);
  ASSERT_EQ(evidence.size(), 1u);
  EXPECT_NE(map, evidence);
  EXPECT_EQ(evidence, PadRows(dir_ / "fresh" / "019_08.pad.csv"));
}

TEST_F(StillsCli, CalibrateWritesAProfileThatNeutralAccepts) {
  PADFACE_REQUIRE_DATA_PATH(faces, "faces/london");
  const fs::path profile = dir_ / "me.neutral.json";
  std::string log;
  ASSERT_EQ(RunPadface("calibrate --source " + (fs::path(faces) / "neutral" / "001_03.jpg").string() +
                           " -o " + profile.string(),
                       &log),
            0)
      << log;
  auto text = ReadFile(profile.string());
  ASSERT_TRUE(text.ok());
  EXPECT_NE(text->find("\"schema\": \"padface.neutral_profile\""), std::string::npos);
  const std::string smiling = (fs::path(faces) / "smiling" / "001_08.jpg").string();
  ASSERT_EQ(RunPadface("analyze " + smiling + " --neutral " + profile.string() + " -o " +
                           (dir_ / "with").string(),
                       &log),
            0)
      << log;
  auto t = CsvTable::Load((dir_ / "with" / "001_08.pad.csv").string());
  ASSERT_TRUE(t.ok());
  ASSERT_EQ(t->rows(), 1u);
  EXPECT_EQ(t->At(0, *t->Column("neutral_mode")), "given");
  // The person's own neutral: the smile reads pleasant.
  EXPECT_GT(std::stod(t->At(0, *t->Column("P"))), 0.2);
  // A broken profile is refused, naming the file and the field.
  ASSERT_TRUE(WriteFileAtomic((dir_ / "bad.json").string(),
                              R"({"schema":"padface.neutral_profile","version":1,"landmarks":[[0,0]]})")
                  .ok());
  EXPECT_EQ(RunPadface("analyze " + smiling + " --neutral " + (dir_ / "bad.json").string() + " -o " +
                           (dir_ / "bad").string(),
                       &log),
            1);
  EXPECT_NE(log.find("bad.json: landmarks: expected 68"), std::string::npos) << log;
  // A missing source is a clear failure.
  EXPECT_EQ(RunPadface("calibrate --source " + (dir_ / "nope.mp4").string() + " -o " +
                           (dir_ / "x.json").string(),
                       &log),
            1);
  EXPECT_NE(log.find("nope.mp4"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir_ / "x.json"));
}

}  // namespace
}  // namespace padface
