// The runtime library in-process (no padface binary): the frame pipeline
// over a recorded clip through sinks, a stop midway, and the regression
// comparator's gtest front end (every clip of recordings/regression.json
// replayed in-process and compared with its golden, as `padface replay
// --manifest` does).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <functional>
#include <sstream>

#include "padface/capture/recording.h"
#include "padface/core/csv.h"
#include "padface/core/emotion_words.h"
#include "padface/core/fap_file.h"
#include "padface/core/io.h"
#include "padface/core/frame_columns.h"
#include "padface/core/model_files.h"
#include "padface/runtime/calibrate.h"
#include "padface/runtime/estimate_rows.h"
#include "padface/runtime/frame_sink.h"
#include "padface/runtime/regression.h"
#include "test_support.h"
#include "two_pass_clips.h"

namespace padface::runtime {
namespace {

using capture::Frame;
using test::AnalysisRows;
using test::Joined;
using capture::OpenRecording;
using capture::ParseRecordingSidecar;
using capture::RecordingSidecarPath;

namespace fs = std::filesystem;

const std::string kClip = test::SourceRoot() + "/recordings/warped_astronaut.mp4";

// Counts what it is given, and checks every frame's numbers as they come.
class CheckingSink : public FrameSink {
 public:
  Status Write(const Frame& f, const PipelineFrame& p) override {
    timestamps.push_back(f.timestamp_s);
    if (p.ok) ++faces;
    for (int d = 0; d < 3; ++d) {
      if (!std::isfinite(p.estimate.pad[d]) || std::abs(p.estimate.pad[d]) > 1) ++bad_numbers;
      if (!(p.estimate.sigma[d] > 0)) ++bad_numbers;
    }
    for (int i = 0; i < kPepCount; ++i)
      if (!std::isfinite(p.analysis.peps.value[PepAt(i)])) ++bad_numbers;
    return Status::Ok();
  }
  Status Finish(bool c) override {
    finished = true;
    complete = c;
    return Status::Ok();
  }
  std::vector<double> timestamps;
  int faces = 0, bad_numbers = 0;
  bool finished = false, complete = false;
};

class RuntimePipeline : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("padface_runtime_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(RuntimePipeline, RunsAClipThroughEverySink) {
  auto source = OpenRecording(kClip);
  ASSERT_TRUE(source.ok()) << source.error().message;
  auto sidecar = ParseRecordingSidecar(*ReadFile(RecordingSidecarPath(kClip)), kClip);
  ASSERT_TRUE(sidecar.ok());
  auto pipeline = FramePipeline::Create(PipelineOptions{}, DefaultPepFapTemplates(),
                                        DefaultPadPepModel(), false);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  std::ostringstream csv;
  CsvSink csv_sink(&csv);
  auto jsonl = JsonlSink::Open((dir_ / "a.jsonl").string());
  ASSERT_TRUE(jsonl.ok());
  FapSink fap((dir_ / "a.fap").string(), "a", 25.0, DefaultPepFapTemplates(), DefaultPadPepModel());
  CheckingSink check;
  int callbacks = 0;
  RunOptions ro;
  ro.on_frame = [&](const Frame&, const PipelineFrame&) { ++callbacks; };
  const RunStats s = RunPipeline(**source, *pipeline, {&csv_sink, jsonl->get(), &fap, &check}, ro);
  ASSERT_FALSE(s.error) << s.error->message;
  EXPECT_FALSE(s.stopped);
  // Every frame of the recording, on its recorded timestamps.
  ASSERT_EQ(s.frames, sidecar->frame_count);
  EXPECT_EQ(callbacks, s.frames);
  ASSERT_EQ(check.timestamps.size(), sidecar->timestamps_s.size());
  for (size_t i = 0; i < check.timestamps.size(); ++i)
    EXPECT_NEAR(check.timestamps[i], sidecar->timestamps_s[i], 1e-9) << i;
  EXPECT_EQ(check.bad_numbers, 0);
  EXPECT_EQ(check.faces, s.tracked);
  EXPECT_EQ(s.tracked, s.frames);  // the warped photo's face is found on every frame
  EXPECT_TRUE(check.finished && check.complete);
  // The CSV is of the per-frame schema, one row per frame.
  auto table = CsvTable::Parse(csv.str(), "in-process");
  ASSERT_TRUE(table.ok()) << table.error().message;
  EXPECT_TRUE(CheckFrameColumns(*table, false).ok());
  EXPECT_EQ(table->rows(), static_cast<size_t>(s.frames));
  // The JSON Lines and the .fap file: one record per frame.
  const std::string jl = *ReadFile((dir_ / "a.jsonl").string());
  EXPECT_EQ(std::count(jl.begin(), jl.end(), '\n'), s.frames);
  auto fap_file = LoadFapFile((dir_ / "a.fap").string());
  ASSERT_TRUE(fap_file.ok()) << fap_file.error().message;
  EXPECT_EQ(fap_file->frames.size(), static_cast<size_t>(s.frames));
  // The mean PAD is the mean of the CSV's P over the tracked frames.
  double p_sum = 0;
  for (size_t r = 0; r < table->rows(); ++r) p_sum += *table->Number(r, *table->Column("P"));
  EXPECT_NEAR(s.mean_pad.p, p_sum / table->rows(), 1e-4);
}

TEST_F(RuntimePipeline, AStopKeepsTheRowsAndSkipsEndOfRunOutputs) {
  auto source = OpenRecording(kClip);
  ASSERT_TRUE(source.ok());
  auto pipeline = FramePipeline::Create(PipelineOptions{}, DefaultPepFapTemplates(),
                                        DefaultPadPepModel(), false);
  ASSERT_TRUE(pipeline.ok());
  auto csv = CsvSink::Open((dir_ / "a.csv").string());
  ASSERT_TRUE(csv.ok());
  FapSink fap((dir_ / "a.fap").string(), "a", 25.0, DefaultPepFapTemplates(), DefaultPadPepModel());
  CheckingSink check;
  std::atomic<bool> stop{false};
  RunOptions ro;
  ro.stop = &stop;
  ro.on_frame = [&](const Frame& f, const PipelineFrame&) { stop = f.index >= 9; };
  const RunStats s = RunPipeline(**source, *pipeline, {csv->get(), &fap, &check}, ro);
  EXPECT_FALSE(s.error);
  EXPECT_TRUE(s.stopped);
  EXPECT_EQ(s.frames, 10);
  EXPECT_TRUE(check.finished);
  EXPECT_FALSE(check.complete);
  auto table = CsvTable::Load((dir_ / "a.csv").string());
  ASSERT_TRUE(table.ok());
  EXPECT_EQ(table->rows(), 10u);          // the rows computed are kept
  EXPECT_FALSE(fs::exists(dir_ / "a.fap"));  // written only for a whole clip
}

// `estimate`'s rows without the command: one output row per input row with
// the input's frame and time (else index and index / fps), a lost row's
// PEPs ignored, the offsets forced on moving a row they would not otherwise
// touch, and with the temporal prior a time going back named by its line.
TEST(EstimateRows, OneRowPerInputAndTheTemporalErrorNamesTheLine) {
  const PadPepModel& model = DefaultPadPepModel();
  auto parse = [](const std::string& text) {
    auto table = CsvTable::Parse(text, "rows.csv");
    EXPECT_TRUE(table.ok());
    auto rows = inverse::ParsePepRows(*table);
    EXPECT_TRUE(rows.ok()) << (rows.ok() ? "" : rows.error().message);
    return *rows;
  };
  const auto untimed = parse("3.2,1.3L,1.3R\n0.6,0.2,0.2\n0.6,0.2,0.2\n");
  EstimateRowsOptions o;
  o.fps = 4;
  auto csv = EstimateRowsCsv(untimed, "rows.csv", model, o);
  ASSERT_TRUE(csv.ok()) << csv.error().message;
  auto out = CsvTable::Parse(*csv, "out");
  ASSERT_TRUE(out.ok());
  ASSERT_EQ(out->rows(), 2u);
  EXPECT_EQ(out->At(1, *out->Column("frame")), "1");
  EXPECT_EQ(out->At(1, *out->Column("timestamp")), "0.250000");
  EXPECT_EQ(out->At(0, *out->Column("P")), out->At(1, *out->Column("P")));  // rows alone
  EXPECT_GT(std::stod(out->At(0, *out->Column("P"))), 0.1);  // corners up reads pleasant

  const auto timed = parse("frame,timestamp,tracking_ok,3.2\n7,1.0,1,0.6\n8,1.5,0,0.6\n9,1.2,1,0.6\n");
  csv = EstimateRowsCsv(timed, "rows.csv", model, o);
  ASSERT_TRUE(csv.ok()) << csv.error().message;
  out = CsvTable::Parse(*csv, "out");
  ASSERT_TRUE(out.ok());
  ASSERT_EQ(out->rows(), 3u);
  EXPECT_EQ(out->At(0, *out->Column("frame")), "7");
  EXPECT_EQ(out->At(1, *out->Column("timestamp")), "1.500000");
  EXPECT_EQ(out->At(1, *out->Column("observed_peps")), "0");  // lost: nothing observed
  EXPECT_EQ(out->At(1, *out->Column("residual")), "");
  o.filter.temporal = true;
  csv = EstimateRowsCsv(timed, "rows.csv", model, o);
  ASSERT_FALSE(csv.ok());
  EXPECT_NE(csv.error().message.find("rows.csv:4"), std::string::npos) << csv.error().message;

  o.filter.temporal = false;
  o.estimator.prior = inverse::PriorKind::kCategories;
  const auto plain = EstimateRowsCsv(untimed, "rows.csv", model, o);
  o.category_pep_offsets = true;
  const auto forced = EstimateRowsCsv(untimed, "rows.csv", model, o);
  o.category_pep_offsets = false;
  const auto never = EstimateRowsCsv(untimed, "rows.csv", model, o);
  ASSERT_TRUE(plain.ok() && forced.ok() && never.ok());
  EXPECT_EQ(*plain, *never);  // no neutral_mode column: off unless forced
  EXPECT_NE(*plain, *forced);

  // With the column: given on, stranger off, calibrating as the row before;
  // forcing either way ignores the column.
  const auto moded = parse(
      "neutral_mode,3.2,1.3L,1.3R\ngiven,0.6,0.2,0.2\ncalibrating,0.6,0.2,0.2\n"
      "stranger,0.6,0.2,0.2\ncalibrating,0.6,0.2,0.2\n");
  const auto pads = [&](const std::optional<bool>& forced_offsets) {
    EstimateRowsOptions mo = o;
    mo.category_pep_offsets = forced_offsets;
    auto text = EstimateRowsCsv(moded, "rows.csv", model, mo);
    EXPECT_TRUE(text.ok());
    auto t = CsvTable::Parse(*text, "out");
    EXPECT_TRUE(t.ok());
    std::vector<std::string> r;
    for (size_t i = 0; i < t->rows(); ++i) r.push_back(t->At(i, *t->Column("P")));
    return r;
  };
  const auto follow = pads(std::nullopt), on = pads(true), off = pads(false);
  ASSERT_EQ(follow.size(), 4u);
  const std::string p_on = CsvTable::Parse(*forced, "f")->At(0, 3);
  const std::string p_off = CsvTable::Parse(*plain, "p")->At(0, 3);
  ASSERT_NE(p_on, p_off);
  EXPECT_EQ(follow[0], p_on);   // given
  EXPECT_EQ(follow[1], p_on);   // calibrating after given
  EXPECT_EQ(follow[2], p_off);  // stranger
  EXPECT_EQ(follow[3], p_off);  // calibrating after stranger
  for (const std::string& p : on) EXPECT_EQ(p, p_on);
  for (const std::string& p : off) EXPECT_EQ(p, p_off);
}

TEST(RuntimeOptions, ErrorsNameTheOptionNotAFlag) {
  PipelineOptions o;
  o.stranger_model = "/nonexistent/stranger.json";
  auto p = FramePipeline::Create(o, DefaultPepFapTemplates(), DefaultPadPepModel(), false);
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.error().message.rfind("stranger_model: ", 0), 0u) << p.error().message;
  EXPECT_NE(p.error().message.find("/nonexistent/stranger.json"), std::string::npos);
  PipelineOptions n;
  n.neutral_images = {"/nonexistent/me.png"};
  auto q = FramePipeline::Create(n, DefaultPepFapTemplates(), DefaultPadPepModel(), false);
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.error().message.rfind("neutral_images: ", 0), 0u) << q.error().message;
}

