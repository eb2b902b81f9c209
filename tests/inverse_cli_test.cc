// Tests of the PEP-row reader and of `padface estimate` (run as a process).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <limits>
#include <map>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "padface/core/model_files.h"
#include "padface/inverse/pep_rows.h"
#include "padface/synth/forward.h"
#include "inverse_synthetic.h"
#include "test_support.h"

namespace padface {
using synth::PadToPeps;
using inverse::ParsePepRows;
using inverse::PepRow;
using inverse::PepRows;
namespace {

Expected<PepRows> Parse(const std::string& text, bool allow_extra_columns = false) {
  auto t = CsvTable::Parse(text, "in.csv");
  if (!t) return t.error();
  return ParsePepRows(*t, allow_extra_columns);
}

TEST(InversePepRows, ReadsValuesConfidencesAndMissingPeps) {
  auto r = Parse(
      "frame,timestamp,tracking_ok,1.1L,conf_1.1L,3.2,P,note\n"
      "7,0.25,1,0.5,0.8,-0.25,0.1,x\n"
      "8,0.30,0,,0.5,1,0.2,y\n",
      /*allow_extra_columns=*/true);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->rows.size(), 2u);
  EXPECT_TRUE(r->has_frame && r->has_timestamp);
  ASSERT_EQ(r->pep_columns.size(), 2u);  // P and note are not PEPs
  const PepRow& a = r->rows[0];
  EXPECT_EQ(a.line, 2u);
  EXPECT_EQ(*a.frame, 7);
  EXPECT_DOUBLE_EQ(*a.timestamp_s, 0.25);
  EXPECT_TRUE(a.tracking_ok);
  EXPECT_DOUBLE_EQ(a.observation.value[PepId::k1_1L], 0.5);
  EXPECT_DOUBLE_EQ(a.observation.confidence[PepId::k1_1L], 0.8);
  EXPECT_DOUBLE_EQ(a.observation.value[PepId::k3_2], -0.25);
  EXPECT_DOUBLE_EQ(a.observation.confidence[PepId::k3_2], 1.0);  // no conf column
  EXPECT_DOUBLE_EQ(a.observation.confidence[PepId::k4_2], 0.0);  // no column: missing
  const PepRow& b = r->rows[1];
  EXPECT_FALSE(b.tracking_ok);
  EXPECT_DOUBLE_EQ(b.observation.confidence[PepId::k1_1L], 0.0);  // empty cell: missing
  EXPECT_DOUBLE_EQ(b.observation.value[PepId::k3_2], 1.0);
}

TEST(InversePepRows, BadInputNamesLineAndColumn) {
  struct Case {
    const char* text;
    const char* expect;  // substring of the message
  };
  const Case cases[] = {
      {"1.1L,3.2\n0.1,0.2\n0.1,abc\n", "in.csv:3: column '3.2': PEP value must be a number"},
      {"1.1L\n1.5\n", "in.csv:2: column '1.1L': PEP value must be in [-1, 1]"},
      {"1.1L,conf_1.1L\n0.5,1.2\n", "in.csv:2: column 'conf_1.1L': confidence must be in [0, 1]"},
      {"1.1L,conf_1.1L\n0.5,\n", "in.csv:2: column 'conf_1.1L': confidence must be a number"},
      {"1.1L,conf_3.2\n0.5,1\n", "column 'conf_3.2': confidence of a PEP without a value column"},
      {"1.1L,conf_9.9\n0.5,1\n", "column 'conf_9.9': no PEP code '9.9'"},
      {"1.1L,1.1l\n0.5,0.5\n", "column '1.1l': duplicate PEP 1.1L"},
      {"P,A,D\n0.1,0.2,0.3\n", "no PEP column"},
      {"tracking_ok,1.1L\nyes,0.5\n", "in.csv:2: column 'tracking_ok': tracking_ok must be 1 or 0"},
      {"frame,1.1L\n1.5,0.5\n", "in.csv:2: column 'frame': frame must be an integer"},
      {"timestamp,1.1L\nnan,0.5\n", "in.csv:2: column 'timestamp': timestamp must be a number"},
      {"1.1L,3.2\n0.1\n", "in.csv:2: expected 2 fields"},
      // Outside the per-frame schema: refused, with the nearest known name.
      {"1.1L,note\n0.1,x\n", "in.csv: header: column 2 'note' is not a per-frame column"},
      {"timestmp,1.1L\n0,0.1\n",
       "column 1 'timestmp' is not a per-frame column (did you mean 'timestamp'?)"},
      {"1.1L,1.1L_conf\n0.1,0.5\n", "(did you mean 'conf_1.1L'?)"},
      {"1.1L,P,P\n0.1,0,0\n", "column 3 'P': appears twice"},
  };
  for (const Case& c : cases) {
    auto r = Parse(c.text);
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_NE(r.error().message.find(c.expect), std::string::npos)
        << "input:\n"
        << c.text << "message: " << r.error().message;
  }
}

// ------------------------------------------------------------------ the command

class EstimateCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("padface_inverse_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    // A seeded synthetic model (so the test does not depend on the shipped
    // one, which is retrained from data), written for --pad-pep.
    std::mt19937_64 rng(17);
    model_ = test::RandomModel(rng, 0.3, 0.05, 0.05);
    Write("model.json", ToJson(model_));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  void Write(const std::string& name, const std::string& text) const {
    ASSERT_TRUE(WriteFileAtomic(Path(name), text).ok());
  }
  // Runs padface with `args`; returns the exit code, stderr+stdout in *out.
  int Run(const std::string& args, std::string* out) const {
    return test::RunCommand(std::string(PADFACE_BIN) + " " + args, out);
  }

  // A clip of PEPs from the synthetic model at known PADs, every 3rd row with
  // PEP 2.1L missing.
  std::string Clip(const std::vector<Pad>& pads) const {
    std::string text = "frame,timestamp";
    for (const PepInfo& info : PepTable()) text += "," + std::string(info.code);
    text += "\n";
    for (size_t f = 0; f < pads.size(); ++f) {
      const Peps peps = PadToPeps(model_, pads[f]);
      text += std::to_string(f) + "," + std::to_string(f / 30.0);
      for (const PepInfo& info : PepTable()) {
        const bool missing = f % 3 == 0 && info.id == PepId::k2_1L;
        text += "," + (missing ? std::string() : std::to_string(peps[info.id]));
      }
      text += "\n";
    }
    return text;
  }

  std::filesystem::path dir_;
  PadPepModel model_;
};

TEST_F(EstimateCommand, WritesOnePadRowPerPepRow) {
  const Pad happy{0.55, 0.24, 0.28}, sad{-0.4, -0.2, -0.3};
  std::vector<Pad> pads(10, happy);
  pads.insert(pads.end(), 10, sad);
  Write("in.csv", Clip(pads));
  for (const char* mode : {"", " --temporal"}) {
    std::string out;
    ASSERT_EQ(Run("estimate --peps " + Path("in.csv") + " -o " + Path("out.csv") + " --pad-pep " +
                      Path("model.json") + mode,
                  &out),
              0)
        << out;
    auto t = CsvTable::Load(Path("out.csv"));
    ASSERT_TRUE(t.ok()) << t.error().message;
    ASSERT_EQ(t->rows(), pads.size());
    for (const char* col :
         {"frame", "timestamp", "tracking_ok", "P", "A", "D", "sigma_P", "sigma_A", "sigma_D",
          "residual", "observed_peps", "outlier_peps", "nearest_word"}) {
      ASSERT_TRUE(t->Column(col).has_value()) << col;
    }
    const size_t p = *t->Column("P"), sp = *t->Column("sigma_P"), obs = *t->Column("observed_peps");
    for (size_t r = 0; r < t->rows(); ++r) {
      const double truth = pads[r].p;
      const double est = std::stod(t->At(r, p)), sigma = std::stod(t->At(r, sp));
      EXPECT_GT(sigma, 0.0);
      // Noise-free PEPs of the model: within 3 sigma (the prior
      // pulls a little). With --temporal the track lags a switch of
      // expression by a few frames: check the settled ones only.
      if (std::string(mode).empty() || r % 10 >= 6) {
        EXPECT_NEAR(est, truth, 3 * sigma) << "row " << r << mode;
      }
      EXPECT_EQ(t->At(r, obs), r % 3 == 0 ? "17" : "18");
    }
  }
}

// --mixture-evidence on estimate (as on analyze / replay / db evaluate):
// with the shipped model's category prior it reaches the estimator (the
// rows' sigmas move with the evidences' weights); without the category
// prior it is refused by name before anything is written.
TEST_F(EstimateCommand, MixtureEvidenceReachesTheEstimateOrIsRefused) {
  std::vector<Pad> pads(6, Pad{0.55, 0.24, 0.28});
  pads.insert(pads.end(), 6, Pad{-0.4, 0.2, 0.1});
  Write("in.csv", Clip(pads));
  std::string out;
  ASSERT_EQ(Run("estimate --peps " + Path("in.csv") + " -o " + Path("map.csv"), &out), 0) << out;
  ASSERT_EQ(Run("estimate --peps " + Path("in.csv") + " -o " + Path("evidence.csv") + " --mixture-evidence",
                &out), 0) << out;
  auto a = CsvTable::Load(Path("map.csv")), b = CsvTable::Load(Path("evidence.csv"));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->rows(), pads.size());
  ASSERT_EQ(b->rows(), pads.size());
  int moved = 0;
  for (size_t r = 0; r < a->rows(); ++r)
    for (const char* c : {"P", "A", "D", "sigma_P", "sigma_A", "sigma_D"})
      moved += std::abs(std::stod(a->At(r, *a->Column(c))) - std::stod(b->At(r, *b->Column(c)))) > 1e-6;
  EXPECT_GT(moved, 0) << "--mixture-evidence changed nothing: it did not reach the estimator";
  EXPECT_EQ(Run("estimate --peps " + Path("in.csv") + " -o " + Path("refused.csv") +
                    " --mixture-evidence --prior neutral", &out), 2);
  EXPECT_NE(out.find("--mixture-evidence needs --prior categories"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(Path("refused.csv")));
}

TEST_F(EstimateCommand, BadInputFailsNamingLineAndColumnAndWritesNothing) {
  Write("bad.csv", "frame,1.1L,3.2\n0,0.1,0.2\n1,0.1,zzz\n");
  Write("out.csv", "previous contents\n");
  std::string out;
  EXPECT_EQ(Run("estimate --peps " + Path("bad.csv") + " -o " + Path("out.csv"), &out), 1);
  EXPECT_NE(out.find("bad.csv:3: column '3.2'"), std::string::npos) << out;
  EXPECT_EQ(*ReadFile(Path("out.csv")), "previous contents\n");

  // Time going backwards in a clip: only an error with --temporal.
  Write("back.csv", "timestamp,1.1L\n0.0,0.1\n0.1,0.2\n0.05,0.2\n");
  EXPECT_EQ(Run("estimate --temporal --peps " + Path("back.csv") + " -o " + Path("out.csv"), &out),
            1);
  EXPECT_NE(out.find("back.csv:4: timestamp 0.05 s is not after"), std::string::npos) << out;
  EXPECT_EQ(*ReadFile(Path("out.csv")), "previous contents\n");
  EXPECT_EQ(Run("estimate --peps " + Path("back.csv") + " -o " + Path("out.csv"), &out), 0) << out;

  EXPECT_EQ(Run("estimate --peps " + Path("missing.csv"), &out), 1);
  EXPECT_NE(out.find("missing.csv"), std::string::npos) << out;
  EXPECT_EQ(Run("estimate", &out), 2);  // --peps is required
  EXPECT_EQ(Run("estimate --peps " + Path("bad.csv") + " --vocabulary klingon", &out), 2);
  Write("model.json", "{\"oops\": 1}");
  EXPECT_EQ(Run("estimate --peps " + Path("back.csv") + " --pad-pep " + Path("model.json"), &out),
            1);
  EXPECT_NE(out.find("model.json"), std::string::npos) << out;
}

// The category PEP offsets of `db evaluate` belong to the category prior:
// asked for with another prior, a usage error naming both (before any file
// is read).
TEST_F(EstimateCommand, DbEvaluateRefusesCategoryPepOffsetsWithoutTheCategoryPrior) {
  std::string out;
  EXPECT_EQ(Run("db evaluate " + Path("missing.csv") + " --category-pep-offsets", &out), 2);
  EXPECT_NE(out.find("--category-pep-offsets needs --prior categories"), std::string::npos) << out;
  EXPECT_EQ(Run("db evaluate " + Path("missing.csv") + " --prior categories --category-pep-offsets",
                &out), 1);  // accepted; then the missing database
  EXPECT_NE(out.find("missing.csv"), std::string::npos) << out;
}

// `db evaluate --estimates`: one row per image in database order, its
// labels, the held-out estimate and its nearest category; the rows agree
// with the report's accuracy. (A synthetic database: 4 subjects x 7
// categories x 2 images, PADs near the Table 6 categories, PEPs from the
// synthetic model plus noise.)
TEST_F(EstimateCommand, DbEvaluateWritesEveryHeldOutEstimate) {
  const std::pair<const char*, Pad> cats[] = {
      {"AN", {-0.59, 0.08, 0.47}}, {"DI", {-0.59, -0.01, 0.40}}, {"FE", {-0.08, 0.18, -0.39}},
      {"HA", {0.63, 0.40, 0.29}},  {"NE", {0.03, -0.04, -0.07}}, {"SA", {-0.28, -0.12, -0.37}},
      {"SU", {0.41, 0.55, 0.19}}};
  std::mt19937_64 rng(23);
  std::normal_distribution<double> jitter(0.0, 0.03), noise(0.0, 0.03);
  std::string text = "image,subject,expression,P,A,D";
  for (const PepInfo& info : PepTable()) text += "," + std::string(info.code);
  text += "\n";
  std::vector<std::string> names, labels;
  for (const char* subject : {"S1", "S2", "S3", "S4"}) {
    for (const auto& [label, pad] : cats) {
      for (int i = 0; i < 2; ++i) {
        const Pad p{std::clamp(pad.p + jitter(rng), -1.0, 1.0), std::clamp(pad.a + jitter(rng), -1.0, 1.0),
                    std::clamp(pad.d + jitter(rng), -1.0, 1.0)};
        const Peps peps = PadToPeps(model_, p);
        const std::string name = std::string(subject) + "." + label + std::to_string(i) + ".png";
        names.push_back(name);
        labels.push_back(label);
        text += name + "," + subject + "," + label + "," + std::to_string(p.p) + "," +
                std::to_string(p.a) + "," + std::to_string(p.d);
        for (const PepInfo& info : PepTable())
          text += "," + std::to_string(std::clamp(peps[info.id] + noise(rng), -1.0, 1.0));
        text += "\n";
      }
    }
  }
  Write("db.csv", text);
  std::string out;
  ASSERT_EQ(Run("db evaluate " + Path("db.csv") + " --prior categories --estimates " +
                    Path("est.csv"), &out), 0) << out;
  const size_t at = out.find("nearest-category accuracy over the 7 expressions: ");
  ASSERT_NE(at, std::string::npos) << out;
  const double reported = std::stod(out.substr(at + 50));
  auto t = CsvTable::Load(Path("est.csv"));
  ASSERT_TRUE(t.ok()) << t.error().message;
  ASSERT_EQ(t->rows(), names.size());
  for (const char* c : {"image", "subject", "expression", "label_P", "label_A", "label_D", "P", "A", "D",
                        "sigma_P", "sigma_A", "sigma_D", "nearest"}) {
    ASSERT_TRUE(t->Column(c)) << c;
  }
  const std::map<std::string, std::string> canonical = {{"AN", "ANG"}, {"DI", "DIS"}, {"FE", "FEAR"},
                                                        {"HA", "HAP"}, {"NE", "NEU"}, {"SA", "SAD"},
                                                        {"SU", "SUR"}};
  int right = 0;
  double error = 0.0;
  for (size_t r = 0; r < t->rows(); ++r) {
    EXPECT_EQ(t->At(r, *t->Column("image")), names[r]);
    EXPECT_EQ(t->At(r, *t->Column("expression")), labels[r]);
    for (const char* k : {"P", "A", "D"}) {
      const double v = std::stod(t->At(r, *t->Column(k)));
      const double l = std::stod(t->At(r, *t->Column(std::string("label_") + k)));
      const double sd = std::stod(t->At(r, *t->Column(std::string("sigma_") + k)));
      EXPECT_TRUE(v >= -1.0 && v <= 1.0) << v;
      EXPECT_GT(sd, 0.0);
      error += std::abs(v - l);
    }
    right += t->At(r, *t->Column("nearest")) == canonical.at(labels[r]);
  }
  EXPECT_NEAR(100.0 * right / t->rows(), reported, 0.051);  // the report's one decimal
  EXPECT_GT(right, 40);  // of 56: the synthetic PEPs say which category
  EXPECT_LT(error / (3.0 * t->rows()), 0.15);
  // Under the category prior each row names its winning component and every
  // component's joint-MAP score and evidence (eighteenth round): the winner
  // is the lowest score, or with --mixture-evidence the lowest evidence.
  // Each run's winner is its own decision's lowest; and the option reaches
  // the estimator: on these clear synthetic expressions both decisions pick
  // the same winners, but the evidence weighs the components differently,
  // so the reported sigmas must move on some row (a flag lost on its way
  // would leave the two files identical).
  auto winners = [&](const std::string& csv, bool evidence) {
    std::vector<std::string> w;
    auto e = CsvTable::Load(Path(csv));
    EXPECT_TRUE(e.ok()) << e.error().message;
    if (!e.ok() || !e->Column("winner") || !e->Column("residual_rms")) {
      ADD_FAILURE() << csv << ": no winner / residual_rms column";
      return w;
    }
    for (size_t r = 0; r < e->rows(); ++r) {
      std::string lowest;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& [code, name] : canonical) {
        auto c = e->Column((evidence ? "evidence_" : "score_") + code);
        if (!c) {
          ADD_FAILURE() << csv << ": no column for " << code;
          return w;
        }
        const double v = std::stod(e->At(r, *c));
        if (v < best) best = v, lowest = code;
      }
      w.push_back(e->At(r, *e->Column("winner")));
      EXPECT_EQ(w.back(), lowest) << csv << " row " << r;
    }
    return w;
  };
  ASSERT_EQ(Run("db evaluate " + Path("db.csv") + " --prior categories --mixture-evidence --estimates " +
                    Path("est_evidence.csv"), &out), 0) << out;
  EXPECT_EQ(winners("est.csv", false).size(), names.size());
  EXPECT_EQ(winners("est_evidence.csv", true).size(), names.size());
  auto sigmas = [&](const std::string& csv) {
    std::vector<double> v;
    auto e = CsvTable::Load(Path(csv));
    if (!e.ok()) return v;
    for (size_t r = 0; r < e->rows(); ++r)
      for (const char* k : {"sigma_P", "sigma_A", "sigma_D"}) v.push_back(std::stod(e->At(r, *e->Column(k))));
    return v;
  };
  const std::vector<double> map_sd = sigmas("est.csv"), evidence_sd = sigmas("est_evidence.csv");
  ASSERT_EQ(map_sd.size(), evidence_sd.size());
  int moved = 0;
  for (size_t i = 0; i < map_sd.size(); ++i) moved += std::abs(map_sd[i] - evidence_sd[i]) > 1e-6;
  EXPECT_GT(moved, 0) << "--mixture-evidence changed no sigma: the option did not reach the estimator";
  // Without the category prior the decision does not apply: refused by name.
  EXPECT_EQ(Run("db evaluate " + Path("db.csv") + " --mixture-evidence", &out), 2);
  EXPECT_NE(out.find("--mixture-evidence needs --prior categories"), std::string::npos) << out;
  // Nor in the joint read (one category per hypothesis): refused by name.
  EXPECT_EQ(Run("db evaluate " + Path("db.csv") + " --prior categories --mixture-evidence --joint " +
                    Path("hyp"), &out), 2);
  EXPECT_NE(out.find("--mixture-evidence and --joint exclude each other"), std::string::npos) << out;
  // An unwritable path: named, exit 1.
  EXPECT_EQ(Run("db evaluate " + Path("db.csv") + " --estimates " + Path("no/such/dir/est.csv"), &out), 1);
  EXPECT_NE(out.find("--estimates"), std::string::npos) << out;
}

