// padface db ...: the pseudo expression database. `db cluster` reproduces the
// paper's Table 4 (k-means, k = 7, on the PEP vectors); `db build` and `db
// evaluate` are in cmd_db_build.cc and cmd_db_evaluate.cc.
#include <iostream>
#include <memory>
#include <string>

#include <fmt/core.h>

#include "commands.h"
#include "output_options.h"
#include "number_options.h"
#include "model_options.h"
#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "padface/database/db_tools.h"
#include "padface/inverse/kmeans.h"
#include "padface/inverse/pep_rows.h"
#include "padface/inverse/template_calibration.h"

namespace padface::app {
using inverse::CalibrateTemplates;
using inverse::CalibrationOptions;
using inverse::KMeansOptions;
using inverse::ReadPadPepSamples;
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

  AddDbBuildCommand(db, rc);
  auto c = std::make_shared<CalibrateOptions>();
  CLI::App* calibrate = db->add_subcommand(
      "calibrate", "calibrate the PEP-to-FAP templates (fmax, alpha) from a database's observed FAPs");
  calibrate->add_option("db", c->db, "database CSV from 'padface db build'")->required();
  RefuseInputs(calibrate->add_option("-o,--output", c->output, "template file to write"), calibrate)->required();
  calibrate->add_option("--quantile", c->calibration.quantile,
                        "quantile of |key FAP| over expressive images that becomes |fmax|")
      ->capture_default_str()
      ->check(FiniteIn(0.5, 0.999));
  AddModelOptions(calibrate, &c->models);
  calibrate->callback([c, rc] { *rc = RunCalibrate(*c); });

  AddDbEvaluateCommand(db, rc);
}

}  // namespace padface::app