// The comparator on tables it can be sure of: equal passes, a moved PEP is
// named with its frame, a NaN never passes, a missing golden column fails.
TEST(RuntimeComparator, NamesTheDriftAndItsFrame) {
  auto golden_text = GoldenText(*ReadFile(test::SourceRoot() + "/recordings/golden/warped_astronaut.csv"),
                                "golden");
  ASSERT_TRUE(golden_text.ok()) << golden_text.error().message;
  auto golden = CsvTable::Parse(*golden_text, "golden");
  ASSERT_TRUE(golden.ok());
  auto same = Compare(*golden, *golden);
  ASSERT_TRUE(same.ok());
  EXPECT_TRUE(Failures(*same, DefaultTolerances()).empty());
  EXPECT_EQ(same->frames_changed, 0);

  std::string moved = *golden_text;
  auto table = *CsvTable::Parse(moved, "m");
  const size_t col = *table.Column("3.1");
  // Rebuild row 7 with 3.1 moved by 0.5 and row 8's P made NaN.
  std::string out;
  for (size_t c = 0; c < table.header().size(); ++c) out += (c ? "," : "") + table.header()[c];
  out += "\n";
  for (size_t r = 0; r < table.rows(); ++r) {
    for (size_t c = 0; c < table.header().size(); ++c) {
      std::string v = table.At(r, c);
      if (r == 7 && c == col) v = std::to_string(std::stod(v) + 0.5);
      if (r == 8 && table.header()[c] == "P") v = "nan";
      out += (c ? "," : "") + v;
    }
    out += "\n";
  }
  auto actual = CsvTable::Parse(out, "actual");
  ASSERT_TRUE(actual.ok());
  auto c = Compare(*golden, *actual);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c->drift.at("pep").max, 0.5, 1e-5);
  EXPECT_EQ(c->drift.at("pep").column, "3.1");
  EXPECT_EQ(c->drift.at("pep").frame, std::stoi(table.At(7, 0)));
  EXPECT_TRUE(std::isinf(c->drift.at("pad").max));
  const auto failures = Failures(*c, DefaultTolerances());
  ASSERT_EQ(failures.size(), 2u);
  EXPECT_NE(failures[0].find("pep: drift 0.5"), std::string::npos) << failures[0];

  Tolerances t;
  EXPECT_FALSE(ParseTolerances("pep=x", &t).ok());
  EXPECT_FALSE(ParseTolerances("speed=1", &t).ok());
  ASSERT_TRUE(ParseTolerances("pep=0.5,pad=0.1", &t).ok());
  EXPECT_DOUBLE_EQ(t.at("pep"), 0.5);
}

