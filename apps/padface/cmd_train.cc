// padface train DB.csv -o MODEL.json [--report REPORT.md]: the PAD -> PEP
// model (Eq. 3) with the paper's protocol (section 6.1) and its Table 7.
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include <fmt/core.h>

#include "commands.h"
#include "output_options.h"
#include "padface/core/io.h"
#include "padface/inverse/protocol.h"

namespace padface::app {
using inverse::CorrelationStats;
using inverse::MeanIgnoringNan;
using inverse::ModelOrder;
using inverse::PadPepSample;
using inverse::PaperSplit;
using inverse::ProtocolResult;
using inverse::ReadPadPepSamples;
using inverse::SplitOptions;
using inverse::TrainWithPaperProtocol;
namespace {

// The paper's Table 7 (validation min / max / avg over k = 10, and test).
struct PaperRow {
  const char* code;
  double min, max, avg, test;
};
constexpr PaperRow kPaperTable7[] = {
    {"1.1L", 0.56, 0.88, 0.77, 0.74}, {"1.1R", 0.52, 0.86, 0.77, 0.77},
    {"1.2L", 0.13, 0.82, 0.43, 0.51}, {"1.2R", 0.13, 0.64, 0.44, 0.62},
    {"1.3L", 0.63, 0.89, 0.79, 0.80}, {"1.3R", 0.56, 0.91, 0.77, 0.82},
    {"2.1L", 0.53, 0.84, 0.75, 0.60}, {"2.1R", 0.51, 0.85, 0.76, 0.62},
    {"3.1", 0.36, 0.89, 0.65, 0.52},  {"3.2", 0.24, 0.93, 0.71, 0.75},
    {"3.4", 0.06, 0.77, 0.52, 0.78},  {"4.1", 0.36, 0.83, 0.57, 0.66},
};
constexpr double kPaperAvg[4] = {0.38, 0.84, 0.66, 0.69};

struct TrainOptions {
  std::string db;
  std::string output;
  std::string report;
  int order = 2;
  SplitOptions split;
  bool category_pep_offsets = false;
};

std::string Num(double v) { return std::isnan(v) ? "n/a" : fmt::format("{:.2f}", v); }

const PaperRow* PaperRowFor(PepId id) {
  for (const PaperRow& r : kPaperTable7) {
    if (Info(id).code == r.code) return &r;
  }
  return nullptr;
}

// Averages of min / max / avg / test over a set of PEPs.
std::array<double, 4> Averages(const ProtocolResult& r, bool paper_peps) {
  std::array<std::vector<double>, 4> v;
  for (const PepInfo& p : PepTable()) {
    if (p.extracted_in_paper != paper_peps) continue;
    const CorrelationStats& s = r.per_pep[Index(p.id)];
    v[0].push_back(s.min);
    v[1].push_back(s.max);
    v[2].push_back(s.avg);
    v[3].push_back(s.test);
  }
  return {MeanIgnoringNan(v[0]), MeanIgnoringNan(v[1]), MeanIgnoringNan(v[2]),
          MeanIgnoringNan(v[3])};
}

std::string Report(const TrainOptions& o, const std::vector<PadPepSample>& samples,
                   const PaperSplit& split, const ProtocolResult& main_result,
                   const ProtocolResult& other) {
  std::ostringstream md;
  md << fmt::format("# PAD -> PEP model: the paper's Table 7 protocol\n\n");
  md << fmt::format(
      "Database `{}`: {} images. Test set: {} images ({} per subject, different expressions), "
      "drawn with seed {}; the other {} in {} folds, each covering every subject. Model order "
      "{} (Eq. 3). Fold model with the average performance: fold {}.\n\n",
      o.db, samples.size(), split.test.size(), o.split.test_per_subject, o.split.seed,
      samples.size() - split.test.size(), split.folds.size(), o.order,
      main_result.selected_fold + 1);
  md << "| PEP | paper min | paper max | paper avg | paper test | ours min | ours max | ours avg | "
        "ours test |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const PepInfo& p : PepTable()) {
    if (!p.extracted_in_paper) continue;
    const PaperRow* pr = PaperRowFor(p.id);
    const CorrelationStats& s = main_result.per_pep[Index(p.id)];
    md << fmt::format("| {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {} | {} | {} | {} |\n", p.code,
                      pr->min, pr->max, pr->avg, pr->test, Num(s.min), Num(s.max), Num(s.avg),
                      Num(s.test));
  }
  const auto a = Averages(main_result, true);
  md << fmt::format(
      "| **Average (paper's 12)** | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {} | {} | {} | {} |\n\n",
      kPaperAvg[0], kPaperAvg[1], kPaperAvg[2], kPaperAvg[3], Num(a[0]), Num(a[1]), Num(a[2]),
      Num(a[3]));
  md << "The PEPs the paper did not extract:\n\n| PEP | min | max | avg | test |\n|---|---|---|---|---|\n";
  for (const PepInfo& p : PepTable()) {
    if (p.extracted_in_paper) continue;
    const CorrelationStats& s = main_result.per_pep[Index(p.id)];
    md << fmt::format("| {} | {} | {} | {} | {} |\n", p.code, Num(s.min), Num(s.max), Num(s.avg),
                      Num(s.test));
  }
  const auto b = Averages(main_result, false);
  md << fmt::format("| **Average (other 6)** | {} | {} | {} | {} |\n\n", Num(b[0]), Num(b[1]),
                    Num(b[2]), Num(b[3]));
  const auto oa = Averages(other, true);
  const int other_order = other.order == ModelOrder::kLinear ? 1 : 2;
  md << fmt::format(
      "First- vs second-order model (paper's 12 PEPs, same split): order {} validation avg {}, "
      "test {}; order {} validation avg {}, test {}. The {}-order model fits better on "
      "validation.\n\n",
      o.order, Num(a[2]), Num(a[3]), other_order, Num(oa[2]), Num(oa[3]),
      (a[2] >= oa[2]) == (o.order == 2) ? "second" : "first");
  md << "Test images:";
  for (size_t i : split.test) md << " " << samples[i].name;
  md << "\n";
  return md.str();
}

int RunTrain(const TrainOptions& o) {
  auto samples = ReadPadPepSamples(o.db);
  if (!samples) {
    std::cerr << "padface train: " << samples.error().message << "\n";
    return kExitFailure;
  }
  const ModelOrder order = o.order == 1 ? ModelOrder::kLinear : ModelOrder::kQuadratic;
  auto trained = TrainWithPaperProtocol(*samples, order, o.split, 0.0, {}, o.category_pep_offsets);
  if (!trained) {
    std::cerr << "padface train: " << o.db << ": " << trained.error().message << "\n";
    return kExitFailure;
  }
  PadPepModel* model = &trained->model;
  model->description = fmt::format(
      "trained by 'padface train {} --order {} --seed {}{}' on {} images (all of them); "
      "residual_sd from {}-fold validation",
      o.db, o.order, o.split.seed, o.category_pep_offsets ? " --category-pep-offsets" : "",
      samples->size(), o.split.folds);
  const std::string report = Report(o, *samples, trained->split, trained->main, trained->other_order);
  if (!o.report.empty()) {
    if (Status s = WriteFileAtomic(o.report, report); !s) {
      std::cerr << "padface train: " << s.error().message << "\n";
      return kExitFailure;
    }
  }
  if (Status s = WriteFileAtomic(o.output, ToJson(*model)); !s) {
    std::cerr << "padface train: " << s.error().message << "\n";
    return kExitFailure;
  }
  std::cout << report;
  std::cout << "\nmodel -> " << o.output << (o.report.empty() ? "" : ", report -> " + o.report)
            << "\n";
  return kExitOk;
}

}  // namespace

