// The pseudo expression database: building it from JAFFE and from a list,
// what is kept out and why, the questionnaire labels, template calibration,
// and the recipe of the shipped models (so they cannot drift from it).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <tuple>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "padface/core/emotion_words.h"
#include "padface/core/io.h"
#include "padface/core/model_files.h"
#include "padface/database/database.h"
#include "padface/database/db_tools.h"
#include "padface/database/face_shapes.h"
#include "padface/inverse/estimator.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/pep_measure.h"
#include "padface/tracking/stranger_model.h"
#include "padface/inverse/pep_rows.h"
#include "padface/inverse/protocol.h"
#include "padface/inverse/template_calibration.h"
#include "test_support.h"

namespace padface::database {
using tracking::LoadStrangerNeutralModel;
using tracking::TrainStrangerNeutral;
using tracking::PepMeasureOptions;
using inverse::CalibrateTemplates;
using inverse::CalibrationOptions;
using inverse::KMeansOptions;
using inverse::ModelOrder;
using inverse::PadPepSample;
using inverse::SamplesFromTable;
using inverse::TrainWithPaperProtocol;
namespace {

namespace fs = std::filesystem;

using test::HandTemplates;

// One JAFFE build shared by the tests below (about 10 s).
const DbBuildResult& JaffeWithHandTemplates(const std::string& jaffe) {
  static const DbBuildResult db = [&] {
    auto entries = ReadJaffeEntries(jaffe);
    PADFACE_CHECK(entries.ok(), "JAFFE entries");
    auto r = BuildDatabase(*entries, HandTemplates(), {});
    PADFACE_CHECK(r.ok(), "JAFFE build");
    return *r;
  }();
  return db;
}

TEST(Database, JaffeBuildsEveryImageAgainstItsSubjectsNeutral) {
  PADFACE_REQUIRE_DATA_PATH(jaffe, "jaffe");
  const DbBuildResult& db = JaffeWithHandTemplates(jaffe);
  EXPECT_EQ(db.records.size() + db.rejected.size(), 213u);
  EXPECT_TRUE(db.rejected.empty()) << db.rejected.front();
  // Neutral images, measured against the subject's other neutral images,
  // stay near 0; expressive ones move.
  double neutral = 0, expressive = 0;
  int nn = 0, ne = 0;
  for (const DbRecord& r : db.records) {
    double s = 0;
    for (PepId id : PaperPeps()) s += std::abs(r.measurement.observation.value[id]);
    s /= 12;
    if (IsNeutralExpression(r.entry.expression)) {
      neutral += s;
      ++nn;
    } else {
      expressive += s;
      ++ne;
    }
    EXPECT_TRUE(r.pad.InUnitBox());
    // FAPU-normalised key FAPs are present.
    EXPECT_NE(r.measurement.observed_faps[33], 0.0) << r.entry.name;
  }
  std::printf("mean |PEP| over the paper's 12: neutral images %.3f, expressive %.3f\n",
              neutral / nn, expressive / ne);
  EXPECT_EQ(nn, 30);
  EXPECT_LT(neutral / nn, 0.5 * expressive / ne);
  // The CSV holds every record with the documented columns.
  auto table = CsvTable::Parse(FormatDatabaseCsv(db), "db.csv");
  ASSERT_TRUE(table.ok()) << table.error().message;
  EXPECT_EQ(table->rows(), db.records.size());
  for (const char* col : {"image", "subject", "expression", "HAP", "P", "3.1", "conf_3.1", "raw_3.1",
                          "F33", "F5", "track_confidence", "yaw_deg"}) {
    EXPECT_TRUE(table->Column(col)) << col;
  }
  auto samples = SamplesFromTable(*table);
  ASSERT_TRUE(samples.ok()) << samples.error().message;
  EXPECT_EQ(samples->front().subject, "KA");
}

TEST(Database, ListReportsImagesWithoutAFaceAndSubjectsWithoutANeutral) {
  PADFACE_REQUIRE_DATA_PATH(images, "jaffe/images");
  const fs::path dir = fs::path(::testing::TempDir()) / "padface_list";
  fs::create_directories(dir);
  cv::imwrite((dir / "blank.png").string(), cv::Mat(200, 200, CV_8UC3, cv::Scalar(128, 128, 128)));
  std::ofstream list(dir / "list.csv");
  list << "image,subject,expression\n"
       << images << "/KA.NE1.26.tiff,KA,NE\n"
       << images << "/KA.HA1.29.tiff,KA,HA\n"
       << "blank.png,KA,SU\n"
       << images << "/KL.HA1.158.tiff,KL,happy\n"
       << "missing.png,KL,NE\n";
  list.close();
  auto entries = ReadListEntries((dir / "list.csv").string());
  ASSERT_TRUE(entries.ok()) << entries.error().message;
  ASSERT_EQ(entries->size(), 5u);
  EXPECT_EQ((*entries)[2].path, (dir / "blank.png").string());
  auto db = BuildDatabase(*entries, HandTemplates(), {});
  ASSERT_TRUE(db.ok()) << db.error().message;
  ASSERT_EQ(db->records.size(), 2u);  // KA's neutral (against itself: its only one) and happy
  ASSERT_EQ(db->rejected.size(), 3u);
  std::string all;
  for (const auto& r : db->rejected) all += r + "\n";
  EXPECT_NE(all.find("blank.png: no face found"), std::string::npos) << all;
  EXPECT_NE(all.find("missing.png: "), std::string::npos) << all;
  EXPECT_NE(all.find("KL.HA1.158.tiff: subject KL has no neutral"), std::string::npos) << all;
  // Unrated images get the category PAD.
  EXPECT_DOUBLE_EQ(db->records[1].pad.p, FindWord("jaffe:HAP")->pad.p);
  // Measured against the subject's own neutral: "given" in the CSV's
  // neutral_mode; against a stranger's (--stranger): "stranger", KL's happy
  // image kept too (no neutral image needed).
  for (const DbRecord& r : db->records) EXPECT_EQ(r.neutral_mode, "given") << r.entry.name;
  DbBuildOptions so;
  auto factory = StrangerNeutralFactory("default", true);
  ASSERT_TRUE(factory.ok()) << factory.error().message;
  so.stranger = *factory;
  auto sdb = BuildDatabase(*entries, HandTemplates(), so);
  ASSERT_TRUE(sdb.ok()) << sdb.error().message;
  ASSERT_EQ(sdb->records.size(), 3u);
  for (const DbRecord& r : sdb->records) EXPECT_EQ(r.neutral_mode, "stranger") << r.entry.name;
  const std::string csv = FormatDatabaseCsv(*sdb);
  EXPECT_NE(csv.substr(0, csv.find('\n')).find("neutral_mode"), std::string::npos);
  EXPECT_NE(csv.find(",stranger\n"), std::string::npos) << csv.substr(0, 400);
}

TEST(Database, ListAndLabelFilesRejectBadInput) {
  const fs::path dir = fs::path(::testing::TempDir()) / "padface_badlist";
  fs::create_directories(dir);
  std::ofstream(dir / "nocol.csv") << "image,expression\na.png,NE\n";
  std::ofstream(dir / "badcat.csv") << "image,subject,expression\na.png,S1,bliss\n";
  std::ofstream(dir / "partial.csv") << "image,subject,expression,HAP,SAD\na.png,S1,HA,4,1\n";
  auto nocol = ReadListEntries((dir / "nocol.csv").string());
  ASSERT_FALSE(nocol.ok());
  EXPECT_NE(nocol.error().message.find("missing column subject"), std::string::npos);
  auto badcat = ReadListEntries((dir / "badcat.csv").string());
  ASSERT_FALSE(badcat.ok());
  EXPECT_NE(badcat.error().message.find("badcat.csv:2: unknown expression category 'bliss'"),
            std::string::npos);
  EXPECT_FALSE(ReadListEntries((dir / "partial.csv").string()).ok());
  EXPECT_FALSE(ReadJaffeEntries((dir / "nowhere").string()).ok());
}

TEST(Database, QuestionnaireAndPadLabelFilesOverrideTheRatings) {
  std::vector<DbEntry> entries(2);
  entries[0].name = "a.png";
  entries[1].name = "b.png";
  const fs::path dir = fs::path(::testing::TempDir());
  std::ofstream(dir / "q.csv") << "image,q1,q2,q3,q4,q5,q6,q7,q8,q9,q10,q11,q12\n"
                                  "a.png,3,1,-4,-1,2,2,2,-2,-1,0,0,3\n";
  std::ofstream(dir / "pad.csv") << "image,P,A,D\nb.png,0.1,-0.2,0.3\n";
  std::ofstream(dir / "unknown.csv") << "image,P,A,D\nzzz.png,0.1,-0.2,0.3\n";
  ASSERT_TRUE(ApplyPadLabels((dir / "q.csv").string(), &entries).ok());
  ASSERT_TRUE(ApplyPadLabels((dir / "pad.csv").string(), &entries).ok());
  ASSERT_TRUE(entries[0].pad && entries[1].pad);
  EXPECT_DOUBLE_EQ(entries[0].pad->p, 0.375);  // scored as in core's questionnaire test
  EXPECT_DOUBLE_EQ(entries[0].pad->d, -0.625);
  EXPECT_DOUBLE_EQ(entries[1].pad->a, -0.2);
  auto bad = ApplyPadLabels((dir / "unknown.csv").string(), &entries);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("zzz.png is not in the collection"), std::string::npos);
}

// Calibration recovers fmax and alpha from FAPs generated by known
// templates, and keeps the hand values it is told to keep.
TEST(Calibration, RecoversKnownTemplatesFromSyntheticFaps) {
  std::string csv = "image,expression,F5,F10,F33,F31,F35\n";
  for (int i = 0; i < 200; ++i) {
    const double pep = -1.0 + 2.0 * ((i * 37) % 200) / 199.0;     // 3.1 in [-1, 1]
    const double raise = std::sin(i * 0.7);                        // 1.1L
    const double slant = std::cos(i * 1.3);                        // 1.3L
    const double f5 = -600 * pep, f10 = 0.8 * f5;
    const double f33 = 200 * raise + (-0.2) * 80 * slant;
    const double f31 = 0.9 * 200 * raise + 80 * slant;
    const double f35 = 0.5 * 200 * raise + (-0.9) * 80 * slant;
    csv += "i" + std::to_string(i) + "," + (i < 10 ? "NE" : "HA") + "," + std::to_string(f5) + "," +
           std::to_string(f10) + "," + std::to_string(f33) + "," + std::to_string(f31) + "," +
           std::to_string(f35) + "\n";
  }
  auto table = CsvTable::Parse(csv, "synthetic.csv");
  ASSERT_TRUE(table.ok());
  CalibrationOptions o;
  o.quantile = 0.999;
  const PepFapTemplates hand = HandTemplates();
  auto r = CalibrateTemplates(*table, hand, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const PepFapTemplate& t31 = r->templates.by_pep[Index(PepId::k3_1)];
  EXPECT_NEAR(t31.fmax, -600, 6);  // sign from the hand template, size from the data
  for (const FapAlpha& a : t31.alphas) {
    if (a.fap == 10) {
      EXPECT_NEAR(a.alpha, 0.8, 1e-6);
    }
  }
  EXPECT_EQ(t31.source, "calibrated");
  const PepFapTemplate& t11 = r->templates.by_pep[Index(PepId::k1_1L)];
  EXPECT_GT(t11.fmax, 150);
  for (const FapAlpha& a : t11.alphas) {
    if (a.fap == 31) {
      EXPECT_NEAR(a.alpha, 0.9, 0.15);
    }
    if (a.fap == 35) {
      EXPECT_NEAR(a.alpha, 0.5, 0.15);
    }
  }
  // The slant, with the raise projected out: outer end moves against the inner.
  const PepFapTemplate& t13 = r->templates.by_pep[Index(PepId::k1_3L)];
  for (const FapAlpha& a : t13.alphas) {
    if (a.fap == 35) {
      EXPECT_LT(a.alpha, -0.5);
    }
  }
  // Kept by hand: gaze, pout, jaw shift; and PEPs whose key FAP is absent.
  for (PepId id : {PepId::k2_2L, PepId::k3_3, PepId::k4_2, PepId::k3_2}) {
    EXPECT_EQ(r->templates.by_pep[Index(id)].fmax, hand.by_pep[Index(id)].fmax);
    EXPECT_EQ(r->templates.by_pep[Index(id)].source, "hand");
  }
  // The result is a valid template file.
  EXPECT_TRUE(ParsePepFapTemplates(ToJson(r->templates), "calibrated").ok());
}

// The shipped models are the output of their recipe (README, and
// scripts/train-models.sh): hand templates -> JAFFE database -> calibrated
// templates -> JAFFE database -> trained PAD -> PEP model.
TEST(Database, ShippedModelsReproduceFromTheirRecipe) {
  PADFACE_REQUIRE_DATA_PATH(jaffe, "jaffe");
  const DbBuildResult& db0 = JaffeWithHandTemplates(jaffe);
  auto table0 = CsvTable::Parse(FormatDatabaseCsv(db0), "db_hand.csv");
  ASSERT_TRUE(table0.ok());
  auto calibrated = CalibrateTemplates(*table0, HandTemplates(), {});
  ASSERT_TRUE(calibrated.ok());
  auto shipped_t = LoadPepFapTemplates(test::SourceRoot() + "/models/pep_fap.json");
  ASSERT_TRUE(shipped_t.ok()) << shipped_t.error().message;
  for (int i = 0; i < kPepCount; ++i) {
    const PepFapTemplate& a = calibrated->templates.by_pep[i];
    const PepFapTemplate& b = shipped_t->by_pep[i];
    EXPECT_NEAR(a.fmax, b.fmax, 0.01 * std::abs(b.fmax)) << Info(PepAt(i)).code;
    ASSERT_EQ(a.alphas.size(), b.alphas.size());
    for (size_t k = 0; k < a.alphas.size(); ++k) {
      EXPECT_NEAR(a.alphas[k].alpha, b.alphas[k].alpha, 0.01) << Info(PepAt(i)).code;
    }
  }
  auto entries = ReadJaffeEntries(jaffe);
  ASSERT_TRUE(entries.ok());
  auto db = BuildDatabase(*entries, *shipped_t, {});
  ASSERT_TRUE(db.ok());
  auto table = CsvTable::Parse(FormatDatabaseCsv(*db), "db.csv");
  ASSERT_TRUE(table.ok());
  auto samples = SamplesFromTable(*table);
  ASSERT_TRUE(samples.ok());
  // With the category PEP offsets (train --category-pep-offsets, issue 13's
  // ninth round).
  auto trained = TrainWithPaperProtocol(*samples, ModelOrder::kQuadratic, {}, 0.0, {}, true);
  ASSERT_TRUE(trained.ok()) << trained.error().message;
  auto shipped_m = LoadPadPepModel(test::SourceRoot() + "/models/pad_pep.json");
  ASSERT_TRUE(shipped_m.ok()) << shipped_m.error().message;
  EXPECT_EQ(shipped_m->order, 2);
  // Byte for byte: the recipe's file is what this training writes (the
  // description is the command line that wrote it).
  auto shipped_text = ReadFile(test::SourceRoot() + "/models/pad_pep.json");
  ASSERT_TRUE(shipped_text.ok());
  EXPECT_NE(shipped_m->description.find("--category-pep-offsets"), std::string::npos);
  PadPepModel same = trained->model;
  same.description = shipped_m->description;
  EXPECT_EQ(ToJson(same), *shipped_text);
  ASSERT_EQ(trained->model.category_prior.size(), shipped_m->category_prior.size());
  bool any_offset = false;
  for (size_t k = 0; k < shipped_m->category_prior.size(); ++k) {
    for (int i = 0; i < kPepCount; ++i) {
      EXPECT_NEAR(trained->model.category_prior[k].pep_offset[i],
                  shipped_m->category_prior[k].pep_offset[i], 1e-9);
      any_offset = any_offset || shipped_m->category_prior[k].pep_offset[i] != 0.0;
    }
  }
  EXPECT_TRUE(any_offset);
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(trained->model.pad_misfit_sd[d], shipped_m->pad_misfit_sd[d], 0.02) << "misfit " << d;
    EXPECT_GT(shipped_m->pad_misfit_sd[d], 0.0);  // real data: the fit covariance alone is too small
  }
  for (int i = 0; i < kPepCount; ++i) {
    const PadPepCoefficients& a = trained->model.by_pep[i];
    const PadPepCoefficients& b = shipped_m->by_pep[i];
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(a.a[k], b.a[k], 0.02) << Info(PepAt(i)).code;
      EXPECT_NEAR(a.b[k], b.b[k], 0.02) << Info(PepAt(i)).code;
    }
    EXPECT_NEAR(a.d, b.d, 0.02) << Info(PepAt(i)).code;
    EXPECT_NEAR(a.residual_sd, b.residual_sd, 0.02) << Info(PepAt(i)).code;
  }
}