// A golden written, rewritten and compared through the runtime (what
// `padface replay --compare / --update-golden` does), and the drift table.
TEST_F(RuntimePipeline, GoldenRewriteAndCompareWithTheTable) {
  auto text = GoldenText(*ReadFile(test::SourceRoot() + "/recordings/golden/warped_astronaut.csv"),
                         "golden");
  ASSERT_TRUE(text.ok()) << text.error().message;
  auto actual = CsvTable::Parse(*text, "actual");
  ASSERT_TRUE(actual.ok());
  const std::string path = (dir_ / "sub" / "g.csv").string();
  auto none = CompareWithGolden(path, *actual);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().message, path + ": no such golden (write it with --update-golden)");
  auto first = RewriteGolden(path, *text, *actual);  // makes the folder
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_FALSE(first->existed);
  EXPECT_FALSE(first->before.has_value());
  EXPECT_EQ(*ReadFile(path), *text);
  auto again = RewriteGolden(path, *text, *actual);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->existed);
  ASSERT_TRUE(again->before.has_value());
  EXPECT_EQ(again->before->frames_changed, 0);
  auto c = CompareWithGolden(path, *actual);
  ASSERT_TRUE(c.ok()) << c.error().message;
  const std::string table = DriftTable(*c, DefaultTolerances(), true);
  size_t lines = 0;
  for (char ch : table) lines += ch == '\n';
  EXPECT_EQ(lines, 1 + Quantities().size());
  EXPECT_NE(table.find("  pep "), std::string::npos) << table;
  EXPECT_EQ(table.find("FAIL"), std::string::npos) << table;
  Tolerances strict = DefaultTolerances();
  strict["pep"] = -1;  // nothing is within
  EXPECT_NE(DriftTable(*c, strict, true).find("FAIL"), std::string::npos);
  EXPECT_EQ(DriftTable(*c, strict, false).find("FAIL"), std::string::npos);
}

