// padface estimate --peps FILE.csv [-o OUT.csv]: PAD from rows of observed
// PEPs (the inverse of the PAD -> PEP model), one PAD row per PEP row.
//
// Input: the format of padface/inverse/pep_rows.h (optional frame, timestamp,
// tracking_ok; the PEP codes 1.1L ... 4.2, empty cell or absent column =
// missing; optional conf_<code> in [0, 1]; other per-frame columns (the
// output of track or analyze) read past; a column outside the per-frame
// schema refused unless --ignore-extra-columns).
// Output CSV, one row per input row: runtime::EstimateRowsCsv
// (padface/runtime/estimate_rows.h). Without --temporal every row is
// estimated on its own (rows may be unrelated); with --temporal the rows are
// one clip in time order and the temporal prior links them. The whole input is checked before anything is written, and the
// output file is written atomically: on failure nothing is written.
// The PAD prior is by default the model's category prior, as in analyze,
// replay and live (the weak prior toward neutral for a model without one).
#include <fmt/core.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "commands.h"
#include "pipeline_flags.h"
#include "model_options.h"
#include "number_options.h"
#include "padface/core/csv.h"
#include "padface/core/frame_columns.h"
#include "padface/core/emotion_words.h"
#include "padface/core/io.h"
#include "padface/inverse/estimator.h"
#include "padface/inverse/pep_rows.h"
#include "padface/runtime/estimate_rows.h"