// models/stranger_neutral.json is the output of its recipe
// (scripts/train-models.sh: padface neutral shapes --jaffe --faces, then
// padface neutral train, the default options: the tempered category
// mixture): the same shapes and training give the same model.
TEST(StrangerNeutral, ShippedModelReproducesFromItsRecipe) {
  PADFACE_REQUIRE_DATA_PATH(jaffe, "jaffe");
  PADFACE_REQUIRE_DATA_PATH(faces, "faces");
  std::vector<std::string> left_out;
  auto shapes = CollectFaceShapes(jaffe, faces, &left_out);
  ASSERT_TRUE(shapes.ok()) << shapes.error().message;
  EXPECT_GE(shapes->size(), 440u);  // 213 JAFFE + 204 London + 40 Canada, nearly all found
  auto trained = TrainStrangerNeutral(*shapes);
  ASSERT_TRUE(trained.ok()) << trained.error().message;
  auto shipped = LoadStrangerNeutralModel(test::SourceRoot() + "/models/stranger_neutral.json");
  ASSERT_TRUE(shipped.ok()) << shipped.error().message;
  EXPECT_EQ(trained->identity.components.size(), shipped->identity.components.size());
  EXPECT_EQ(trained->expression.components.size(), shipped->expression.components.size());
  // The shipped kind (the tempered category mixture since the fifth round).
  EXPECT_EQ(trained->categories.size(), shipped->categories.size());
  EXPECT_EQ(trained->within.components.size(), shipped->within.components.size());
  EXPECT_NEAR(trained->mixture_strength, shipped->mixture_strength, 1e-9);
  EXPECT_EQ(trained->mirror_average, shipped->mirror_average);  // true since the sixth round
  EXPECT_NEAR(trained->noise_sd, shipped->noise_sd, 1e-5);
  EXPECT_EQ(trained->sources, shipped->sources);
  for (int i = 0; i < kLandmarkCount; ++i) {
    EXPECT_NEAR(trained->mean_hf[i].x, shipped->mean_hf[i].x, 1e-5) << i;
    EXPECT_NEAR(trained->mean_hf[i].y, shipped->mean_hf[i].y, 1e-5) << i;
  }
  // The same predictions (components may differ in sign, not in effect).
  double worst = 0;
  for (size_t k = 0; k < shapes->size(); k += 7) {
    const Landmarks68& x = (*shapes)[k].landmarks_hf;
    const Landmarks68 a = trained->PredictNeutral(x), b = shipped->PredictNeutral(x);
    for (int i = 0; i < kLandmarkCount; ++i)
      worst = std::max({worst, std::abs(a[i].x - b[i].x), std::abs(a[i].y - b[i].y)});
  }
  EXPECT_LT(worst, 1e-4);
}