// CheckGolden, what `padface replay --compare / --update-golden` prints per
// clip: a missing golden fails naming it; --update-golden writes it (new),
// rewrites it (unchanged); a replay within tolerance passes; one whose P
// drifts past the tolerance fails naming the quantity, the frame and the
// column; a replay that outputs NaN fails.
TEST_F(RuntimePipeline, CheckGoldenReportsWrittenUnchangedPassAndFail) {
  const std::string replay =
      *ReadFile(test::SourceRoot() + "/recordings/golden/warped_astronaut.csv");
  RegressionClip clip;
  clip.name = "astronaut";
  clip.clip = "astronaut.mkv";
  clip.golden = (dir_ / "golden" / "astronaut.csv").string();
  clip.tol = DefaultTolerances();
  auto missing = CheckGolden(clip, replay, /*update=*/false);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find(clip.golden), std::string::npos) << missing.error().message;

  auto written = CheckGolden(clip, replay, /*update=*/true);
  ASSERT_TRUE(written.ok()) << written.error().message;
  EXPECT_TRUE(written->pass);
  EXPECT_NE(written->report.find("written:"), std::string::npos) << written->report;
  EXPECT_NE(written->report.find("(new)"), std::string::npos) << written->report;
  auto unchanged = CheckGolden(clip, replay, /*update=*/true);
  ASSERT_TRUE(unchanged.ok());
  EXPECT_NE(unchanged->report.find("rewritten: unchanged"), std::string::npos) << unchanged->report;

  auto same = CheckGolden(clip, replay, /*update=*/false);
  ASSERT_TRUE(same.ok()) << same.error().message;
  EXPECT_TRUE(same->pass);
  EXPECT_NE(same->report.find("PASS"), std::string::npos) << same->report;

  // P of every frame after the first moved by 0.9 (past the pad tolerance),
  // then P of frame 2 replaced by nan.
  auto table = CsvTable::Parse(replay, "replay");
  ASSERT_TRUE(table.ok());
  const size_t p_col = *table->Column("P");
  const auto with_p = [&](auto&& cell) {
    std::istringstream in(replay);
    std::string row, out;
    for (size_t line = 0; std::getline(in, row); ++line) {
      if (line > 1) {  // the header and frame 0 as they are
        std::vector<std::string> cells;
        std::istringstream r(row);
        for (std::string c; std::getline(r, c, ',');) cells.push_back(c);
        cells[p_col] = cell(line - 1, cells[p_col]);
        row.clear();
        for (size_t k = 0; k < cells.size(); ++k) row += (k ? "," : "") + cells[k];
      }
      out += row + "\n";
    }
    return out;
  };
  const std::string drifted = with_p([](size_t, const std::string& v) {
    std::ostringstream o;
    o.precision(6);
    o << std::fixed << std::stod(v) + 0.9;
    return o.str();
  });
  auto fail = CheckGolden(clip, drifted, /*update=*/false);
  ASSERT_TRUE(fail.ok()) << fail.error().message;
  EXPECT_FALSE(fail->pass);
  EXPECT_NE(fail->report.find("FAIL: pad: drift 0.9"), std::string::npos) << fail->report;
  EXPECT_NE(fail->report.find(" (P) exceeds tolerance 0.05"), std::string::npos) << fail->report;
  EXPECT_EQ(fail->report.find("PASS"), std::string::npos) << fail->report;

  const std::string with_nan = with_p([](size_t frame, const std::string& v) {
    return frame == 2 ? std::string("nan") : v;
  });
  auto nan = CheckGolden(clip, with_nan, /*update=*/false);
  if (nan.ok()) {
    EXPECT_FALSE(nan->pass) << nan->report;
  } else {
    EXPECT_NE(nan.error().message.find("nan"), std::string::npos) << nan.error().message;
  }
}

// The gtest front end of the regression suite: one test per manifest clip.
std::vector<std::string> ManifestNames() {
  std::vector<std::string> missing;
  auto m = LoadManifest(test::SourceRoot() + "/recordings/regression.json", test::DataRoot(),
                        &missing);
  std::vector<std::string> names;
  if (m)
    for (const RegressionClip& c : *m) names.push_back(c.name);
  return names;
}

class Regression : public ::testing::TestWithParam<std::string> {};

TEST_P(Regression, ReplayMatchesGolden) {
  std::vector<std::string> missing;
  auto m = LoadManifest(test::SourceRoot() + "/recordings/regression.json", test::DataRoot(),
                        &missing);
  ASSERT_TRUE(m.ok()) << m.error().message;
  const RegressionClip* clip = nullptr;
  for (const RegressionClip& c : *m)
    if (c.name == GetParam()) clip = &c;
  ASSERT_NE(clip, nullptr);
  if (std::find(missing.begin(), missing.end(), clip->name) != missing.end()) {
    if (test::DataRequired()) FAIL() << "required data missing: " << clip->clip;
    GTEST_SKIP() << clip->clip << " not found (set PADFACE_DATA)";
  }
  auto r = ReplayClip(clip->clip, PipelineOptions{}, DefaultPepFapTemplates(), DefaultPadPepModel());
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto text = GoldenText(r->csv, clip->clip);
  ASSERT_TRUE(text.ok()) << text.error().message;
  auto actual = CsvTable::Parse(*text, "replay of " + clip->clip);
  auto golden = CsvTable::Load(clip->golden);
  ASSERT_TRUE(actual.ok() && golden.ok());
  auto c = Compare(*golden, *actual);
  ASSERT_TRUE(c.ok()) << c.error().message;
  for (const std::string& f : Failures(*c, clip->tol)) ADD_FAILURE() << clip->name << ": " << f;
}