TEST_F(EstimateCommand, EstimateRefusesCategoryPepOffsetsWithoutTheCategoryPriorBeforeReading) {
  std::string out;
  // The usage errors come before the missing input is noticed (exit 2, not 1).
  EXPECT_EQ(Run("estimate --prior neutral --peps " + Path("missing.csv") +
                    " --category-pep-offsets", &out), 2);
  EXPECT_NE(out.find("--category-pep-offsets needs --prior categories"), std::string::npos) << out;
  // Without --prior: the shipped model's category prior, so accepted; a
  // model without one refuses the offsets, naming it.
  EXPECT_EQ(Run("estimate --peps " + Path("missing.csv") + " --category-pep-offsets", &out), 1);
  EXPECT_NE(out.find("missing.csv"), std::string::npos) << out;
  Write("rows.csv", "1.1L,3.2\n0.1,0.2\n");
  EXPECT_EQ(Run("estimate --peps " + Path("rows.csv") + " --pad-pep " + Path("model.json") +
                    " --category-pep-offsets", &out), 2);
  EXPECT_NE(out.find("needs a model with a category prior"), std::string::npos) << out;
  EXPECT_NE(out.find("model.json has none"), std::string::npos) << out;
  EXPECT_EQ(Run("estimate --prior categories --peps " + Path("missing.csv") +
                    " --category-pep-offsets --no-category-pep-offsets", &out), 2);
  EXPECT_NE(out.find("exclude each other"), std::string::npos) << out;
  EXPECT_EQ(Run("estimate --prior categories --peps " + Path("missing.csv") +
                    " --category-pep-offsets", &out), 1);  // accepted; then the missing file
  EXPECT_NE(out.find("missing.csv"), std::string::npos) << out;
}