// db_tools in-process (no data): Table 4's clustering on samples whose PEPs
// separate the categories, the --stranger specs, the kept-out CSV and the
// matching of a second database by image.
TEST(DbTools, ClustersSeparableCategoriesPurely) {
  std::vector<PadPepSample> samples;
  const char* cats[] = {"HAP", "SUR", "ANG", "NEU", "SAD", "FEA", "DIS"};
  for (int c = 0; c < 7; ++c) {
    for (int i = 0; i < 5; ++i) {
      PadPepSample s;
      s.name = std::string(cats[c]) + std::to_string(i);
      s.label = cats[c];
      for (int p = 0; p < kPepCount; ++p) s.peps.values()[p] = (p % 7 == c ? 0.9 : 0.0) + 0.01 * i;
      samples.push_back(s);
    }
  }
  KMeansOptions km;
  auto t = ClusterByCategory(samples, /*all_peps=*/true, km, "db.csv");
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->images, 35u);
  EXPECT_EQ(t->peps, static_cast<size_t>(kPepCount));
  EXPECT_DOUBLE_EQ(t->purity, 1.0);
  ASSERT_EQ(t->counts.size(), 7u);
  for (size_t r = 0; r < 7; ++r) {  // ordered by majority column: the diagonal
    EXPECT_EQ(t->counts[r][r], 5) << r;
  }
  const std::string md = ClusterTableMarkdown(*t, "all", km);
  EXPECT_NE(md.find("| Total | 5 | 5 | 5 | 5 | 5 | 5 | 5 | 35 |"), std::string::npos) << md;
  EXPECT_NE(md.find("purity 1.000 (35 of 35)"), std::string::npos) << md;
  samples[3].label = "XYZ";
  auto bad = ClusterByCategory(samples, true, km, "db.csv");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message.rfind("db.csv: image HAP3: ", 0), 0u) << bad.error().message;
}