INSTANTIATE_TEST_SUITE_P(Manifest, Regression, ::testing::ValuesIn(ManifestNames()),
                         [](const auto& info) { return info.param; });

// Found by the regression fuzz target (fuzz/seeds/regression/
// frame_number_overflow.txt): a frame cell like 5e236 overflowed the int
// conversion of the reported frame (undefined behaviour); now the row stands in.
TEST(RegressionCompare, ACorruptFrameNumberReportsTheRow) {
  const std::string path = test::SourceRoot() + "/recordings/golden/warped_astronaut.csv";
  auto text = ReadFile(path);
  ASSERT_TRUE(text.ok());
  auto golden = CsvTable::Parse(*text, "golden.csv");
  ASSERT_TRUE(golden.ok());
  // Row 3: frame "5e236" and P off by 0.5.
  std::vector<std::string> lines;
  std::istringstream in(*text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 5u);
  const auto header = golden->header();
  const size_t p_col = std::find(header.begin(), header.end(), "P") - header.begin();
  std::vector<std::string> cells;
  std::istringstream row(lines[4]);
  for (std::string c; std::getline(row, c, ',');) cells.push_back(c);
  ASSERT_LT(p_col, cells.size());
  cells[0] = "5e236";
  cells[p_col] = std::to_string(std::stod(cells[p_col]) + 0.5);
  std::string changed;
  for (size_t i = 0; i < cells.size(); ++i) changed += (i ? "," : "") + cells[i];
  lines[4] = changed;
  std::string actual_text;
  for (const std::string& l : lines) actual_text += l + "\n";
  auto actual = CsvTable::Parse(actual_text, "actual.csv");
  ASSERT_TRUE(actual.ok());
  auto c = Compare(*golden, *actual);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->drift.at("pad").frame, 3);
  EXPECT_NEAR(c->drift.at("pad").max, 0.5, 1e-4);
  EXPECT_FALSE(Failures(*c, DefaultTolerances()).empty());
}

// `replay --manifest M --entry NAME --tol q=v`: the named clips in the
// manifest's order, the overrides over each clip's own tolerances, and a
// name the manifest lacks refused by name.
TEST(RegressionManifest, SelectClipsKeepsTheNamedOnesWithTheOverrides) {
  std::vector<RegressionClip> clips(3);
  for (int i = 0; i < 3; ++i) {
    clips[i].name = std::string(1, static_cast<char>('a' + i));
    clips[i].tol = DefaultTolerances();
    clips[i].tol["pep"] = 0.01 * (i + 1);
  }
  const Tolerances overrides = {{"pad", 0.5}};
  auto all = SelectClips(clips, {}, overrides, "m.json");
  ASSERT_TRUE(all.ok()) << all.error().message;
  ASSERT_EQ(all->size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ((*all)[i].tol.at("pad"), 0.5);
    EXPECT_DOUBLE_EQ((*all)[i].tol.at("pep"), 0.01 * (i + 1));  // not overridden: its own
  }
  auto some = SelectClips(clips, {"c", "a"}, {}, "m.json");
  ASSERT_TRUE(some.ok()) << some.error().message;
  ASSERT_EQ(some->size(), 2u);
  EXPECT_EQ((*some)[0].name, "a");  // the manifest's order
  EXPECT_EQ((*some)[1].name, "c");
  EXPECT_EQ((*some)[0].tol.at("pad"), DefaultTolerances().at("pad"));
  auto missing = SelectClips(clips, {"a", "zz"}, {}, "m.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("'zz'"), std::string::npos) << missing.error().message;
  EXPECT_NE(missing.error().message.find("m.json"), std::string::npos) << missing.error().message;
}

// What `padface replay` runs (runtime::PlanReplay): one clip writes
// ./<stem>.pad.csv unless it only compares; -o puts it in the folder; the
// manifest's clips come in its order with its goldens, a "data:" clip
// absent from the data root marked to skip, an unknown --entry a usage error.
TEST(RegressionManifest, PlanReplayOneClipOrTheManifest) {
  bool unknown = true;
  ReplayPlanRequest one;
  one.clip = "dir/take.mkv";
  one.overrides = {{"pad", 0.5}};
  auto plain = PlanReplay(one, &unknown);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  EXPECT_FALSE(unknown);
  ASSERT_EQ(plain->size(), 1u);
  EXPECT_EQ((*plain)[0].csv_out, "./take.pad.csv");
  EXPECT_EQ((*plain)[0].golden, "");
  EXPECT_EQ((*plain)[0].tol.at("pad"), 0.5);
  EXPECT_EQ((*plain)[0].tol.at("pep"), DefaultTolerances().at("pep"));
  one.compare = "g.csv";
  auto compare_only = PlanReplay(one, &unknown);
  ASSERT_TRUE(compare_only.ok());
  EXPECT_EQ((*compare_only)[0].csv_out, "") << "--compare alone writes no CSV";
  EXPECT_EQ((*compare_only)[0].golden, "g.csv");
  one.output_dir = "out";
  EXPECT_EQ((*PlanReplay(one, &unknown))[0].csv_out, "out/take.pad.csv");

  const fs::path dir = fs::path(::testing::TempDir()) / "padface_plan_replay";
  fs::create_directories(dir / "data");
  ASSERT_TRUE(WriteFileAtomic((dir / "data" / "here.mp4").string(), "x").ok());
  const std::string manifest = (dir / "m.json").string();
  ASSERT_TRUE(WriteFileAtomic(manifest, R"({"clips": [
      {"name": "a", "clip": "a.mkv", "golden": "golden/a.csv", "tolerances": {"pep": 0.07}},
      {"name": "gone", "clip": "data:absent.mp4", "golden": "golden/gone.csv"},
      {"name": "here", "clip": "data:here.mp4", "golden": "golden/here.csv"}]})").ok());
  ReplayPlanRequest m;
  m.manifest = manifest;
  m.data_root = (dir / "data").string();
  m.output_dir = "o";
  auto all = PlanReplay(m, &unknown);
  ASSERT_TRUE(all.ok()) << all.error().message;
  ASSERT_EQ(all->size(), 3u);
  EXPECT_EQ((*all)[0].name, "a");
  EXPECT_EQ((*all)[0].golden, (dir / "golden" / "a.csv").string());
  EXPECT_DOUBLE_EQ((*all)[0].tol.at("pep"), 0.07);
  EXPECT_EQ((*all)[0].csv_out, "o/a.pad.csv");
  EXPECT_FALSE((*all)[0].data_missing);
  EXPECT_TRUE((*all)[1].data_missing);
  EXPECT_FALSE((*all)[2].data_missing);
  m.entries = {"nope"};
  auto bad = PlanReplay(m, &unknown);
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(unknown);
  m.entries = {};
  m.manifest = (dir / "none.json").string();
  auto no_file = PlanReplay(m, &unknown);
  ASSERT_FALSE(no_file.ok());
  EXPECT_FALSE(unknown);
  EXPECT_NE(no_file.error().message.find("none.json"), std::string::npos) << no_file.error().message;
  fs::remove_all(dir);
}

