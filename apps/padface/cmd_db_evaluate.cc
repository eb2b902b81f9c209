// padface db evaluate: the subject-disjoint accuracy of the inverse (train
// on the other subjects, estimate each held-out subject's PAD from its
// PEPs), against the labels; the report is database::EvaluationReportMarkdown.
#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include <unistd.h>

#include <fmt/core.h>

#include "commands.h"
#include "output_options.h"
#include "pipeline_flags.h"
#include "number_options.h"
#include "model_options.h"
#include "padface/core/io.h"
#include "padface/database/database.h"
#include "padface/database/db_tools.h"
#include "padface/inverse/evaluation.h"
#include "padface/inverse/fit.h"
#include "padface/inverse/pad_labels.h"
#include "padface/tracking/neutral.h"
#include "padface/tracking/stranger_model.h"

namespace padface::app {
using inverse::EvaluateSubjectDisjoint;
using inverse::EvaluationPrior;
using inverse::ModelOrder;
using inverse::SubjectDisjointOptions;
namespace {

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
  // --estimates FILE: every held-out image's estimate as CSV (for confusion
  // and per-category breakdowns, scripts/eval-unseen.sh).
  std::string estimates;
  // --mixture-evidence: the category prior's component chosen by its
  // marginal likelihood (EstimatorOptions::mixture_decision kEvidence).
  bool mixture_evidence = false;
};

int RunEvaluate(const EvaluateOptions& o) {
  if (o.category_pep_offsets && o.prior != "categories") {
    std::cerr << "padface db evaluate: --category-pep-offsets needs --prior categories\n";
    return kExitUsage;
  }
  if (o.mixture_evidence && o.prior != "categories") {
    std::cerr << "padface db evaluate: --mixture-evidence needs --prior categories\n";
    return kExitUsage;
  }
  if (o.mixture_evidence && !o.joint.empty()) {
    std::cerr << "padface db evaluate: --mixture-evidence and --joint exclude each other (the "
                 "joint read fits one category per hypothesis, so there is no component to "
                 "choose)\n";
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
  auto ridge = database::ParseRidgeCandidates(o.ridge);
  if (!ridge) {
    std::cerr << "padface db evaluate: " << ridge.error().message << "\n";
    return kExitUsage;
  }
  SubjectDisjointOptions eo;
  eo.ridge_candidates = *ridge;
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
  inverse::EstimatorOptions estimator_options;
  if (o.mixture_evidence) estimator_options.mixture_decision = inverse::MixtureDecision::kEvidence;
  auto result = EvaluateSubjectDisjoint(*samples, obs, o.order == 1 ? ModelOrder::kLinear : ModelOrder::kQuadratic,
                                        estimator_options, eo);
  if (!result) {
    std::cerr << "padface db evaluate: " << result.error().message << "\n";
    return kExitFailure;
  }
  if (!o.estimates.empty()) {
    if (Status st = WriteFileAtomic(o.estimates, database::EstimatesCsv(*samples, *result)); !st) {
      std::cerr << "padface db evaluate: --estimates: " << st.error().message << "\n";
      return kExitFailure;
    }
  }
  fmt::print("{}", database::EvaluationReportMarkdown(
                       *result, {o.db, samples->size(), o.observed, left_out, ridge->size()}));
  return kExitOk;
}

}  // namespace

void AddDbEvaluateCommand(CLI::App* db, int* rc) {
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
      ->check(FiniteNonNegative());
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
      ->check(FiniteIn(0.01, 100.0));
  evaluate->add_flag("--mixture-evidence", e->mixture_evidence, kMixtureEvidenceHelp);
  RefuseInputs(evaluate->add_option("--estimates", e->estimates,
                                    "also write every held-out image's estimate to this CSV "
                                    "(image, subject, expression, label PAD, estimated PAD, "
                                    "sigmas, nearest category; with --prior categories also "
                                    "residual_rms, the winner and every component's score_K "
                                    "and evidence_K)"),
               evaluate);
  evaluate->callback([e, rc] { *rc = RunEvaluate(*e); });
}

}  // namespace padface::app