TEST(DbTools, StrangerSpecsAndKeptOutCsv) {
  auto def = StrangerNeutralFactory("default", false);
  ASSERT_TRUE(def.ok()) << def.error().message;
  EXPECT_TRUE((*def)("KA").ok());
  auto missing = StrangerNeutralFactory("/nonexistent/model.json", false);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message.rfind("--stranger: ", 0), 0u) << missing.error().message;
  auto loso = StrangerNeutralFactory("loso:/nonexistent/shapes.csv", false);
  ASSERT_FALSE(loso.ok());
  EXPECT_EQ(loso.error().message.rfind("--stranger: ", 0), 0u);
  EXPECT_EQ(RejectedCsv({"a.png: no face found", "b,c.png: x: y"}),
            "image,reason\na.png,no face found\n\"b,c.png\",x: y\n");
}

TEST(DbTools, ObservedPepsMatchByImageName) {
  LoadedDatabase db, observed;
  for (const char* n : {"a", "b", "c"}) {
    PadPepSample s;
    s.name = n;
    db.samples.push_back(s);
    db.observations.push_back({});
  }
  for (const char* n : {"c", "a", "z"}) {
    PadPepSample s;
    s.name = n;
    observed.samples.push_back(s);
    PepObservation o;
    o.value[PepId::k3_1] = n[0] == 'a' ? 0.5 : -0.5;
    observed.observations.push_back(o);
  }
  size_t left_out = 99;
  const LoadedDatabase kept = WithObservedPeps(db, observed, &left_out);
  EXPECT_EQ(left_out, 1u);
  ASSERT_EQ(kept.samples.size(), 2u);
  EXPECT_EQ(kept.samples[0].name, "a");
  EXPECT_EQ(kept.observations[0].value[PepId::k3_1], 0.5);
  EXPECT_EQ(kept.samples[1].name, "c");
  EXPECT_EQ(kept.observations[1].value[PepId::k3_1], -0.5);
}


// The database CSV says which neutral each image was measured against
// (neutral_mode: given, or stranger with DbBuildOptions::stranger), so that
// `estimate --peps db.csv --prior categories` uses the category PEP offsets
// only against the person's own neutral; the database still loads.
TEST(DbTools, DatabaseCsvNamesTheNeutralAsTheFrameColumnsDo) {
  DbBuildResult db;
  for (const char* mode : {"given", "stranger"}) {
    DbRecord r;
    r.entry.name = std::string(mode) + ".png";
    r.entry.subject = "KA";
    r.entry.expression = "HAP";
    r.pad = Pad{0.5, 0.2, 0.1};
    r.measurement.observation.value[PepId::k3_2] = 0.4;
    r.measurement.observation.confidence[PepId::k3_2] = 1.0;
    r.neutral_mode = mode;
    db.records.push_back(r);
  }
  EXPECT_EQ(DbRecord{}.neutral_mode, "given");
  const std::string text = FormatDatabaseCsv(db);
  auto table = CsvTable::Parse(text, "db.csv");
  ASSERT_TRUE(table.ok()) << table.error().message;
  auto rows = inverse::ParsePepRows(*table, /*allow_extra_columns=*/true);
  ASSERT_TRUE(rows.ok()) << rows.error().message;
  ASSERT_TRUE(rows->has_neutral_mode);
  ASSERT_EQ(rows->rows.size(), 2u);
  EXPECT_EQ(rows->rows[0].neutral_mode, "given");
  EXPECT_EQ(rows->rows[1].neutral_mode, "stranger");
  const fs::path path = fs::path(::testing::TempDir()) / "padface_db_neutral_mode.csv";
  ASSERT_TRUE(WriteFileAtomic(path.string(), text).ok());
  auto loaded = LoadDatabaseCsv(path.string());
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  ASSERT_EQ(loaded->observations.size(), 2u);
  EXPECT_EQ(loaded->observations[1].value[PepId::k3_2], 0.4);
}

// `db evaluate --joint`'s input: the hypotheses of every sample per category,
// in the samples' order, with their log posteriors; a bad weight named by
// file and line, an image without a hypothesis named.
TEST(DbTools, JointHypothesesLoadPerCategoryInTheSamplesOrder) {
  const fs::path dir = fs::path(::testing::TempDir()) / "padface_joint";
  fs::create_directories(dir);
  const std::string prefix = (dir / "h").string();
  auto record = [](const std::string& name, double pep31) {
    DbRecord r;
    r.entry.name = name;
    r.entry.subject = "KA";
    r.entry.expression = "HAP";
    r.pad = Pad{0.5, 0.2, 0.1};
    r.measurement.observation.value[PepId::k3_1] = pep31;
    r.measurement.observation.confidence[PepId::k3_1] = 1.0;
    return r;
  };
  for (const auto& [cat, sign] : {std::pair<std::string, double>{"HAP", 1.0}, {"SAD", -1.0}}) {
    DbBuildResult db;
    db.records = {record("b.png", 0.2 * sign), record("a.png", 0.1 * sign)};
    ASSERT_TRUE(WriteFileAtomic(prefix + "." + cat + ".csv", FormatDatabaseCsv(db)).ok());
  }
  ASSERT_TRUE(WriteFileAtomic(prefix + ".weights.csv",
                              "image,category,log_posterior\na.png,HAP,-0.1\na.png,SAD,-2.5\n"
                              "b.png,HAP,-3\nb.png,SAD,-0.05\n")
                  .ok());
  std::vector<PadPepSample> samples(2);
  samples[0].name = "a.png";
  samples[1].name = "b.png";
  auto joint = LoadJointHypotheses(prefix, samples);
  ASSERT_TRUE(joint.ok()) << joint.error().message;
  ASSERT_EQ(joint->size(), 2u);
  EXPECT_EQ((*joint)[0].category, "HAP");
  EXPECT_EQ((*joint)[1].category, "SAD");
  for (const inverse::JointHypotheses& j : *joint) {
    ASSERT_EQ(j.observations.size(), 2u);
    const double sign = j.category == "HAP" ? 1.0 : -1.0;
    EXPECT_NEAR(j.observations[0].value[PepId::k3_1], 0.1 * sign, 1e-9) << j.category;  // a.png first
    EXPECT_NEAR(j.observations[1].value[PepId::k3_1], 0.2 * sign, 1e-9) << j.category;
  }
  EXPECT_DOUBLE_EQ((*joint)[0].log_posterior[0], -0.1);
  EXPECT_DOUBLE_EQ((*joint)[1].log_posterior[1], -0.05);

  fs::rename(prefix + ".SAD.csv", prefix + ".SAD.csv.away");
  auto no_file = LoadJointHypotheses(prefix, samples);
  ASSERT_FALSE(no_file.ok());
  EXPECT_NE(no_file.error().message.find("h.SAD.csv"), std::string::npos) << no_file.error().message;
  fs::rename(prefix + ".SAD.csv.away", prefix + ".SAD.csv");

  samples.push_back(samples[0]);
  samples.back().name = "c.png";
  auto missing = LoadJointHypotheses(prefix, samples);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("c.png"), std::string::npos) << missing.error().message;

  ASSERT_TRUE(WriteFileAtomic(prefix + ".weights.csv",
                              "image,category,log_posterior\na.png,HAP,nan\n").ok());
  auto bad = LoadJointHypotheses(prefix, samples);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("h.weights.csv:2"), std::string::npos) << bad.error().message;

  // A weights file with its header only: an error naming it, not an empty joint read.
  ASSERT_TRUE(WriteFileAtomic(prefix + ".weights.csv", "image,category,log_posterior\n").ok());
  auto empty = LoadJointHypotheses(prefix, samples);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.error().message.find("h.weights.csv: no hypothesis rows"), std::string::npos)
      << empty.error().message;
  fs::remove_all(dir);
}