// The category PEP offsets of the shipped model are used only while the
// PEPs are measured against the person's own neutral: with the stranger
// neutral the run is the run without offsets (PipelineOptions::
// category_pep_offsets false) frame for frame; a calibration window ending
// mid-clip (stranger -> calibrating -> given) switches them on from the
// first given frame, the filter's state kept (every estimate in range).
// Every frame of kClip through a pipeline made with `o`: the neutral mode
// and the PAD of each; `before` (may be empty) sees the pipeline and the
// frame before it is processed (e.g. to calibrate).
using ModesAndPads = std::vector<std::pair<tracking::NeutralMode, Pad>>;
ModesAndPads RunModesAndPads(const PipelineOptions& o,
                             const std::function<void(FramePipeline&, const Frame&)>& before = {}) {
  ModesAndPads out;
  auto source = OpenRecording(kClip);
  EXPECT_TRUE(source.ok());
  if (!source.ok()) return out;
  auto pipeline = FramePipeline::Create(o, DefaultPepFapTemplates(), DefaultPadPepModel(), false);
  EXPECT_TRUE(pipeline.ok());
  if (!pipeline.ok()) return out;
  while (true) {
    auto next = (*source)->Next();
    EXPECT_TRUE(next.ok());
    if (!next.ok() || !next->has_value()) break;
    const Frame& f = **next;
    if (before) before(*pipeline, f);
    auto p = pipeline->Process(f);
    EXPECT_TRUE(p.ok());
    if (!p.ok()) break;
    out.emplace_back(p->analysis.neutral_mode, p->estimate.pad);
  }
  return out;
}

// The two-pass neutral (the clip's own estimate) is used as a fixed neutral
// but is not the person's own: its rows say `estimated` (so `estimate`
// reading them back takes no offsets either) and the PAD is that of the
// same face given with the offsets off.
TEST_F(RuntimePipeline, TheTwoPassNeutralIsMarkedEstimatedAndTakesNoOffsets) {
  auto first = OpenRecording(kClip);
  ASSERT_TRUE(first.ok());
  auto neutral = ClipNeutral(**first, PipelineOptions{}, DefaultPepFapTemplates());
  ASSERT_TRUE(neutral.ok()) << neutral.error().message;
  ASSERT_TRUE(neutral->has_value());
  auto run = [&](bool estimated, bool offsets) {
    PipelineOptions o;
    o.neutral_face = **neutral;
    o.neutral_face_estimated = estimated;
    o.category_pep_offsets = offsets;
    return RunModesAndPads(o);
  };
  const auto estimated = run(true, true), given_off = run(false, false), given_on = run(false, true);
  ASSERT_EQ(estimated.size(), given_off.size());
  ASSERT_GT(estimated.size(), 40u);
  double differs_with_offsets = 0;
  for (size_t i = 0; i < estimated.size(); ++i) {
    EXPECT_EQ(estimated[i].first, tracking::NeutralMode::kEstimated) << i;
    EXPECT_EQ(given_off[i].first, tracking::NeutralMode::kGiven) << i;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(estimated[i].second[k], given_off[i].second[k]) << i;
    differs_with_offsets = std::max(differs_with_offsets, Distance(given_on[i].second, given_off[i].second));
  }
  EXPECT_GT(differs_with_offsets, 0.0);  // the offsets do act on a given neutral
  EXPECT_STREQ(tracking::NeutralModeName(tracking::NeutralMode::kEstimated), "estimated");
}

