// `padface track` end to end: exit codes, CSV shape, no-face input, bad and
// truncated input (rows already computed are kept), the overlay video.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "noise_clip.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string err;
};

CliRun Track(const std::string& args, const fs::path& dir) {
  const std::string err_file = (dir / "stderr.txt").string();
  const std::string cmd = std::string(PADFACE_BINARY) + " track " + args + " 2>" + err_file;
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  return r;
}

std::vector<std::vector<std::string>> ReadCsv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    if (!line.empty() && line.back() == ',') f.push_back("");
    rows.push_back(f);
  }
  return rows;
}

class TrackCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("padface_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

constexpr int kColumns = 10 + 2 * 68 + 2 * 18 + 1;

TEST_F(TrackCli, NoFaceWritesLostRowsAndExitsZero) {
  cv::imwrite((dir_ / "blank.png").string(), cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 120, 150)));
  const CliRun r = Track((dir_ / "blank.png").string() + " -o " + (dir_ / "out.csv").string(), dir_);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("no face found"), std::string::npos) << r.err;
  const auto rows = ReadCsv(dir_ / "out.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].size(), static_cast<size_t>(kColumns));
  EXPECT_EQ(rows[0][2], "state");
  EXPECT_EQ(rows[1][2], "lost");
}

TEST_F(TrackCli, FaceImageGivesAllColumns) {
  const char* astronaut = "/usr/lib/python3/dist-packages/skimage/data/astronaut.png";
  if (!fs::exists(astronaut)) GTEST_SKIP() << astronaut << " missing (python3-skimage)";
  const CliRun r = Track(std::string(astronaut) + " -o " + (dir_ / "out.csv").string() + " --neutral " + astronaut, dir_);
  EXPECT_EQ(r.code, 0) << r.err;
  const auto rows = ReadCsv(dir_ / "out.csv");
  ASSERT_EQ(rows.size(), 2u);
  ASSERT_EQ(rows[1].size(), static_cast<size_t>(kColumns));
  EXPECT_EQ(rows[1][2], "reacquired");
  EXPECT_GT(std::stod(rows[1][3]), 0.5);          // confidence
  EXPECT_FALSE(rows[1][9].empty());               // tz_mm
  const double pep_3_1 = std::stod(rows[1][10 + 136 + 12]);
  EXPECT_NEAR(pep_3_1, 0.0, 1e-3);                // its own neutral
  EXPECT_EQ(rows[1].back(), "given");
}

TEST_F(TrackCli, MissingInputFailsNamingIt) {
  const CliRun r = Track((dir_ / "nope.mp4").string() + " -o " + (dir_ / "out.csv").string(), dir_);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("nope.mp4"), std::string::npos) << r.err;
  const CliRun u = Track("", dir_);
  EXPECT_EQ(u.code, 2);
}

TEST_F(TrackCli, TruncatedVideoKeepsRowsAndOverlay) {
  const fs::path full = dir_ / "noise.avi";
  ASSERT_TRUE(padface::test::WriteNoiseClip(full.string(), 60, 5));
  // Whole file with overlay: 60 rows, 60 overlay frames.
  CliRun r = Track(full.string() + " -o " + (dir_ / "a.csv").string() + " --overlay " + (dir_ / "ov.mp4").string(), dir_);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadCsv(dir_ / "a.csv").size(), 61u);
  cv::VideoCapture ov((dir_ / "ov.mp4").string());
  ASSERT_TRUE(ov.isOpened());
  int n = 0;
  cv::Mat f;
  while (ov.read(f)) ++n;
  EXPECT_EQ(n, 60);
  // Cut at half: exit 1, the rows decoded before the cut are in the CSV.
  padface::test::WriteCutCopy(full.string(), (dir_ / "cut.avi").string(), 0.5);
  r = Track((dir_ / "cut.avi").string() + " -o " + (dir_ / "b.csv").string(), dir_);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("cut.avi"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("decoding stopped"), std::string::npos) << r.err;
  const auto rows = ReadCsv(dir_ / "b.csv");
  EXPECT_GT(rows.size(), 10u);
  EXPECT_LT(rows.size(), 61u);
}

// The per-frame schema joins the commands: `track` output read by
// `estimate` keeps each PEP's confidence (observed_peps counts the PEPs
// with a confidence, not all 18), and `analyze` output is a `render
// --trajectory` input. A column outside the schema is refused.
const std::string kClip = std::string(PADFACE_TEST_SOURCE_ROOT) + "/recordings/warped_astronaut.mp4";