// `neutral train --exclude SET:SUBJECT`: those people's shapes taken out
// and counted; a malformed entry or one matching nobody is an error.
TEST(FaceShapes, ExcludeSubjectsTakesThePeopleOutAndRefusesWhatMatchesNone) {
  std::vector<tracking::ShapeSample> samples(4);
  const char* who[4][2] = {{"jaffe", "KA"}, {"jaffe", "KL"}, {"london", "KA"}, {"jaffe", "KA"}};
  for (int i = 0; i < 4; ++i) {
    samples[i].set = who[i][0];
    samples[i].subject = who[i][1];
    samples[i].name = std::to_string(i);
  }
  size_t left_out = 99;
  auto kept = ExcludeSubjects(samples, {"jaffe:KA"}, "s.csv", &left_out);
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  EXPECT_EQ(left_out, 2u);
  ASSERT_EQ(kept->size(), 2u);
  EXPECT_EQ((*kept)[0].name, "1");
  EXPECT_EQ((*kept)[1].name, "2") << "london:KA is another person";
  auto all = ExcludeSubjects(samples, {}, "s.csv", &left_out);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), 4u);
  EXPECT_EQ(left_out, 0u);
  auto malformed = ExcludeSubjects(samples, {"KA"}, "s.csv", &left_out);
  ASSERT_FALSE(malformed.ok());
  EXPECT_NE(malformed.error().message.find("'KA': expected SET:SUBJECT"), std::string::npos);
  auto nobody = ExcludeSubjects(samples, {"jaffe:ZZ"}, "s.csv", &left_out);
  ASSERT_FALSE(nobody.ok());
  EXPECT_NE(nobody.error().message.find("matched no shape in s.csv"), std::string::npos);
}

// What `db build --stranger-hypotheses` writes, `db evaluate --joint` reads
// back: per category its PEPs and the shape's log posterior, in the
// samples' order.
TEST(DbTools, WrittenJointHypothesesReadBack) {
  const fs::path dir = fs::path(::testing::TempDir()) / "padface_joint_write";
  fs::create_directories(dir);
  const std::string prefix = (dir / "h").string();
  DbBuildResult db;
  for (const char* name : {"x.png", "y.png"}) {
    DbRecord r;
    r.entry.name = name;
    r.entry.subject = "KA";
    r.entry.expression = "SAD";
    r.pad = Pad{-0.4, -0.2, -0.3};
    r.neutral_mode = "stranger";
    for (const auto& [cat, v, lp] : {std::tuple<const char*, double, double>{"HAP", 0.3, -0.2},
                                     {"SAD", -0.25, -1.7}}) {
      DbHypothesis h;
      h.category = cat;
      h.log_posterior = lp + (name[0] == 'y' ? 0.5 : 0.0);
      h.measurement.observation.value[PepId::k3_2] = v;
      h.measurement.observation.confidence[PepId::k3_2] = 1.0;
      r.hypotheses.push_back(h);
    }
    db.records.push_back(r);
  }
  auto n = WriteJointHypotheses(db, prefix);
  ASSERT_TRUE(n.ok()) << n.error().message;
  EXPECT_EQ(*n, 2u);
  std::vector<PadPepSample> samples(2);
  samples[0].name = "y.png";  // another order than the build's
  samples[1].name = "x.png";
  auto joint = LoadJointHypotheses(prefix, samples);
  ASSERT_TRUE(joint.ok()) << joint.error().message;
  ASSERT_EQ(joint->size(), 2u);
  EXPECT_EQ((*joint)[0].category, "HAP");
  EXPECT_EQ((*joint)[1].category, "SAD");
  EXPECT_NEAR((*joint)[1].observations[0].value[PepId::k3_2], -0.25, 1e-6);
  EXPECT_NEAR((*joint)[0].log_posterior[0], 0.3, 1e-6);   // y.png: -0.2 + 0.5
  EXPECT_NEAR((*joint)[1].log_posterior[1], -1.7, 1e-6);  // x.png
  EXPECT_FALSE(WriteJointHypotheses(db, (dir / "no" / "such" / "h").string()).ok());
  fs::remove_all(dir);
}