bool ShowsCalmAndExpression(capture::FrameSource& source) {
  auto pass = ClipCausalState(source, PipelineOptions{}, DefaultPepFapTemplates());
  EXPECT_TRUE(pass.ok()) << (pass.ok() ? "" : pass.error().message);
  return pass.ok() && ClipShowsCalmAndExpressiveFace(*pass);
}

// The two-pass read (analyze's default for video files, issue 13's
// fourteenth round) of a clip without calm face is the causal read, row for
// row: the bundled warped clip's every frame is an expression by the
// learned model's own reading, so there is no calm face to learn a neutral
// from. (The thirteenth round's clip posterior does change it.)
TEST_F(RuntimePipeline, TwoPassOfAClipWithoutCalmFaceIsTheCausalRead) {
  auto first = OpenRecording(kClip);
  ASSERT_TRUE(first.ok());
  EXPECT_FALSE(ShowsCalmAndExpression(**first));
  const auto one = AnalysisRows(kClip, TwoPass::kOff);
  ASSERT_GT(one.size(), 40u);
  EXPECT_EQ(AnalysisRows(kClip, TwoPass::kClipState), one);
  EXPECT_NE(AnalysisRows(kClip, TwoPass::kClipPosterior), one);
}

// Real data (CREMA-D actor 1001, no neutral given): the held HAP clip alone
// shows no calm face and the NEU clip alone no expression, so the two-pass
// read of each is the causal read; HAP joined before NEU (the calm face
// last) shows both, and the two-pass read measures the HAP frames, before
// any calm face, against the neutral of the calm frames that come after
// them: the first frame already reads `estimated`, the HAP part stays
// nearest HAP and the NEU part reads nearer NEU than the causal read,
// whose neutral took in the smile (docs/history/unseen-faces.md, fourteenth
// round: 0.21 against 0.78 from NEU's PAD).
TEST_F(RuntimePipeline, TwoPassMeasuresFramesBeforeTheCalmAgainstTheCalmFramesNeutral) {
  PADFACE_REQUIRE_DATA_PATH(hap, "videos/crema-d/1001_DFA_HAP_XX.flv");
  PADFACE_REQUIRE_DATA_PATH(neu, "videos/crema-d/1001_DFA_NEU_XX.flv");
  for (const std::string& clip : {hap, neu}) {
    auto alone = capture::OpenFrameSource(clip);
    ASSERT_TRUE(alone.ok());
    EXPECT_FALSE(ShowsCalmAndExpression(**alone)) << clip;
  }
  EXPECT_EQ(AnalysisRows(hap, TwoPass::kClipState), AnalysisRows(hap, TwoPass::kOff));

  auto pass1 = Joined(hap, neu);
  ASSERT_TRUE(pass1);
  auto pass = ClipCausalState(*pass1, PipelineOptions{}, DefaultPepFapTemplates());
  ASSERT_TRUE(pass.ok()) << pass.error().message;
  ASSERT_TRUE(ClipShowsCalmAndExpressiveFace(*pass));
  ASSERT_TRUE(pass->calm_neutral.has_value());
  EXPECT_GT(pass->calm_n_eff, 2.0);
  // `analyze` runs the causal read first and reads again only a clip that
  // qualifies (AnalyzeInput): a finished causal read's analyzer holds the
  // same first pass as ClipCausalState's, to the bit.
  {
    auto pipeline = FramePipeline::Create(PipelineOptions{}, DefaultPepFapTemplates(),
                                          DefaultPadPepModel(), false);
    ASSERT_TRUE(pipeline.ok());
    auto source = Joined(hap, neu);
    ASSERT_TRUE(source);
    while (true) {
      auto next = source->Next();
      ASSERT_TRUE(next.ok());
      if (!next->has_value()) break;
      ASSERT_TRUE(pipeline->Process(**next).ok());
    }
    const ClipFirstPass from_read = ClipStateOf(pipeline->analyzer());
    EXPECT_EQ(from_read.state.own_energies, pass->state.own_energies);
    EXPECT_EQ(from_read.state.samples, pass->state.samples);
    EXPECT_EQ(from_read.calm_n_eff, pass->calm_n_eff);
    ASSERT_TRUE(from_read.calm_neutral.has_value());
    for (int i = 0; i < 68; ++i) {
      EXPECT_EQ(from_read.calm_neutral->landmarks_hf[i].x, pass->calm_neutral->landmarks_hf[i].x);
      EXPECT_EQ(from_read.calm_neutral->landmarks_hf[i].y, pass->calm_neutral->landmarks_hf[i].y);
    }
  }
  const int hap_frames = pass1->first_frames();
  ASSERT_GT(hap_frames, 40);

  // The clip read as OpenAnalysisInput reads it: against the calm neutral
  // (two_pass), or causally. Mean PAD of each part over its measured frames.
  auto read = [&](bool two_pass, Pad* hap_mean, Pad* neu_mean, tracking::NeutralMode* first_mode) {
    PipelineOptions o;
    if (two_pass) {
      o.neutral_face = pass->calm_neutral;
      o.neutral_face_estimated = true;
    }
    auto pipeline = FramePipeline::Create(o, DefaultPepFapTemplates(), DefaultPadPepModel(), false);
    ASSERT_TRUE(pipeline.ok());
    auto source = Joined(hap, neu);
    ASSERT_TRUE(source);
    Pad sum[2] = {};
    int n[2] = {0, 0};
    bool first = true;
    while (true) {
      auto next = source->Next();
      ASSERT_TRUE(next.ok());
      if (!next->has_value()) break;
      auto p = pipeline->Process(**next);
      ASSERT_TRUE(p.ok());
      if (first) *first_mode = p->analysis.neutral_mode;
      first = false;
      if (!p->ok) continue;
      const int part = (*next)->index < hap_frames ? 0 : 1;
      for (int k = 0; k < 3; ++k) sum[part][k] += p->estimate.pad[k];
      ++n[part];
    }
    ASSERT_GT(n[0], 40);
    ASSERT_GT(n[1], 40);
    for (int k = 0; k < 3; ++k) {
      (*hap_mean)[k] = sum[0][k] / n[0];
      (*neu_mean)[k] = sum[1][k] / n[1];
    }
  };
  Pad hap2{}, neu2{}, hap1{}, neu1{};
  tracking::NeutralMode mode2{}, mode1{};
  read(true, &hap2, &neu2, &mode2);
  read(false, &hap1, &neu1, &mode1);
  EXPECT_EQ(mode2, tracking::NeutralMode::kEstimated);
  EXPECT_EQ(mode1, tracking::NeutralMode::kStranger);
  // Table 6's categories (the JAFFE vocabulary, DESIGN.md section 3).
  EXPECT_EQ(NearestWords(hap2, Vocabulary::kJaffe)[0].word.name, "HAP");
  const Pad neutral = FindWord("jaffe:neu")->pad;
  EXPECT_LT(Distance(neu2, neutral), Distance(neu1, neutral));
}