void AddTrainCommand(CLI::App& app, int* rc) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* sub = app.add_subcommand(
      "train", "train the PAD -> PEP model on a database with the paper's protocol (Table 7)");
  sub->add_option("db", o->db, "database CSV (subject, expression, P, A, D, 1.1L ... 4.2)")
      ->required();
  RefuseInputs(sub->add_option("-o,--output", o->output, "model file to write"), sub)->required();
  RefuseInputs(sub->add_option("--report", o->report, "Markdown report with Table 7 beside the paper's"),
               sub);
  sub->add_option("--order", o->order, "1 (linear) or 2 (quadratic, the paper's)")
      ->capture_default_str()
      ->check(CLI::IsMember({1, 2}));
  sub->add_option("--seed", o->split.seed, "seed of the test set and folds")->capture_default_str();
  sub->add_option("--folds", o->split.folds, "validation folds")->capture_default_str()
      ->check(CLI::Range(2, 100));
  sub->add_option("--test-per-subject", o->split.test_per_subject,
                  "test images per subject, each a different expression")
      ->capture_default_str()
      ->check(CLI::Range(0, 10));
  sub->add_flag("--category-pep-offsets", o->category_pep_offsets,
                "give each category of the category prior its mean PEP residual (the inverse "
                "under that category explains the PEPs as f(PAD) + offset)");
  sub->callback([o, rc] { *rc = RunTrain(*o); });
}

}  // namespace padface::app