// `db evaluate --ridge`: none, the auto grid, a list; a bad value named.
// Issue 13, twelfth round: a predicted neutral's per-PEP uncertainty sd_n is
// weighed against the PEP's own model residual spread sigma_i, so that the
// estimator's weight c_i / sigma_i^2 is the inverse of the total variance
// sigma_i^2 + sd_n^2, and a PEP with a larger sd_n pulls PAD less, by exactly
// that much (the closed-form MAP of one linear PEP under a Gaussian prior).
TEST(PepMeasureNeutralNoise, PerPepReferenceIsTheInverseVarianceWeight) {
  const PepFapTemplates& tpl = HandTemplates();
  auto base = tracking::MakeNeutralFace({tracking::DefaultNeutralFacePrior().mean_hf});
  ASSERT_TRUE(base.ok());
  // A model in which every PEP has its own residual spread.
  PadPepModel model;
  model.order = 1;
  for (int i = 0; i < kPepCount; ++i) model.by_pep[i].residual_sd = 0.15 + 0.015 * i;
  const PepId k = PepId::k3_1;  // its spread: model.by_pep[Index(k)].residual_sd
  model.by_pep[Index(k)].b = {0.5, 0.0, 0.0};
  const double sigma = model.by_pep[Index(k)].residual_sd;
  // The frame: the neutral itself, as pixels.
  Landmarks68 px;
  const tracking::HeadFrameTransform t{{320.0, 240.0}, 0.0, 80.0};
  for (int i = 0; i < kLandmarkCount; ++i) px[i] = tracking::FromHeadFrame(t, base->landmarks_hf[i]);
  const PepMeasureOptions per_pep = tracking::WithModelResidualReference({}, model);
  ASSERT_TRUE(per_pep.neutral_noise_reference_per_pep.has_value());
  EXPECT_FALSE(tracking::WithModelResidualReference(per_pep, model, false)
                   .neutral_noise_reference_per_pep.has_value());
  const auto measured = [&](double sd_scale, const PepMeasureOptions& o) {
    tracking::NeutralFace n = *base;
    Peps sd{};
    for (int i = 0; i < kPepCount; ++i) sd[PepAt(i)] = sd_scale * (0.05 + 0.02 * i);
    n.pep_sd = sd;
    return std::pair{tracking::MeasurePeps(px, n, tpl, {}, o).observation, sd};
  };
  const PepObservation known = measured(0.0, per_pep).first;  // sd_n = 0: no factor
  int weighed = 0;
  for (double scale : {1.0, 3.0}) {
    const auto [obs, sd] = measured(scale, per_pep);
    const auto [single, sd_single] = measured(scale, PepMeasureOptions{});
    for (int i = 0; i < kPepCount; ++i) {
      const PepId id = PepAt(i);
      const double s = model.by_pep[i].residual_sd, c0 = known.confidence[id];
      // The weight the estimator gives: c / s^2 = c0 / (s^2 + sd_n^2).
      EXPECT_NEAR(obs.confidence[id] / (s * s), c0 / (s * s + sd[id] * sd[id]), 1e-9) << i;
      const double r = PepMeasureOptions{}.neutral_noise_reference_sd;
      EXPECT_NEAR(single.confidence[id], c0 * r * r / (r * r + sd[id] * sd[id]), 1e-9) << i;
      weighed += c0 > 0;
    }
  }
  EXPECT_GT(weighed, 24);
  // A left / right pair whose neutral errors correlate by rho: each of its
  // PEPs weighed with (1 + rho) sd_n^2 when asked, the unpaired ones as before.
  {
    tracking::NeutralFace n = *base;
    Peps sd{}, rho{};
    for (int i = 0; i < kPepCount; ++i) {
      sd[PepAt(i)] = 0.1 + 0.01 * i;
      rho[PepAt(i)] = Info(PepAt(i)).code.back() == 'L' || Info(PepAt(i)).code.back() == 'R' ? 0.9 : 0.0;
    }
    n.pep_sd = sd;
    n.pep_pair_correlation = rho;
    PepMeasureOptions pairs = per_pep;
    pairs.neutral_noise_pair_correlation = true;
    const PepObservation with = tracking::MeasurePeps(px, n, tpl, {}, pairs).observation;
    const PepObservation without = tracking::MeasurePeps(px, n, tpl, {}, per_pep).observation;
    int paired = 0;
    for (int i = 0; i < kPepCount; ++i) {
      const PepId id = PepAt(i);
      const double s2 = std::pow(model.by_pep[i].residual_sd, 2), v = sd[id] * sd[id];
      EXPECT_NEAR(with.confidence[id], known.confidence[id] * s2 / (s2 + (1 + rho[id]) * v), 1e-9) << i;
      EXPECT_NEAR(without.confidence[id], known.confidence[id] * s2 / (s2 + v), 1e-9) << i;
      paired += rho[id] > 0 && known.confidence[id] > 0;
    }
    EXPECT_GE(paired, 8);
  }
  // The pull of PEP k alone on P, Gaussian loss, the weak prior N(0, s0^2).
  inverse::EstimatorOptions eo;
  eo.loss = inverse::RobustLoss::kNone;
  auto estimator = inverse::PadEstimator::Create(model, eo);
  ASSERT_TRUE(estimator.ok()) << estimator.error().message;
  const double y = 0.2, b = 0.5, s0 = eo.neutral_sd;
  double last_p = 1e9;
  for (double scale : {0.0, 1.0, 3.0}) {
    auto [obs, sd] = measured(scale, per_pep);
    ASSERT_GT(obs.confidence[k], 0.0);
    PepObservation one;
    one.value[k] = y;
    one.confidence[k] = obs.confidence[k] / known.confidence[k];  // base confidence 1
    const inverse::PadEstimate e = estimator->Estimate(one);
    const double var = sigma * sigma + sd[k] * sd[k];
    const double info = b * b / var + 1.0 / (s0 * s0);
    EXPECT_NEAR(e.pad.p, (b * y / var) / info, 1e-6) << scale;
    EXPECT_NEAR(e.sigma.p, 1.0 / std::sqrt(info), 1e-6) << scale;
    EXPECT_LT(e.pad.p, last_p);  // a larger sd_n pulls less
    last_p = e.pad.p;
  }
}

