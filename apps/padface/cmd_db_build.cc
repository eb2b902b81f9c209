// padface db build: measure a labelled image collection (JAFFE, or a list
// of image,subject,expression[,ratings][,P,A,D]) into a database CSV, each
// image against its subject's neutral images or (--stranger) a stranger's
// neutral read from the image alone.
#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include <unistd.h>

#include <fmt/core.h>

#include "commands.h"
#include "output_options.h"
#include "number_options.h"
#include "model_options.h"
#include "pipeline_flags.h"
#include "padface/core/io.h"
#include "padface/database/database.h"
#include "padface/database/db_tools.h"
#include "padface/inverse/evaluation.h"
#include "padface/inverse/fit.h"
#include "padface/inverse/pad_labels.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/stranger_model.h"

namespace padface::app {
using inverse::LabelOptions;
using database::DbBuildResult;
using tracking::PepMeasureOptions;
using tracking::StrangerTrainOptions;
namespace {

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
  bool stranger_blanket_confidence = false;  // --stranger-blanket-confidence
  bool neutral_noise_per_pep = false;  // --neutral-noise-per-pep-reference
  bool lips_from_image = false;        // --lips-from-image
  bool neutral_noise_pairs = false;    // --neutral-noise-correlated-pairs
  bool neutral_noise_full = false;     // --neutral-noise-full-covariance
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
  options.measure.neutral_noise_pair_correlation = o.neutral_noise_pairs;
  options.measure.neutral_noise_full_covariance = o.neutral_noise_full;
  if (o.neutral_noise_per_pep && !o.stranger.empty()) {
    // Each PEP's neutral uncertainty against its own model residual spread.
    auto model = LoadPadPep(o.models);
    if (!model) {
      std::cerr << "padface db build: " << model.error().message << "\n";
      return kExitFailure;
    }
    options.measure = tracking::WithModelResidualReference(options.measure, *model);
  }
  options.measure.carried_uncertainty_replaces_confidence = !o.stranger_blanket_confidence;
  options.measure.lips_from_image = o.lips_from_image;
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
  // Without a predicted neutral, or with its uncertainty ignored, the option
  // would do nothing: said, not silently accepted.
  if (o.neutral_noise_full && o.stranger.empty()) {
    std::cerr << "padface db build: --neutral-noise-full-covariance needs --stranger (it weighs "
                 "the predicted neutral's shared error)\n";
    return kExitUsage;
  }
  if (o.neutral_noise_full && !(o.neutral_noise_sd > 0)) {
    std::cerr << "padface db build: --neutral-noise-full-covariance needs --neutral-noise-sd > 0 "
                 "(0 ignores the neutral's uncertainty)\n";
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
    auto n = database::WriteJointHypotheses(*db, o.hypotheses);
    if (!n) {
      std::cerr << "padface db build: " << n.error().message << "\n";
      return kExitFailure;
    }
    std::cout << fmt::format("{} category hypotheses -> {}.*.csv\n", *n, o.hypotheses);
  }
  return kExitOk;
}
}  // namespace

void AddDbBuildCommand(CLI::App* db, int* rc) {
  auto b = std::make_shared<BuildOptions>();
  CLI::App* build = db->add_subcommand(
      "build", "measure a labelled image collection (JAFFE, or any list) into a database CSV");
  auto* jaffe = build->add_option("--jaffe", b->jaffe, "the JAFFE folder (images/ and the ratings CSV)");
  auto* list = build->add_option("--list", b->list,
                                 "CSV of image,subject,expression[,HAP..FEA ratings][,P,A,D]");
  jaffe->excludes(list);
  list->excludes(jaffe);
  RefuseInputs(build->add_option("-o,--output", b->output, "database CSV to write"), build)->required();
  build->add_option("--pad-labels", b->pad_labels,
                    "CSV of image and P,A,D or q1..q12 (questionnaire) labels, overriding the ratings");
  RefuseInputs(build->add_option("--rejected", b->rejected, "CSV listing the images kept out and why"), build);
  build->add_option("--label-gain", b->label_gain, "gain of the rating-driven PAD label rule")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 2.0));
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
      ->check(FiniteNonNegative());
  build->add_flag("--lips-from-image", b->lips_from_image, kLipsFromImageHelp);
  build->add_flag("--neutral-noise-per-pep-reference", b->neutral_noise_per_pep,
                  "with --stranger: weigh the neutral's per-PEP uncertainty against each PEP's "
                  "own residual spread in the PAD-PEP model, not the single --neutral-noise-sd");
  build->add_flag("--neutral-noise-correlated-pairs", b->neutral_noise_pairs,
                  "with --stranger: weigh a left / right PEP pair by the correlation of the "
                  "neutral's errors, not as two independent measurements");
  build->add_flag("--neutral-noise-full-covariance", b->neutral_noise_full,
                  std::string("with --stranger: ") + kNeutralNoiseFullCovarianceHelp +
                      " (the database then carries nshare_ / ncorr_ columns, which db evaluate "
                      "and estimate weigh so)");
  build->add_flag("--stranger-blanket-confidence", b->stranger_blanket_confidence,
                  "with --stranger: also weaken every PEP by the stranger neutral's blanket "
                  "confidence (0.7) on top of its per-PEP uncertainty (before issue 13's "
                  "eleventh round)");
  build->add_flag("--stranger-mixture,!--no-stranger-mixture", b->stranger_mixture,
                  "with --stranger loso:...: train each model with the category mixture "
                  "expression prior ('padface neutral train --category-mixture'; the default, "
                  "as the shipped model) or without (--no-stranger-mixture: the single Gaussian)")
      ->capture_default_str();
  build->add_option("--mixture-strength", b->mixture_strength,
                    "with the mixture: its strength ('padface neutral train "
                    "--mixture-strength')")
      ->capture_default_str()
      ->check(FiniteIn(0.0, 1.0));
  AddModelOptions(build, &b->models);
  build->callback([b, rc, build] {
    if (b->jaffe.empty() == b->list.empty()) {
      std::cerr << "padface db build: give --jaffe DIR or --list FILE.csv\n" << build->help();
      *rc = kExitUsage;
      return;
    }
    *rc = RunBuild(*b);
  });
}

}  // namespace padface::app