int Padface(const std::string& args, std::string* out) {
  return padface::test::RunCommand(std::string(PADFACE_BINARY) + " " + args, out);
}

TEST_F(TrackCli, TrackThenEstimateKeepsConfidences) {
  const std::string track_csv = (dir_ / "t.csv").string(), est_csv = (dir_ / "e.csv").string();
  std::string out;
  // Without the pupil finder the eye PEPs have confidence 0 but a value.
  ASSERT_EQ(Padface("track " + kClip + " --no-pupils -o " + track_csv, &out), 0) << out;
  ASSERT_EQ(Padface("estimate --peps " + track_csv + " -o " + est_csv, &out), 0) << out;
  auto t = padface::CsvTable::Load(track_csv);
  auto e = padface::CsvTable::Load(est_csv);
  ASSERT_TRUE(t.ok() && e.ok());
  ASSERT_EQ(t->rows(), e->rows());
  std::vector<size_t> conf_cols;
  for (size_t c = 0; c < t->header().size(); ++c)
    if (t->header()[c].rfind("conf_", 0) == 0) conf_cols.push_back(c);
  ASSERT_EQ(conf_cols.size(), 18u);
  int rows_with_unobserved = 0;
  for (size_t r = 0; r < t->rows(); ++r) {
    int observed = 0;
    for (size_t c : conf_cols) observed += std::stod(t->At(r, c)) >= 1e-6 ? 1 : 0;
    rows_with_unobserved += observed < 18 ? 1 : 0;
    EXPECT_EQ(e->At(r, *e->Column("observed_peps")), std::to_string(observed)) << "row " << r;
    EXPECT_EQ(e->At(r, *e->Column("timestamp")).substr(0, 4),
              t->At(r, *t->Column("timestamp")).substr(0, 4));
  }
  // Some PEPs are unobserved on some frames: a reader that dropped the
  // confidences would count 18 there.
  EXPECT_GT(rows_with_unobserved, 0);

  // The old spelling of a confidence column is refused, naming the new one.
  std::string text = *padface::ReadFile(track_csv);
  text.replace(text.find("conf_1.1L"), 9, "1.1L_conf");
  ASSERT_TRUE(padface::WriteFileAtomic((dir_ / "old.csv").string(), text).ok());
  EXPECT_EQ(Padface("estimate --peps " + (dir_ / "old.csv").string() + " -o " + est_csv, &out), 1);
  EXPECT_NE(out.find("old.csv: header: column"), std::string::npos) << out;
  EXPECT_NE(out.find("'1.1L_conf' is not a per-frame column (did you mean 'conf_1.1L'?)"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("--ignore-extra-columns"), std::string::npos) << out;
  EXPECT_EQ(Padface("estimate --ignore-extra-columns --peps " + (dir_ / "old.csv").string() +
                        " -o " + est_csv,
                    &out),
            0)
      << out;
}

TEST_F(TrackCli, RenderTrajectoryAcceptsAnalyzeOutput) {
  std::string out;
  ASSERT_EQ(Padface("analyze " + kClip + " -o " + dir_.string(), &out), 0) << out;
  const std::string pad_csv = (dir_ / "warped_astronaut.pad.csv").string();
  ASSERT_TRUE(fs::exists(pad_csv)) << out;
  const std::string video = (dir_ / "traj.avi").string();
  ASSERT_EQ(Padface("render --trajectory " + pad_csv + " -o " + video + " --size 160x120", &out), 0)
      << out;
  cv::VideoCapture v(video);
  ASSERT_TRUE(v.isOpened());
  int n = 0;
  cv::Mat f;
  while (v.read(f)) ++n;
  // 50 frames at 25 fps span 1.96 s: 49 or 50 frames at render's 25 fps.
  EXPECT_GE(n, 49);
  EXPECT_LE(n, 50);

  // A column outside the schema: refused, unless --ignore-extra-columns.
  std::string text = *padface::ReadFile(pad_csv);
  text.replace(text.find("nearest_word"), 12, "nearest_wrd");
  ASSERT_TRUE(padface::WriteFileAtomic((dir_ / "typo.csv").string(), text).ok());
  EXPECT_EQ(Padface("render --trajectory " + (dir_ / "typo.csv").string() + " -o " + video, &out),
            1);
  EXPECT_NE(out.find("'nearest_wrd' is not a per-frame column (did you mean 'nearest_word'?)"),
            std::string::npos)
      << out;
  EXPECT_EQ(Padface("render --ignore-extra-columns --trajectory " + (dir_ / "typo.csv").string() +
                        " -o " + video + " --size 160x120",
                    &out),
            0)
      << out;
}

}  // namespace