// Issue 13, seventeenth round: the stranger neutral's error shared across
// PEPs, weighed by generalised least squares (PepMeasureOptions::
// neutral_noise_full_covariance, PepObservation::correlated_noise).
// 1. On a linear toy under a Gaussian loss the estimate and its covariance
//    are the closed-form GLS ones, x = (A^T C^-1 A + S0^-1)^-1 A^T C^-1 u, by
//    either covariance method.
// 2. Two PEPs that share all their error count as one measurement.
// 3. MeasurePeps attaches the correlation where the neutral is uncertain
//    (a component moving both brows: 1.1L with 1.1R near 1) with today's
//    confidences, and nothing where it is known; the database CSV carries it
//    back to ParsePepRows.
TEST(PepMeasureNeutralNoise, FullCovarianceIsGeneralisedLeastSquares) {
  // 1. Four linear PEPs, each its own spread.
  PadPepModel model;
  model.order = 1;
  const std::array<PepId, 4> ids = {PepId::k1_1L, PepId::k1_1R, PepId::k1_2L, PepId::k3_2};
  const std::array<std::array<double, 3>, 4> b = {
      {{0.2, 0.5, -0.1}, {0.25, 0.45, -0.05}, {-0.4, 0.3, 0.2}, {0.6, 0.1, 0.3}}};
  const std::array<double, 4> sd = {0.2, 0.25, 0.3, 0.22}, d = {0.05, -0.02, 0.0, 0.1};
  const std::array<double, 4> y = {0.3, 0.1, -0.2, 0.4}, c = {0.9, 0.7, 0.8, 1.0};
  const std::array<double, 4> share = {0.6, 0.5, 0.4, 0.3};
  for (int a = 0; a < 4; ++a) {
    PadPepCoefficients& k = model.by_pep[Index(ids[a])];
    k.b = b[a];
    k.d = d[a];
    k.residual_sd = sd[a];
  }
  // A correlation from two shared components (positive semi-definite).
  const std::array<std::array<double, 2>, 4> g = {{{1.0, 0.2}, {0.9, -0.3}, {-0.5, 0.8}, {0.3, 0.6}}};
  Eigen::Matrix4d r;
  for (int a = 0; a < 4; ++a)
    for (int e = 0; e < 4; ++e) r(a, e) = g[a][0] * g[e][0] + g[a][1] * g[e][1];
  const Eigen::Vector4d rd = r.diagonal().cwiseSqrt();
  r = (rd.asDiagonal().inverse() * r * rd.asDiagonal().inverse()).eval();
  PepObservation obs;
  auto noise = std::make_shared<PepNoiseCorrelation>();
  for (int i = 0; i < kPepCount; ++i) noise->correlation[i * kPepCount + i] = 1.0;
  for (int a = 0; a < 4; ++a) {
    obs.value[ids[a]] = y[a];
    obs.confidence[ids[a]] = c[a];
    noise->share[ids[a]] = share[a];
    for (int e = 0; e < 4; ++e) noise->correlation[Index(ids[a]) * kPepCount + Index(ids[e])] = r(a, e);
  }
  PepObservation independent = obs;
  obs.correlated_noise = noise;
  // The closed form, in z units: z = A x - u, A_i = b_i / sigma_i, u = (y - d) / sigma.
  Eigen::Matrix<double, 4, 3> am;
  Eigen::Vector4d u;
  Eigen::Matrix4d cz;
  for (int a = 0; a < 4; ++a) {
    for (int k = 0; k < 3; ++k) am(a, k) = b[a][k] / sd[a];
    u(a) = (y[a] - d[a]) / sd[a];
    for (int e = 0; e < 4; ++e) {
      cz(a, e) = a == e ? 1.0 / c[a] : r(a, e) * std::sqrt(share[a] * share[e] / (c[a] * c[e]));
    }
  }
  for (const auto method : {inverse::CovarianceMethod::kGaussNewton, inverse::CovarianceMethod::kCeres}) {
    inverse::EstimatorOptions eo;
    eo.loss = inverse::RobustLoss::kNone;
    eo.covariance_method = method;
    auto estimator = inverse::PadEstimator::Create(model, eo);
    ASSERT_TRUE(estimator.ok()) << estimator.error().message;
    const double s0 = eo.neutral_sd;
    const Eigen::Matrix3d info = am.transpose() * cz.inverse() * am + Eigen::Matrix3d::Identity() / (s0 * s0);
    const Eigen::Vector3d x = info.inverse() * (am.transpose() * cz.inverse() * u);
    ASSERT_LT(x.cwiseAbs().maxCoeff(), 0.9);  // inside the box
    const inverse::PadEstimate e = estimator->Estimate(obs);
    EXPECT_NEAR(e.pad.p, x(0), 1e-6);
    EXPECT_NEAR(e.pad.a, x(1), 1e-6);
    EXPECT_NEAR(e.pad.d, x(2), 1e-6);
    const Eigen::Matrix3d cov = info.inverse();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(e.covariance(i, j), cov(i, j), 1e-6) << i << j;
    // E is 1/2 z^T C^-1 z + the prior there.
    const Eigen::Vector3d xe(e.pad.p, e.pad.a, e.pad.d);
    const Eigen::Vector4d z = am * xe - u;
    EXPECT_NEAR(estimator->Objective(obs, estimator->NeutralPrior(), e.pad),
                0.5 * z.dot(cz.inverse() * z) + 0.5 * xe.squaredNorm() / (s0 * s0), 1e-9);
    // The correlation the identity: the independent weights exactly.
    auto identity = std::make_shared<PepNoiseCorrelation>(*noise);
    for (int i = 0; i < kPepCount; ++i)
      for (int j = 0; j < kPepCount; ++j) identity->correlation[i * kPepCount + j] = i == j;
    PepObservation same = independent;
    same.correlated_noise = identity;
    const inverse::PadEstimate a = estimator->Estimate(same), bi = estimator->Estimate(independent);
    EXPECT_EQ(a.pad.p, bi.pad.p);
    EXPECT_EQ(a.sigma.a, bi.sigma.a);
    // Correlated, the estimate moved (the test is not vacuous).
    EXPECT_GT(std::abs(e.pad.p - bi.pad.p) + std::abs(e.pad.a - bi.pad.a), 1e-3);
    // The category prior's mixture path whitens too (runs, finite).
    inverse::PadPriorMixture mix;
    mix.weights = {1.0, 1.0};
    mix.components = {inverse::PadPrior{{0.5, 0.2, 0.1}, Eigen::Matrix3d::Identity() * 0.04},
                      inverse::PadPrior{{-0.4, 0.3, -0.2}, Eigen::Matrix3d::Identity() * 0.04}};
    const inverse::PadEstimate m = estimator->Estimate(obs, mix, nullptr);
    EXPECT_TRUE(std::isfinite(m.pad.p) && std::isfinite(m.sigma.p));
  }
  // 2. One PEP pair, the same model line and value, sharing (almost) all of
  // its noise: the information about P is one PEP's, not two.
  {
    PadPepModel pair;
    pair.order = 1;
    for (PepId id : {PepId::k1_1L, PepId::k1_1R}) pair.by_pep[Index(id)].b = {0.5, 0.0, 0.0};
    inverse::EstimatorOptions eo;
    eo.loss = inverse::RobustLoss::kNone;
    auto estimator = inverse::PadEstimator::Create(pair, eo);
    ASSERT_TRUE(estimator.ok());
    const double conf = 0.8, s = 0.999, s0 = eo.neutral_sd;
    PepObservation two, one;
    for (PepId id : {PepId::k1_1L, PepId::k1_1R}) {
      two.value[id] = 0.2;
      two.confidence[id] = conf;
    }
    one.value[PepId::k1_1L] = 0.2;
    one.confidence[PepId::k1_1L] = conf;
    auto n = std::make_shared<PepNoiseCorrelation>();
    for (int i = 0; i < kPepCount; ++i) n->correlation[i * kPepCount + i] = 1.0;
    n->share[PepId::k1_1L] = n->share[PepId::k1_1R] = s;
    n->correlation[Index(PepId::k1_1L) * kPepCount + Index(PepId::k1_1R)] = 1.0;
    n->correlation[Index(PepId::k1_1R) * kPepCount + Index(PepId::k1_1L)] = 1.0;
    PepObservation shared = two;
    shared.correlated_noise = n;
    const auto info_p = [&](const PepObservation& o) {
      const double sp = estimator->Estimate(o).sigma.p;
      return 1.0 / (sp * sp) - 1.0 / (s0 * s0);  // the PEPs' part
    };
    const double i1 = info_p(one), i2 = info_p(two), ish = info_p(shared);
    EXPECT_NEAR(i2, 2.0 * i1, 1e-6 * i1);                // independent: two measurements
    EXPECT_NEAR(ish, 2.0 / (1.0 + s) * i1, 1e-6 * i1);  // 1^T C^-1 1 = 2 c / (1 + s)
    EXPECT_NEAR(ish, i1, 1e-3 * i1);                    // one measurement
  }
  // 3. Measured: a neutral uncertain along one component that moves both
  // brows alike, and one moving the mouth corners.
  const PepFapTemplates& tpl = HandTemplates();
  auto base = tracking::MakeNeutralFace({tracking::DefaultNeutralFacePrior().mean_hf});
  ASSERT_TRUE(base.ok());
  tracking::NeutralFace n = *base;
  tracking::ShapeComponent brows, corners;
  brows.direction.assign(2 * kLandmarkCount, 0.0);
  corners.direction.assign(2 * kLandmarkCount, 0.0);
  for (int i = 17; i <= 26; ++i) brows.direction[2 * i + 1] = 1.0 / std::sqrt(10.0);
  corners.direction[2 * 48 + 1] = corners.direction[2 * 54 + 1] = -1.0 / std::sqrt(2.0);
  brows.variance = corners.variance = 0.02 * 0.02;
  n.uncertainty_hf = {brows, corners};
  Landmarks68 px;
  const tracking::HeadFrameTransform t{{320.0, 240.0}, 0.0, 80.0};
  for (int i = 0; i < kLandmarkCount; ++i) px[i] = tracking::FromHeadFrame(t, base->landmarks_hf[i]);
  PepMeasureOptions full;
  full.neutral_noise_full_covariance = true;
  const PepObservation with = tracking::MeasurePeps(px, n, tpl, {}, full).observation;
  const PepObservation without = tracking::MeasurePeps(px, n, tpl, {}, {}).observation;
  ASSERT_NE(with.correlated_noise, nullptr);
  EXPECT_EQ(without.correlated_noise, nullptr);
  EXPECT_EQ(tracking::MeasurePeps(px, *base, tpl, {}, full).observation.correlated_noise, nullptr);
  const Peps pep_sd = tracking::NeutralPepSd(n, n.uncertainty_hf, tpl);
  const double ref = full.neutral_noise_reference_sd;
  for (int i = 0; i < kPepCount; ++i) {
    const PepId id = PepAt(i);
    EXPECT_EQ(with.confidence[id], without.confidence[id]) << i;
    const double v = pep_sd[id] * pep_sd[id];
    EXPECT_NEAR(with.correlated_noise->share[id], v / (ref * ref + v), 1e-12) << i;
  }
  const auto corr = [&](const PepObservation& o, PepId a, PepId e) {
    return o.correlated_noise->correlation[Index(a) * kPepCount + Index(e)];
  };
  EXPECT_GT(pep_sd[PepId::k1_1L], 0.0);
  EXPECT_GT(corr(with, PepId::k1_1L, PepId::k1_1R), 0.99);
  EXPECT_EQ(corr(with, PepId::k1_1L, PepId::k1_1R), corr(with, PepId::k1_1R, PepId::k1_1L));
  EXPECT_EQ(corr(with, PepId::k1_1L, PepId::k1_1L), 1.0);
  EXPECT_NEAR(corr(with, PepId::k1_1L, PepId::k3_2), 0.0, 1e-9);  // other component
  // The database CSV carries it back.
  DbBuildResult db;
  DbRecord rec;
  rec.entry.name = "x.png";
  rec.entry.subject = "S";
  rec.entry.expression = "NEU";
  rec.measurement.observation = with;
  rec.neutral_mode = "stranger";
  db.records.push_back(rec);
  const std::string csv = FormatDatabaseCsv(db);
  auto table = CsvTable::Parse(csv, "db.csv");
  ASSERT_TRUE(table.ok()) << table.error().message;
  auto rows = inverse::ParsePepRows(*table, true);
  ASSERT_TRUE(rows.ok()) << rows.error().message;
  ASSERT_EQ(rows->rows.size(), 1u);
  const auto& back = rows->rows[0].observation.correlated_noise;
  ASSERT_NE(back, nullptr);
  EXPECT_NEAR(back->share[PepId::k1_1L], with.correlated_noise->share[PepId::k1_1L], 1e-5);
  EXPECT_NEAR(corr(rows->rows[0].observation, PepId::k1_1R, PepId::k1_1L),
              corr(with, PepId::k1_1L, PepId::k1_1R), 1e-4);
  // A bad correlation cell is refused, named.
  std::string bad = csv;
  const size_t at = bad.rfind(',');
  bad = bad.substr(0, at) + ",1.5\n";
  auto bad_rows = inverse::ParsePepRows(*CsvTable::Parse(bad, "bad.csv"), true);
  ASSERT_FALSE(bad_rows.ok());
  EXPECT_NE(bad_rows.error().message.find("correlation must be a number in [-1, 1]"), std::string::npos)
      << bad_rows.error().message;
}