TEST_F(EstimateCommand, LostTrackingRowsGetThePrior) {
  Write("lost.csv", "tracking_ok,1.1L,3.2\n1,0.6,0.5\n0,0.6,0.5\n");
  std::string out;
  ASSERT_EQ(Run("estimate --prior neutral --peps " + Path("lost.csv") + " -o " + Path("out.csv"), &out), 0) << out;
  auto t = CsvTable::Load(Path("out.csv"));
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->At(1, *t->Column("tracking_ok")), "0");
  EXPECT_EQ(t->At(1, *t->Column("observed_peps")), "0");
  EXPECT_NEAR(std::stod(t->At(1, *t->Column("sigma_P"))), 0.6, 1e-6);
  EXPECT_EQ(t->At(1, *t->Column("residual")), "");
}

// The default prior of `estimate` is the one analyze, replay and live use:
// the model's category prior (the shipped model has one), and the weak prior
// toward neutral for a model without (the synthetic one of this fixture).
TEST_F(EstimateCommand, DefaultPriorIsTheModelsCategoryPriorElseNeutral) {
  Write("rows.csv", "1.1L,1.1R,3.2,3.3\n0.3,0.3,0.5,0.4\n-0.4,-0.4,-0.3,0.1\n");
  std::string out;
  const auto run = [&](const std::string& flags) {
    EXPECT_EQ(Run("estimate --peps " + Path("rows.csv") + " -o " + Path("out.csv") + flags, &out), 0)
        << out;
    return *ReadFile(Path("out.csv"));
  };
  const std::string shipped = run(""), categories = run(" --prior categories"),
                    neutral = run(" --prior neutral");
  EXPECT_EQ(shipped, categories);
  EXPECT_NE(shipped, neutral);
  const std::string own = " --pad-pep " + Path("model.json");
  EXPECT_EQ(run(own), run(own + " --prior neutral"));
  EXPECT_EQ(Run("estimate --peps " + Path("rows.csv") + own + " --prior categories", &out), 1)
      << "the synthetic model has no category prior";
}