namespace padface::app {
using inverse::CategoryFilterOptions;
using inverse::PadFilterOptions;
using inverse::ParsePepRows;
using inverse::PriorKind;
namespace {

struct EstimateOptions {
  std::string peps;
  std::string output;
  bool temporal = false;
  double fps = 30.0;
  double drift = PadFilterOptions{}.drift_sd_per_sqrt_s;
  std::string vocabulary = "paper";
  std::optional<PriorKind> prior;    // --prior; unset: categories when the model has them
  CategoryFilterOptions categories;  // --temporal with --prior categories
  bool ignore_extra_columns = false;
  bool category_pep_offsets = false;     // --category-pep-offsets: on for every row
  bool no_category_pep_offsets = false;  // --no-category-pep-offsets: off for every row
  bool mixture_evidence = false;         // --mixture-evidence (EstimatorOptions::mixture_decision)
  ModelPaths models;
};

int RunEstimate(const EstimateOptions& o) {
  // Checked before any file is read, as `db evaluate` does.
  if (o.category_pep_offsets && o.no_category_pep_offsets) {
    std::cerr << "padface estimate: --category-pep-offsets and --no-category-pep-offsets exclude "
                 "each other\n";
    return kExitUsage;
  }
  if (o.category_pep_offsets && o.prior == PriorKind::kNeutral) {
    std::cerr << "padface estimate: --category-pep-offsets needs --prior categories\n";
    return kExitUsage;
  }
  const auto vocab = VocabularyFromName(o.vocabulary);
  if (!vocab) {
    std::cerr << "padface estimate: --vocabulary: unknown '" << o.vocabulary
              << "' (paper, rm or jaffe)\n";
    return kExitUsage;
  }
  if (Status st = CheckOutputNotInput(o.output, "-o", {o.peps, o.models.pad_pep}); !st) {
    std::cerr << "padface estimate: " << st.error().message << "\n";
    return kExitUsage;
  }
  auto model = LoadPadPep(o.models);
  if (!model) {
    std::cerr << "padface estimate: " << model.error().message << "\n";
    return kExitFailure;
  }
  const PriorKind prior =
      o.prior ? *o.prior : model->category_prior.empty() ? PriorKind::kNeutral : PriorKind::kCategories;
  if (o.category_pep_offsets && prior != PriorKind::kCategories) {
    std::cerr << "padface estimate: --category-pep-offsets needs a model with a category prior ("
              << (o.models.pad_pep.empty() ? "the shipped one" : o.models.pad_pep) << " has none)\n";
    return kExitUsage;
  }
  if (o.mixture_evidence && prior != PriorKind::kCategories) {
    std::cerr << "padface estimate: --mixture-evidence needs --prior categories (and a model with "
                 "a category prior)\n";
    return kExitUsage;
  }
  auto table = CsvTable::Load(o.peps);
  if (!table) {
    std::cerr << "padface estimate: " << table.error().message << "\n";
    return kExitFailure;
  }
  auto rows = ParsePepRows(*table, o.ignore_extra_columns);
  if (!rows) {
    // (The correlated-noise columns' message names the flag itself.)
    const bool unknown_column = !o.ignore_extra_columns && !CheckFrameColumns(*table, false).ok() &&
                                rows.error().message.find("--ignore-extra-columns") == std::string::npos;
    std::cerr << "padface estimate: " << rows.error().message
              << (unknown_column ? " (--ignore-extra-columns reads past it)" : "") << "\n";
    return kExitFailure;
  }
  runtime::EstimateRowsOptions ro;
  ro.estimator.vocabulary = *vocab;
  ro.estimator.prior = prior;
  if (o.mixture_evidence) ro.estimator.mixture_decision = inverse::MixtureDecision::kEvidence;
  ro.filter.temporal = o.temporal;
  ro.filter.drift_sd_per_sqrt_s = o.drift;
  ro.filter.categories = o.categories;
  ro.fps = o.fps;
  if (o.category_pep_offsets || o.no_category_pep_offsets)
    ro.category_pep_offsets = o.category_pep_offsets;
  auto out = runtime::EstimateRowsCsv(*rows, o.peps, *model, ro);
  if (!out) {
    std::cerr << "padface estimate: " << out.error().message << "\n";
    return kExitFailure;
  }
  Status s = WriteFileAtomic(o.output.empty() ? "-" : o.output, *out);
  if (!s) {
    std::cerr << "padface estimate: " << s.error().message << "\n";
    return kExitFailure;
  }
  if (!o.output.empty() && o.output != "-")
    std::cerr << fmt::format("padface estimate: {} rows -> {}\n", rows->rows.size(), o.output);
  return kExitOk;
}

}  // namespace

void AddEstimateCommand(CLI::App& app, int* rc) {
  auto opts = std::make_shared<EstimateOptions>();
  CLI::App* sub = app.add_subcommand(
      "estimate", "the inverse: PAD (with sigmas, fit residual, nearest word) from rows of PEPs");
  sub->add_option("--peps", opts->peps,
                  "CSV of PEP rows: optional frame, timestamp (s), tracking_ok; PEP columns "
                  "1.1L ... 4.2 (empty = missing); optional conf_1.1L ... in [0, 1]")
      ->required();
  sub->add_option("-o,--output", opts->output, "CSV to write (default: standard output)");
  sub->add_flag("--ignore-extra-columns", opts->ignore_extra_columns,
                "read past columns outside the per-frame schema (README, Per-frame columns) "
                "instead of refusing the file");
  sub->add_flag("--temporal", opts->temporal,
                "rows are one clip in time order: apply the temporal prior");
  sub->add_option("--fps", opts->fps, "frame rate for timestamps when the input has none")
      ->capture_default_str()
      ->check(FinitePositive());
  sub->add_option("--drift", opts->drift,
                  "temporal prior: PAD drift sd per sqrt(second); larger = more responsive")
      ->capture_default_str()
      ->check(FinitePositive());
  AddCategoryFilterFlags(sub, &opts->categories, "--temporal --prior categories");
  sub->add_option("--vocabulary", opts->vocabulary, "nearest word from: paper, rm, jaffe")
      ->capture_default_str();
  sub->add_option_function<std::string>(
         "--prior",
         [opts](const std::string& name) {
           opts->prior = name == "categories" ? PriorKind::kCategories : PriorKind::kNeutral;
         },
         "PAD prior: neutral (weak, toward neutral) or categories (the model's category prior: "
         "one Gaussian per expression category of its training labels); default: categories "
         "when the model has a category prior (as analyze, replay and live), else neutral")
      ->check(CLI::IsMember({"neutral", "categories"}));
  sub->add_flag("--category-pep-offsets", opts->category_pep_offsets,
                "--prior categories: use the model's category PEP offsets on every row (default: "
                "where the rows' neutral_mode column says 'given', none without that column)");
  sub->add_flag("--no-category-pep-offsets", opts->no_category_pep_offsets,
                "--prior categories: never use the category PEP offsets");
  sub->add_flag("--mixture-evidence", opts->mixture_evidence, kMixtureEvidenceHelp);
  sub->add_option("--pad-pep", opts->models.pad_pep,
                  "PAD-to-PEP model file (default: the shipped models/pad_pep.json)");
  sub->callback([opts, rc] { *rc = RunEstimate(*opts); });
}

}  // namespace padface::app
