// `padface analyze --fap --report` on the bundled avatar recording
// (recordings/avatar_pad_track.mp4, no external data): the .fap file reads
// back through padface's own reader into the FAPs of the per-frame PAD, and
// the HTML report is complete and self-contained.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>

#include "padface/core/csv.h"
#include "padface/core/fap_file.h"
#include "padface/core/io.h"
#include "padface/core/model_files.h"
#include "padface/synth/forward.h"
#include "test_support.h"

namespace padface {
using synth::PadToPeps;
using synth::PepsToFaps;
namespace {

int RunPadface(const std::string& args, std::string* out) {
  return test::RunCommand(std::string(PADFACE_BIN) + " " + args, out);
}

class AnalyzeOutputs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                     ("padface_analyze_outputs_" + std::to_string(::getpid())));
    std::filesystem::create_directories(*dir_);
    rc_ = RunPadface("analyze " + test::SourceRoot() + "/recordings/avatar_pad_track.mp4 -o " +
                         dir_->string() + " --fap --report",
                     &log_);
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static std::string Path(const std::string& name) { return (*dir_ / name).string(); }

  static std::filesystem::path* dir_;
  static int rc_;
  static std::string log_;
};
std::filesystem::path* AnalyzeOutputs::dir_ = nullptr;
int AnalyzeOutputs::rc_ = -1;
std::string AnalyzeOutputs::log_;

TEST_F(AnalyzeOutputs, FapFileReadsBackIntoTheFapsOfTheEstimatedPad) {
  ASSERT_EQ(rc_, 0) << log_;
  auto csv = CsvTable::Load(Path("avatar_pad_track.pad.csv"));
  ASSERT_TRUE(csv.ok()) << csv.error().message;
  auto fap = LoadFapFile(Path("avatar_pad_track.fap"));
  ASSERT_TRUE(fap.ok()) << fap.error().message;
  ASSERT_GT(csv->rows(), 100u);
  ASSERT_EQ(fap->frames.size(), csv->rows());
  const size_t pc = *csv->Column("P"), ac = *csv->Column("A"), dc = *csv->Column("D"),
               fc = *csv->Column("frame"), tc = *csv->Column("timestamp");
  // The frame rate of the input: that of its timestamps.
  const double span = std::stod(csv->At(csv->rows() - 1, tc)) - std::stod(csv->At(0, tc));
  EXPECT_NEAR(fap->fps, (csv->rows() - 1) / span, 0.01 * fap->fps);
  // The CSV keeps PAD to 5 decimals; the FAPs in the file were computed from
  // the unrounded PAD, so a value may differ by one unit where it lies at a
  // rounding boundary. All others must match exactly.
  int values = 0, exact = 0, nonzero = 0;
  for (size_t r = 0; r < csv->rows(); ++r) {
    const Pad pad{std::stod(csv->At(r, pc)), std::stod(csv->At(r, ac)), std::stod(csv->At(r, dc))};
    const Faps want = PepsToFaps(DefaultPepFapTemplates(), PadToPeps(DefaultPadPepModel(), pad));
    const FapFrame& got = fap->frames[r];
    EXPECT_EQ(got.number, std::stoi(csv->At(r, fc)));
    for (int n = 3; n <= kFapCount; ++n) {
      const double w = std::round(want[n]);
      ++values;
      ASSERT_LE(std::abs(got.faps[n] - w), 1.0) << "frame " << r << " FAP " << n;
      EXPECT_EQ(got.mask[n], got.faps[n] != 0.0) << "frame " << r << " FAP " << n;
      if (got.faps[n] == w) ++exact;
      if (got.faps[n] != 0.0) ++nonzero;
    }
  }
  EXPECT_GE(exact, values - values / 100) << exact << " of " << values << " exact";
  // The track holds expressions: the animation is not all neutral.
  EXPECT_GT(nonzero, static_cast<int>(csv->rows()));
}

TEST_F(AnalyzeOutputs, ReportIsCompleteAndSelfContained) {
  ASSERT_EQ(rc_, 0) << log_;
  auto html = ReadFile(Path("avatar_pad_track.html"));
  ASSERT_TRUE(html.ok()) << html.error().message;
  EXPECT_NE(html->find("<svg"), std::string::npos);
  EXPECT_NE(html->find("PAD over time"), std::string::npos);
  EXPECT_NE(html->find("Tracking confidence"), std::string::npos);
  EXPECT_NE(html->find("id=\"summary\""), std::string::npos);
  EXPECT_NE(html->find("mean P"), std::string::npos);
  EXPECT_NE(html->find("nearest emotion word"), std::string::npos);
  EXPECT_EQ(html->find("<script"), std::string::npos);
  // No network: nothing fetched (the SVG namespace URI is a name, not a fetch).
  for (const char* fetch :
       {"src=\"http", "href=\"http", "src=\"//", "href=\"//", "<link", "@import", "url("})
    EXPECT_EQ(html->find(fetch), std::string::npos) << fetch;
  const std::regex src("src=\"([^\"]+)\"");
  int images = 0, avatars = 0;
  for (auto it = std::sregex_iterator(html->begin(), html->end(), src);
       it != std::sregex_iterator(); ++it) {
    const std::string name = (*it)[1];
    EXPECT_EQ(name.find('/'), std::string::npos)
        << name << ": must be a relative file beside the page";
    EXPECT_TRUE(std::filesystem::is_regular_file(Path(name))) << name;
    EXPECT_GT(std::filesystem::file_size(Path(name)), 1000u) << name;
    ++images;
    if (name.find(".avatar.") != std::string::npos) ++avatars;
  }
  EXPECT_GE(images, 8);  // at least 4 keyframes, face and avatar each
  EXPECT_EQ(avatars * 2, images);
  // Done marker: a re-run skips the finished input.
  EXPECT_TRUE(std::filesystem::exists(Path("avatar_pad_track.done")));
}

}  // namespace
}  // namespace padface
