// padface db ...: the pseudo expression database. `db cluster` reproduces the
// paper's Table 4 (k-means, k = 7, on the PEP vectors).
#include <algorithm>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include <fmt/core.h>

#include "commands.h"
#include "padface/inverse/fit.h"
#include "padface/inverse/kmeans.h"
#include "padface/inverse/pad_labels.h"

namespace padface::app {
namespace {

// The paper's Table 4 column order and purity (131/213).
constexpr const char* kTable4Columns[] = {"HAP", "SUR", "ANG", "NEU", "SAD", "FEAR", "DIS"};
constexpr double kPaperPurity = 131.0 / 213.0;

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
  std::vector<PepId> peps;
  if (o.peps == "paper") {
    peps = PaperPeps();
  } else {
    for (const PepInfo& p : PepTable()) peps.push_back(p.id);
  }
  std::vector<std::vector<double>> points;
  std::vector<std::string> labels;
  for (const PadPepSample& s : *samples) {
    auto c = CanonicalCategory(s.label);
    if (!c) {
      std::cerr << "padface db cluster: " << o.db << ": image " << s.name << ": "
                << c.error().message << "\n";
      return kExitFailure;
    }
    labels.push_back(*c);
    std::vector<double> v;
    for (PepId id : peps) v.push_back(s.peps[id]);
    points.push_back(v);
  }
  auto km = KMeans(points, o.kmeans);
  if (!km) {
    std::cerr << "padface db cluster: " << km.error().message << "\n";
    return kExitFailure;
  }
  // counts[cluster][column]
  const int k = o.kmeans.k;
  std::vector<std::array<int, 7>> counts(k, std::array<int, 7>{});
  for (size_t i = 0; i < labels.size(); ++i) {
    const int col = static_cast<int>(
        std::find(std::begin(kTable4Columns), std::end(kTable4Columns), labels[i]) -
        std::begin(kTable4Columns));
    counts[km->assignment[i]][col]++;
  }
  // Order clusters by their majority column, then by size (readability only).
  std::vector<int> order(k);
  for (int c = 0; c < k; ++c) order[c] = c;
  auto majority = [&](int c) {
    return static_cast<int>(std::max_element(counts[c].begin(), counts[c].end()) - counts[c].begin());
  };
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return majority(x) < majority(y); });
  fmt::print("k-means, k = {}, on {} PEPs ({}) of {} images; seed {}, best of {} restarts\n\n", k,
             peps.size(), o.peps, labels.size(), o.kmeans.seed, o.kmeans.restarts);
  fmt::print("| cluster |");
  for (const char* c : kTable4Columns) fmt::print(" {} |", c);
  fmt::print(" Total |\n|---|---|---|---|---|---|---|---|---|\n");
  std::array<int, 7> col_total{};
  for (int r = 0; r < k; ++r) {
    const int c = order[r];
    int total = 0;
    fmt::print("| C{} |", r + 1);
    for (int j = 0; j < 7; ++j) {
      fmt::print(" {} |", counts[c][j]);
      total += counts[c][j];
      col_total[j] += counts[c][j];
    }
    fmt::print(" {} |\n", total);
  }
  fmt::print("| Total |");
  for (int j = 0; j < 7; ++j) fmt::print(" {} |", col_total[j]);
  fmt::print(" {} |\n\n", labels.size());
  const double purity = Purity(km->assignment, labels);
  fmt::print("purity {:.3f} ({} of {}); the paper's Table 4: {:.3f} (131 of 213)\n", purity,
             static_cast<int>(std::lround(purity * labels.size())), labels.size(), kPaperPurity);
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
}

}  // namespace padface::app
