// padface db ...: the pseudo expression database. `db cluster` reproduces the
// paper's Table 4 (k-means, k = 7, on the PEP vectors).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include <unistd.h>

#include <fmt/core.h>

#include "commands.h"
#include "model_options.h"
#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "padface/core/text.h"
#include "padface/database/database.h"
#include "padface/database/db_tools.h"
#include "padface/inverse/evaluation.h"
#include "padface/inverse/fit.h"
#include "padface/inverse/pep_rows.h"
#include "padface/inverse/template_calibration.h"
#include "padface/inverse/kmeans.h"
#include "padface/inverse/pad_labels.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/stranger_model.h"

namespace padface::app {
using inverse::CanonicalCategory;
using inverse::JointHypotheses;
using inverse::PadPepSample;
using database::DbBuildResult;
using database::DbRecord;
using database::FormatDatabaseCsv;
using database::LoadDatabaseCsv;
using tracking::PepMeasureOptions;
using tracking::StrangerTrainOptions;
using inverse::CalibrateTemplates;
using inverse::CalibrationOptions;
using inverse::EvaluateSubjectDisjoint;
using inverse::EvaluationPrior;
using inverse::KMeansOptions;
using inverse::LabelOptions;
using inverse::ModelOrder;
using inverse::ReadPadPepSamples;
using inverse::SubjectDisjointOptions;
namespace {

struct ClusterOptions {
  std::string db;
  std::string peps = "paper";
  KMeansOptions kmeans;
};

int RunCluster(const ClusterOptions& o) {
  auto samples = ReadPadPepSamples(o.db);
  if (!samples) {
    std::cerr << "padface db cluster: " << samples.error().message << "\n";
    return kExitFailure;
  }
  auto table = database::ClusterByCategory(*samples, o.peps != "paper", o.kmeans, o.db);
  if (!table) {
    std::cerr << "padface db cluster: " << table.error().message << "\n";
    return kExitFailure;
  }
  fmt::print("{}", database::ClusterTableMarkdown(*table, o.peps, o.kmeans));
  return kExitOk;
}

struct BuildOptions {
  std::string jaffe;
  std::string list;
  std::string output;
  std::string pad_labels;
  std::string rejected;
  double label_gain = LabelOptions().gain;
  ModelPaths models;
  // --stranger: "" (the subjects' NE images), "default" (the shipped
  // learned model), "old" (the per-coordinate prior of neutral_face.json),
  // a model JSON, or "loso:SHAPES.csv" (a model trained per subject on the
  // shapes without that subject).
  std::string stranger;
  double neutral_noise_sd = PepMeasureOptions{}.neutral_noise_reference_sd;  // --neutral-noise-sd
  // --stranger-mixture / --no-stranger-mixture: loso models with the category
  // mixture; default the shipped model's kind (StrangerTrainOptions).
  bool stranger_mixture = StrangerTrainOptions{}.category_mixture;
  double mixture_strength = StrangerTrainOptions{}.mixture_strength;  // --mixture-strength
  bool stranger_mirror = StrangerTrainOptions{}.mirror_average;      // --[no-]stranger-mirror
  // --stranger-hypotheses PREFIX: also PREFIX.<CATEGORY>.csv (every image
  // measured against that category's neutral hypothesis) and
  // PREFIX.weights.csv (image, category, shape log posterior).
  std::string hypotheses;
};

int RunBuild(const BuildOptions& o) {
  auto entries = !o.jaffe.empty() ? database::ReadJaffeEntries(o.jaffe) : database::ReadListEntries(o.list);
  if (!entries) {
    std::cerr << "padface db build: " << entries.error().message << "\n";
    return kExitFailure;
  }
  if (!o.pad_labels.empty()) {
    if (Status s = database::ApplyPadLabels(o.pad_labels, &*entries); !s) {
      std::cerr << "padface db build: " << s.error().message << "\n";
      return kExitFailure;
    }
  }
  auto templates = LoadPepFap(o.models);
  if (!templates) {
    std::cerr << "padface db build: " << templates.error().message << "\n";
    return kExitFailure;
  }
  database::DbBuildOptions options;
  options.labels.gain = o.label_gain;
  options.measure.neutral_noise_reference_sd = o.neutral_noise_sd;
  if (!o.stranger.empty()) {
    auto factory = database::StrangerNeutralFactory(o.stranger, o.stranger_mixture,
                                                    o.mixture_strength, o.stranger_mirror);
    if (!factory) {
      std::cerr << "padface db build: " << factory.error().message << "\n";
      return kExitFailure;
    }
    options.stranger = *factory;
    options.stranger_hypotheses = !o.hypotheses.empty();
  } else if (!o.hypotheses.empty()) {
    std::cerr << "padface db build: --stranger-hypotheses needs --stranger\n";
    return kExitUsage;
  }
  const bool tty = ::isatty(2);
  auto db = database::BuildDatabase(*entries, *templates, options, [tty](size_t done, size_t total) {
    // A live counter on a terminal; a line per tenth in a log.
    if (tty) {
      std::cerr << fmt::format("\rpadface db build: {}/{} images", done, total) << std::flush;
      if (done == total) std::cerr << "\n";
    } else if (done == total || (done * 10 / total) != ((done - 1) * 10 / total)) {
      std::cerr << fmt::format("padface db build: {}/{} images\n", done, total);
    }
  });
  if (!db) {
    std::cerr << "padface db build: " << db.error().message << "\n";
    return kExitFailure;
  }
  for (const std::string& r : db->rejected) std::cerr << "  kept out: " << r << "\n";
  if (!o.rejected.empty()) {
    if (Status s = WriteFileAtomic(o.rejected, database::RejectedCsv(db->rejected)); !s) {
      std::cerr << "padface db build: " << s.error().message << "\n";
      return kExitFailure;
    }
  }
  if (db->records.empty()) {
    std::cerr << "padface db build: no image could be measured; nothing written\n";
    return kExitFailure;
  }
  if (Status s = WriteFileAtomic(o.output, database::FormatDatabaseCsv(*db)); !s) {
    std::cerr << "padface db build: " << s.error().message << "\n";
    return kExitFailure;
  }
  std::cout << fmt::format("{} images measured, {} kept out -> {}\n", db->records.size(),
                           db->rejected.size(), o.output);
  if (!o.hypotheses.empty()) {
    std::string weights = "image,category,log_posterior\n";
    const size_t n = db->records.front().hypotheses.size();
    for (size_t h = 0; h < n; ++h) {
      DbBuildResult one = *db;
      for (DbRecord& r : one.records) {
        r.measurement = r.hypotheses[h].measurement;
        weights += fmt::format("{},{},{:.6f}\n", CsvField(r.entry.name), r.hypotheses[h].category,
                               r.hypotheses[h].log_posterior);
      }
      const std::string path = o.hypotheses + "." + db->records.front().hypotheses[h].category + ".csv";
      if (Status s = WriteFileAtomic(path, FormatDatabaseCsv(one)); !s) {
        std::cerr << "padface db build: " << s.error().message << "\n";
        return kExitFailure;
      }
    }
    if (Status s = WriteFileAtomic(o.hypotheses + ".weights.csv", weights); !s) {
      std::cerr << "padface db build: " << s.error().message << "\n";
      return kExitFailure;
    }
    std::cout << fmt::format("{} category hypotheses -> {}.*.csv\n", n, o.hypotheses);
  }
  return kExitOk;
}

struct CalibrateOptions {
  std::string db;
  std::string output;
  ModelPaths models;
  CalibrationOptions calibration;
};

int RunCalibrate(const CalibrateOptions& o) {
  auto table = CsvTable::Load(o.db);
  if (!table) {
    std::cerr << "padface db calibrate: " << table.error().message << "\n";
    return kExitFailure;
  }
  auto hand = LoadPepFap(o.models);
  if (!hand) {
    std::cerr << "padface db calibrate: " << hand.error().message << "\n";
    return kExitFailure;
  }
  auto result = CalibrateTemplates(*table, *hand, o.calibration);
  if (!result) {
    std::cerr << "padface db calibrate: " << result.error().message << "\n";
    return kExitFailure;
  }
  if (Status s = WriteFileAtomic(o.output, ToJson(result->templates)); !s) {
    std::cerr << "padface db calibrate: " << s.error().message << "\n";
    return kExitFailure;
  }
  for (const std::string& n : result->notes) std::cout << n << "\n";
  std::cout << "templates -> " << o.output << "\n";
  return kExitOk;
}

struct EvaluateOptions {
  std::string db;
  int order = 2;
  bool label_prior = false;  // = --prior label
  std::string prior = "neutral";
  std::string ridge;  // empty: none; "auto": kRidgeGrid; else comma-separated values
  // --observed: the held-out images' PEPs from this database instead (same
  // images, e.g. measured without their neutral: `db build --stranger`);
  // training stays on `db`. Images missing from it are left out of both.
  std::string observed;
  // --joint PREFIX: the joint read over the category hypotheses of `db build
  // --stranger-hypotheses PREFIX` (SubjectDisjointOptions::joint).
  std::string joint;
  double joint_shape_weight = 1.0;
  bool joint_soft = false;
  // SubjectDisjointOptions::category_pep_offsets: by default on under --prior
  // categories when the PEPs are the database's own (measured against each
  // person's own neutral), off with --observed (e.g. a stranger's neutral);
  // --category-pep-offsets forces them on, --no-category-pep-offsets off.
  bool category_pep_offsets = false;
  bool no_category_pep_offsets = false;
  double pep_scale = 1.0;  // --pep-scale: SubjectDisjointOptions::test_pep_scale
};

// Candidates of `--ridge auto` (FitPep's quadratic_ridge), chosen per held-out
// subject by nested leave-one-subject-out over the training subjects.
constexpr double kRidgeGrid[] = {0.0, 0.003, 0.01, 0.03, 0.1, 0.3};

// Paper's perceptual PAD correlations (section 6.2), for comparison.
constexpr double kPaperPerceptual[3] = {0.89, 0.68, 0.70};

int RunEvaluate(const EvaluateOptions& o) {
  if (o.category_pep_offsets && o.prior != "categories") {
    std::cerr << "padface db evaluate: --category-pep-offsets needs --prior categories\n";
    return kExitUsage;
  }
  if (o.category_pep_offsets && o.no_category_pep_offsets) {
    std::cerr << "padface db evaluate: --category-pep-offsets and --no-category-pep-offsets "
                 "exclude each other\n";
    return kExitUsage;
  }
  auto db = database::LoadDatabaseCsv(o.db);
  if (!db) {
    std::cerr << "padface db evaluate: " << db.error().message << "\n";
    return kExitFailure;
  }
  size_t left_out = 0;
  if (!o.observed.empty()) {
    auto odb = database::LoadDatabaseCsv(o.observed);
    if (!odb) {
      std::cerr << "padface db evaluate: --observed: " << odb.error().message << "\n";
      return kExitFailure;
    }
    database::LoadedDatabase kept = database::WithObservedPeps(*db, *odb, &left_out);
    if (kept.samples.empty()) {
      std::cerr << "padface db evaluate: --observed: " << o.observed << " shares no image with " << o.db << "\n";
      return kExitFailure;
    }
    *db = std::move(kept);
  }
  auto* samples = &db->samples;
  const std::vector<PepObservation>& obs = db->observations;
  std::vector<double> ridge;
  if (o.ridge == "auto") {
    ridge.assign(std::begin(kRidgeGrid), std::end(kRidgeGrid));
  } else if (!o.ridge.empty()) {
    for (const std::string& t : SplitTrim(o.ridge, ',')) {
      auto v = ParseDouble(t);
      if (!v || !(*v >= 0.0)) {
        std::cerr << "padface db evaluate: --ridge: '" << t << "' is not a number >= 0\n";
        return kExitUsage;
      }
      ridge.push_back(*v);
    }
  }
  SubjectDisjointOptions eo;
  eo.ridge_candidates = ridge;
  eo.test_pep_scale = o.pep_scale;
  if (o.pep_scale != 1.0 && !o.joint.empty()) {
    std::cerr << "padface db evaluate: --pep-scale does not apply to --joint\n";
    return kExitUsage;
  }
  if (o.label_prior || o.prior == "label") eo.prior = EvaluationPrior::kLabelGaussian;
  if (o.prior == "categories") eo.prior = EvaluationPrior::kLabelMixture;
  eo.category_pep_offsets =
      o.category_pep_offsets ||
      (!o.no_category_pep_offsets && o.prior == "categories" && o.observed.empty() &&
       o.joint.empty());  // --joint's hypotheses are measured against strangers' neutrals
  if (o.label_prior && o.prior == "categories") {
    std::cerr << "padface db evaluate: --label-prior and --prior categories exclude each other\n";
    return kExitUsage;
  }
  if (!o.joint.empty()) {
    if (eo.prior != EvaluationPrior::kLabelMixture) {
      std::cerr << "padface db evaluate: --joint needs --prior categories\n";
      return kExitUsage;
    }
    auto joint = database::LoadJointHypotheses(o.joint, db->samples);
    if (!joint) {
      std::cerr << "padface db evaluate: --joint: " << joint.error().message << "\n";
      return kExitFailure;
    }
    eo.joint = std::move(*joint);
    eo.joint_shape_weight = o.joint_shape_weight;
    eo.joint_soft = o.joint_soft;
  }
  auto result = EvaluateSubjectDisjoint(*samples, obs, o.order == 1 ? ModelOrder::kLinear : ModelOrder::kQuadratic, {}, eo);
  if (!result) {
    std::cerr << "padface db evaluate: " << result.error().message << "\n";
    return kExitFailure;
  }
  fmt::print("Subject-disjoint inverse on {} ({} images): train on the other subjects, estimate "
             "each held-out subject's PAD from its PEPs{}.\n\n", o.db, samples->size(),
             o.observed.empty() ? std::string()
                                : fmt::format(" as measured in {} ({} images not in it left out)",
                                              o.observed, left_out));
  fmt::print("| | P | A | D |\n|---|---|---|---|\n");
  fmt::print("| correlation, estimated vs labelled PAD | {:.2f} | {:.2f} | {:.2f} |\n",
             result->correlation[0], result->correlation[1], result->correlation[2]);
  fmt::print("| paper: perceived vs intended PAD (section 6.2) | {:.2f} | {:.2f} | {:.2f} |\n",
             kPaperPerceptual[0], kPaperPerceptual[1], kPaperPerceptual[2]);
  fmt::print("| labels inside +-1 sigma | {:.0f}% | {:.0f}% | {:.0f}% |\n",
             100 * result->within_1sigma[0], 100 * result->within_1sigma[1], 100 * result->within_1sigma[2]);
  fmt::print("| labels inside +-2 sigma | {:.0f}% | {:.0f}% | {:.0f}% |\n\n",
             100 * result->within_2sigma[0], 100 * result->within_2sigma[1], 100 * result->within_2sigma[2]);
  fmt::print("nearest-category accuracy over the 7 expressions: {:.1f}%\n\n", 100 * result->category_accuracy);
  if (!ridge.empty()) {
    fmt::print("ridge on the quadratic coefficients, per held-out subject{}:", ridge.size() > 1 ? " (nested choice)" : "");
    for (const auto& [subject, r] : result->ridge_by_subject) fmt::print(" {} {:g}", subject, r);
    fmt::print("\n\n");
  }
  static const char* kCats[] = {"ANG", "DIS", "FEAR", "HAP", "NEU", "SAD", "SUR"};
  fmt::print("| intended \\ estimated |");
  for (const char* c : kCats) fmt::print(" {} |", c);
  fmt::print("\n|---|---|---|---|---|---|---|---|\n");
  for (int a = 0; a < 7; ++a) {
    fmt::print("| {} |", kCats[a]);
    for (int b = 0; b < 7; ++b) fmt::print(" {} |", result->confusion[a][b]);
    fmt::print("\n");
  }
  return kExitOk;
}

}  // namespace

void AddDbCommand(CLI::App& app, int* rc) {
  CLI::App* db = app.add_subcommand("db", "the pseudo expression database (paper section 4)");
  db->require_subcommand(1);
  auto o = std::make_shared<ClusterOptions>();
  CLI::App* cluster = db->add_subcommand(
      "cluster", "k-means (k = 7) on the PEP vectors: the paper's Table 4 and its purity");
  cluster->add_option("db", o->db, "database CSV")->required();
  cluster->add_option("--peps", o->peps, "paper (the 12 the paper extracted) or all (18)")
      ->capture_default_str()
      ->check(CLI::IsMember({"paper", "all"}));
  cluster->add_option("--seed", o->kmeans.seed, "k-means seed")->capture_default_str();
  cluster->add_option("--restarts", o->kmeans.restarts, "k-means restarts (best inertia kept)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cluster->callback([o, rc] { *rc = RunCluster(*o); });

  auto b = std::make_shared<BuildOptions>();
  CLI::App* build = db->add_subcommand(
      "build", "measure a labelled image collection (JAFFE, or any list) into a database CSV");
  auto* jaffe = build->add_option("--jaffe", b->jaffe, "the JAFFE folder (images/ and the ratings CSV)");
  auto* list = build->add_option("--list", b->list,
                                 "CSV of image,subject,expression[,HAP..FEA ratings][,P,A,D]");
  jaffe->excludes(list);
  list->excludes(jaffe);
  build->add_option("-o,--output", b->output, "database CSV to write")->required();
  build->add_option("--pad-labels", b->pad_labels,
                    "CSV of image and P,A,D or q1..q12 (questionnaire) labels, overriding the ratings");
  build->add_option("--rejected", b->rejected, "CSV listing the images kept out and why");
  build->add_option("--label-gain", b->label_gain, "gain of the rating-driven PAD label rule")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 2.0));
  build->add_option("--stranger", b->stranger,
                    "measure every image against a stranger's neutral from that image alone (no "
                    "neutral images): default (the shipped learned model), old (the per-coordinate "
                    "prior), MODEL.json, or loso:SHAPES.csv (a model per subject trained without "
                    "it, from 'padface neutral shapes')");
  build->add_flag("--stranger-mirror,!--no-stranger-mirror", b->stranger_mirror,
                  "with --stranger loso:...: train each model with the mirror average ('padface "
                  "neutral train --mirror-average'; the default, as the shipped model)")
      ->capture_default_str();
  build->add_option("--stranger-hypotheses", b->hypotheses,
                    "with --stranger (a model with categories): also write PREFIX.<CATEGORY>.csv, "
                    "every image measured against the neutral that category implies, and "
                    "PREFIX.weights.csv (the shape's log posterior of each), for 'db evaluate --joint'");
  build->add_option("--neutral-noise-sd", b->neutral_noise_sd,
                    "with --stranger: the PEP noise a predicted neutral's uncertainty is weighed "
                    "against (0: ignore that uncertainty)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  build->add_flag("--stranger-mixture,!--no-stranger-mixture", b->stranger_mixture,
                  "with --stranger loso:...: train each model with the category mixture "
                  "expression prior ('padface neutral train --category-mixture'; the default, "
                  "as the shipped model) or without (--no-stranger-mixture: the single Gaussian)")
      ->capture_default_str();
  build->add_option("--mixture-strength", b->mixture_strength,
                    "with the mixture: its strength ('padface neutral train "
                    "--mixture-strength')")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  AddModelOptions(build, &b->models);
  build->callback([b, rc, build] {
    if (b->jaffe.empty() == b->list.empty()) {
      std::cerr << "padface db build: give --jaffe DIR or --list FILE.csv\n" << build->help();
      *rc = kExitUsage;
      return;
    }
    *rc = RunBuild(*b);
  });