// The category PEP offsets of `estimate` (shipped in models/pad_pep.json
// since issue 13's ninth round) follow the rows' neutral_mode: a row
// measured against the person's own neutral ("given") uses them, a
// stranger's row and a file without the column do not, unless forced;
// --category-pep-offsets and --no-category-pep-offsets exclude each other.
TEST_F(EstimateCommand, CategoryPepOffsetsFollowTheRowsNeutralMode) {
  // Disgust-like PEPs: brows lowered, the upper lip raised, the corners down.
  std::string header = "neutral_mode";
  std::string row;
  const char* codes[] = {"1.1L", "1.1R", "1.2L", "1.2R", "1.3L", "1.3R", "2.1L", "2.1R", "2.2L",
                         "2.2R", "2.3L", "2.3R", "3.1", "3.2", "3.3", "3.4", "4.1", "4.2"};
  const double v[] = {-0.4, -0.4, 0.3, 0.3, -0.2, -0.2, 0.1, 0.1, 0.0,
                      0.0,  -0.1, -0.1, -0.3, 0.4, 0.2, 0.1, 0.0, 0.0};
  for (int i = 0; i < 18; ++i) {
    header += std::string(",") + codes[i];
    row += "," + std::to_string(v[i]);
  }
  Write("modes.csv", header + "\nstranger" + row + "\ngiven" + row + "\ncalibrating" + row +
                         "\nstranger" + row + "\n");
  Write("plain.csv", header.substr(header.find(',') + 1) + "\n" + row.substr(1) + "\n");
  auto pads = [&](const std::string& in, const std::string& flags) {
    std::string out;
    EXPECT_EQ(Run("estimate --prior categories --peps " + Path(in) + " -o " + Path("out.csv") +
                      flags, &out), 0) << out;
    std::vector<std::string> r;
    auto t = CsvTable::Load(Path("out.csv"));
    EXPECT_TRUE(t.ok());
    if (!t.ok()) return r;
    for (size_t i = 0; i < t->rows(); ++i) {
      r.push_back(t->At(i, *t->Column("P")) + "," + t->At(i, *t->Column("A")) + "," +
                  t->At(i, *t->Column("D")));
    }
    return r;
  };
  const auto modes = pads("modes.csv", "");
  const auto plain = pads("plain.csv", "");
  const auto forced = pads("plain.csv", " --category-pep-offsets");
  const auto never = pads("modes.csv", " --no-category-pep-offsets");
  ASSERT_EQ(modes.size(), 4u);
  ASSERT_EQ(plain.size(), 1u);
  ASSERT_EQ(forced.size(), 1u);
  ASSERT_EQ(never.size(), 4u);
  EXPECT_EQ(modes[0], plain[0]);   // stranger: no offsets
  EXPECT_EQ(modes[1], forced[0]);  // given: the offsets
  EXPECT_NE(modes[1], modes[0]);   // ... which move this face
  EXPECT_EQ(modes[2], modes[1]);   // calibrating: as the row before
  EXPECT_EQ(modes[3], plain[0]);   // stranger again
  for (const std::string& p : never) EXPECT_EQ(p, plain[0]);
  std::string out;
  EXPECT_EQ(Run("estimate --peps " + Path("plain.csv") +
                    " --category-pep-offsets --no-category-pep-offsets", &out), 2);
  EXPECT_NE(out.find("exclude each other"), std::string::npos) << out;
  EXPECT_EQ(Run("db evaluate " + Path("missing.csv") +
                    " --prior categories --category-pep-offsets --no-category-pep-offsets", &out), 2);
  EXPECT_NE(out.find("exclude each other"), std::string::npos) << out;
}

}  // namespace
}  // namespace padface