TEST_F(RuntimePipeline, CategoryPepOffsetsOnlyAgainstTheOwnNeutral) {
  bool shipped_has_offsets = false;
  for (const auto& c : DefaultPadPepModel().category_prior)
    for (double v : c.pep_offset) shipped_has_offsets = shipped_has_offsets || v != 0.0;
  ASSERT_TRUE(shipped_has_offsets);
  constexpr int kCalibrationEnd = 20;
  auto run = [&](bool offsets, bool calibrate) {
    PipelineOptions o;
    o.category_pep_offsets = offsets;
    if (!calibrate) return RunModesAndPads(o);
    return RunModesAndPads(o, [&](FramePipeline& pipeline, const Frame& f) {
      if (f.index == 5) pipeline.analyzer().neutral().BeginCalibration(f.timestamp_s);
      if (f.index == kCalibrationEnd) {
        EXPECT_TRUE(pipeline.analyzer().neutral().EndCalibration(f.timestamp_s).ok());
      }
    });
  };
  const auto stranger = run(true, false), stranger_off = run(false, false);
  ASSERT_EQ(stranger.size(), stranger_off.size());
  ASSERT_GT(stranger.size(), 40u);
  for (size_t i = 0; i < stranger.size(); ++i) {
    EXPECT_EQ(stranger[i].first, tracking::NeutralMode::kStranger);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(stranger[i].second[k], stranger_off[i].second[k]) << i;
  }
  const auto calibrated = run(true, true), calibrated_off = run(false, true);
  ASSERT_EQ(calibrated.size(), calibrated_off.size());
  double before = 0, after = 0, step = 0, step_off = 0;
  int given = 0;
  for (size_t i = 0; i < calibrated.size(); ++i) {
    EXPECT_TRUE(calibrated[i].second.InUnitBox()) << i;
    if (i > 0) {
      step = std::max(step, Distance(calibrated[i].second, calibrated[i - 1].second));
      step_off = std::max(step_off, Distance(calibrated_off[i].second, calibrated_off[i - 1].second));
    }
    const double d = Distance(calibrated[i].second, calibrated_off[i].second);
    if (calibrated[i].first == tracking::NeutralMode::kGiven) {
      ++given;
      after = std::max(after, d);
    } else {
      before = std::max(before, d);
    }
  }
  std::printf("[figures] warped astronaut, calibrated at frame %d: %d frames against the own "
              "neutral; max |PAD offsets - without| before %.2g, after %.3f; largest frame "
              "step %.3f with offsets, %.3f without\n",
              kCalibrationEnd, given, before, after, step, step_off);
  EXPECT_EQ(before, 0.0);  // the stranger and calibrating frames: no offsets
  EXPECT_GT(given, 20);
  EXPECT_GT(after, 1e-3);  // the given frames: the offsets
}


// `calibrate` in-process: the avatar recording's first second is its face at
// rest, which becomes a neutral of calm samples; the time limit and a stop
// are kept to.
TEST(CalibrateNeutral, TheRecordingsRestingSecondIsANeutralAndTheLimitsHold) {
  const std::string clip = test::SourceRoot() + "/recordings/avatar_pad_track.mp4";
  auto source = capture::OpenFrameSource(clip);
  ASSERT_TRUE(source.ok()) << source.error().message;
  const double fps = (*source)->info().fps;
  auto run = CalibrateNeutral(**source, 1.0);
  ASSERT_TRUE(run.ok()) << run.error().message;
  ASSERT_TRUE(run->neutral.has_value());
  // Frames from 0 to 1.0 s inclusive.
  EXPECT_NEAR(run->frames, std::floor(1.0 * fps) + 1, 1);
  EXPECT_EQ(run->used, run->frames);
  EXPECT_GT(run->samples, 0);
  EXPECT_GT(run->calm_seconds, 0.0);
  EXPECT_LE(run->calm_seconds, 1.0 + 1e-9);

  auto again = capture::OpenFrameSource(clip);
  ASSERT_TRUE(again.ok());
  int asked = 0;
  auto stopped = CalibrateNeutral(**again, 0.0, [&] { return ++asked > 3; });
  ASSERT_TRUE(stopped.ok()) << stopped.error().message;
  EXPECT_EQ(stopped->frames, 3);
}

}  // namespace
}  // namespace padface::runtime