  auto c = std::make_shared<CalibrateOptions>();
  CLI::App* calibrate = db->add_subcommand(
      "calibrate", "calibrate the PEP-to-FAP templates (fmax, alpha) from a database's observed FAPs");
  calibrate->add_option("db", c->db, "database CSV from 'padface db build'")->required();
  calibrate->add_option("-o,--output", c->output, "template file to write")->required();
  calibrate->add_option("--quantile", c->calibration.quantile,
                        "quantile of |key FAP| over expressive images that becomes |fmax|")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 0.999));
  AddModelOptions(calibrate, &c->models);
  calibrate->callback([c, rc] { *rc = RunCalibrate(*c); });

  auto e = std::make_shared<EvaluateOptions>();
  CLI::App* evaluate = db->add_subcommand(
      "evaluate", "subject-disjoint accuracy of the inverse: PAD estimated from PEPs vs the labels");
  evaluate->add_option("db", e->db, "database CSV from 'padface db build'")->required();
  evaluate->add_option("--order", e->order, "model order 1 or 2")->capture_default_str()
      ->check(CLI::IsMember({1, 2}));
  evaluate->add_flag("--label-prior", e->label_prior, "the same as --prior label");
  evaluate->add_option("--prior", e->prior,
                       "prior of the estimates: neutral (the estimator's), label (one Gaussian fitted "
                       "to the training labels' PAD) or categories (one Gaussian per expression "
                       "category of the training labels, as padface train stores it in the model)")
      ->capture_default_str()
      ->check(CLI::IsMember({"neutral", "label", "categories"}));
  evaluate->add_option("--ridge", e->ridge,
                       "ridge on the quadratic coefficients: a value, comma-separated candidates "
                       "chosen per held-out subject by nested leave-one-subject-out, or auto "
                       "(0,0.003,0.01,0.03,0.1,0.3)");
  evaluate->add_option("--observed", e->observed,
                       "estimate the held-out images from this database's PEPs (the same images "
                       "measured otherwise, e.g. 'db build --stranger'); training stays on db");
  evaluate->add_option("--joint", e->joint,
                       "with --prior categories: the joint read over the category hypotheses of "
                       "'db build --stranger-hypotheses PREFIX' (PREFIX.<CATEGORY>.csv, "
                       "PREFIX.weights.csv)");
  evaluate->add_option("--joint-shape-weight", e->joint_shape_weight,
                       "with --joint: the weight of the shape's log posterior of each category")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  evaluate->add_flag("--joint-soft", e->joint_soft,
                     "with --joint: the score-weighted mean of the hypotheses' PAD (default: the best)");
  evaluate->add_flag("--category-pep-offsets", e->category_pep_offsets,
                     "train each held-out subject's model with category PEP offsets ('padface "
                     "train --category-pep-offsets'); used by --prior categories (its default "
                     "without --observed and --joint: the database's PEPs are measured against "
                     "each person's own neutral; --joint's hypotheses against strangers')");
  evaluate->add_flag("--no-category-pep-offsets", e->no_category_pep_offsets,
                     "with --prior categories and without --observed or --joint: no category PEP offsets "
                     "(the default before issue 13's ninth round)");
  evaluate->add_option("--pep-scale", e->pep_scale,
                       "a poser this many times as strong (an amplitude test): every held-out "
                       "image's own-neutral PEPs (db's) scaled, clamped to [-1, 1]; with "
                       "--observed, what its PEPs add to db's (a stranger neutral's error) "
                       "kept; training untouched")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 100.0));
  evaluate->callback([e, rc] { *rc = RunEvaluate(*e); });
}

}  // namespace padface::app
