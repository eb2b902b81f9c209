// padface fit ROWS.csv -o MODEL.json: least-squares PAD -> PEP model (Eq. 3)
// from any table of (PAD, PEP) rows.
#include <iostream>
#include <memory>
#include <string>

#include <fmt/core.h>

#include "commands.h"
#include "output_options.h"
#include "number_options.h"
#include "padface/core/io.h"
#include "padface/inverse/fit.h"

namespace padface::app {
using inverse::FitPadPepModel;
using inverse::ModelOrder;
using inverse::ReadPadPepSamples;
namespace {

struct FitOptions {
  std::string rows;
  std::string output;
  int order = 2;
  double min_residual_sd = 0.1;
  std::string description;
};

int RunFit(const FitOptions& o) {
  auto samples = ReadPadPepSamples(o.rows);
  if (!samples) {
    std::cerr << "padface fit: " << samples.error().message << "\n";
    return kExitFailure;
  }
  auto model = FitPadPepModel(*samples, o.order == 1 ? ModelOrder::kLinear : ModelOrder::kQuadratic,
                              o.min_residual_sd);
  if (!model) {
    std::cerr << "padface fit: " << o.rows << ": " << model.error().message << "\n";
    return kExitFailure;
  }
  model->description = o.description.empty()
                           ? fmt::format("fitted by 'padface fit' from {} ({} rows, order {})",
                                         o.rows, samples->size(), o.order)
                           : o.description;
  Status s = WriteFileAtomic(o.output, ToJson(*model));
  if (!s) {
    std::cerr << "padface fit: " << s.error().message << "\n";
    return kExitFailure;
  }
  fmt::print("fitted {} PEPs from {} rows (order {}) -> {}\n", kPepCount, samples->size(), o.order,
             o.output);
  fmt::print("{:<5} {:>12}\n", "PEP", "residual_sd");
  for (int i = 0; i < kPepCount; ++i) {
    fmt::print("{:<5} {:12.4f}\n", Info(PepAt(i)).code, model->by_pep[i].residual_sd);
  }
  return kExitOk;
}

}  // namespace

void AddFitCommand(CLI::App& app, int* rc) {
  auto opts = std::make_shared<FitOptions>();
  CLI::App* sub = app.add_subcommand(
      "fit", "fit the PAD -> PEP model (Eq. 3) by least squares from a CSV of PAD and PEP rows");
  sub->add_option("rows", opts->rows, "CSV with columns P, A, D and 1.1L ... 4.2")->required();
  RefuseInputs(sub->add_option("-o,--output", opts->output, "model file to write (JSON)"), sub)->required();
  sub->add_option("--order", opts->order, "1 (linear) or 2 (quadratic, the paper's)")
      ->capture_default_str()
      ->check(CLI::IsMember({1, 2}));
  sub->add_option("--min-residual-sd", opts->min_residual_sd,
                  "floor of each PEP's residual spread (its weight in the inverse)")
      ->capture_default_str()
      ->check(FinitePositive());
  sub->add_option("--description", opts->description, "description stored in the model file");
  sub->callback([opts, rc] { *rc = RunFit(*opts); });
}

}  // namespace padface::app