// Correlated-noise columns whose cells are each in range but impossible
// together (1.1L with 1.1R 1, 1.1L with 1.2L 1, 1.1R with 1.2L -1) are not a
// covariance: refused by name, as a valid set is read; outside a database
// table (no extra columns) the columns are refused, naming where they are
// read; an observation built in code with such a correlation is weighed as
// independent and the estimate says so.
TEST(PepMeasureNeutralNoise, ImpossibleCorrelationsAreRefusedNotIgnored) {
  const std::string head =
      "frame,1.1L,1.1R,1.2L,nshare_1.1L,nshare_1.1R,nshare_1.2L,ncorr_1.1L_1.1R,ncorr_1.1L_1.2L,"
      "ncorr_1.1R_1.2L\n";
  const auto parse = [&](const std::string& cells, bool extra) {
    return inverse::ParsePepRows(*CsvTable::Parse(head + "0,0.2,0.1,0.3,0.9,0.9,0.9," + cells + "\n",
                                                  "n.csv"),
                                 extra);
  };
  auto good = parse("0.9,0.5,0.5", true);
  ASSERT_TRUE(good.ok()) << good.error().message;
  ASSERT_NE(good->rows[0].observation.correlated_noise, nullptr);
  auto bad = parse("1,1,-1", true);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("do not form a covariance"), std::string::npos)
      << bad.error().message;
  EXPECT_NE(bad.error().message.find("n.csv"), std::string::npos) << bad.error().message;
  auto plain = parse("0.9,0.5,0.5", false);
  ASSERT_FALSE(plain.ok());
  EXPECT_NE(plain.error().message.find("'nshare_1.1L'"), std::string::npos) << plain.error().message;
  EXPECT_NE(plain.error().message.find("--ignore-extra-columns"), std::string::npos)
      << plain.error().message;
  // Built in code: weighed as independent (the same PAD as without the
  // correlation), with the solver's message saying why.
  auto est = inverse::PadEstimator::Create(DefaultPadPepModel(), {});
  ASSERT_TRUE(est.ok()) << est.error().message;
  PepObservation o = good->rows[0].observation;
  auto n = std::make_shared<PepNoiseCorrelation>(*o.correlated_noise);
  const auto set = [&](PepId a, PepId b, double r) {
    n->correlation[Index(a) * kPepCount + Index(b)] = n->correlation[Index(b) * kPepCount + Index(a)] = r;
  };
  set(PepId::k1_1L, PepId::k1_1R, 1.0);
  set(PepId::k1_1L, PepId::k1_2L, 1.0);
  set(PepId::k1_1R, PepId::k1_2L, -1.0);
  o.correlated_noise = n;
  PepObservation independent = o;
  independent.correlated_noise = nullptr;
  const inverse::PadEstimate a = est->Estimate(o), b = est->Estimate(independent);
  EXPECT_EQ(a.pad.p, b.pad.p);
  EXPECT_EQ(a.pad.a, b.pad.a);
  EXPECT_EQ(a.pad.d, b.pad.d);
  EXPECT_NE(a.solver.message.find("not a covariance"), std::string::npos) << a.solver.message;
  // A valid correlation moves the estimate (the weighting is in use).
  const inverse::PadEstimate c = est->Estimate(good->rows[0].observation);
  EXPECT_NE(c.pad.p, b.pad.p);
  // The same under the category prior (the mixture's path).
  inverse::EstimatorOptions categories;
  categories.prior = inverse::PriorKind::kCategories;
  auto cat = inverse::PadEstimator::Create(DefaultPadPepModel(), categories);
  ASSERT_TRUE(cat.ok()) << cat.error().message;
  const inverse::PadEstimate ca = cat->Estimate(o), cb = cat->Estimate(independent);
  EXPECT_EQ(ca.pad.p, cb.pad.p);
  EXPECT_EQ(ca.pad.a, cb.pad.a);
  EXPECT_EQ(ca.pad.d, cb.pad.d);
  EXPECT_NE(ca.solver.message.find("not a covariance"), std::string::npos) << ca.solver.message;
}

TEST(DbTools, RidgeCandidates) {
  EXPECT_TRUE(ParseRidgeCandidates("")->empty());
  EXPECT_EQ(ParseRidgeCandidates("auto")->size(), 6u);
  EXPECT_EQ(*ParseRidgeCandidates("0, 0.01"), (std::vector<double>{0.0, 0.01}));
  auto bad = ParseRidgeCandidates("0.1,-1");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("'-1' is not a number >= 0"), std::string::npos);
  EXPECT_FALSE(ParseRidgeCandidates("nan").ok());
}

}  // namespace
}  // namespace padface::database
