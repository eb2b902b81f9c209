#include "padface/database/db_tools.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "padface/core/text.h"
#include "padface/database/database.h"
#include "padface/inverse/fit.h"
#include "padface/inverse/pep_rows.h"
#include "padface/tracking/stranger_model.h"

namespace padface::database {
using tracking::DefaultNeutralFacePrior;
using tracking::LoadStrangerNeutralModel;
using tracking::NeutralEstimator;
using tracking::ParseShapeSamplesCsv;
using tracking::ShapeSample;
using tracking::StrangerNeutralModel;
using tracking::StrangerTrainOptions;
using tracking::TrainStrangerNeutral;
using inverse::CanonicalCategory;
using inverse::KMeans;
using inverse::KMeansOptions;
using inverse::PadPepSample;
using inverse::ParsePepRows;
using inverse::PepRow;
using inverse::Purity;
using inverse::SamplesFromTable;

Expected<ClusterTable> ClusterByCategory(const std::vector<PadPepSample>& samples, bool all_peps,
                                         const KMeansOptions& kmeans, const std::string& db_name) {
  std::vector<PepId> peps;
  if (!all_peps) {
    peps = PaperPeps();
  } else {
    for (const PepInfo& p : PepTable()) peps.push_back(p.id);
  }
  std::vector<std::vector<double>> points;
  std::vector<std::string> labels;
  for (const PadPepSample& s : samples) {
    auto c = CanonicalCategory(s.label);
    if (!c) return Error{db_name + ": image " + s.name + ": " + c.error().message};
    labels.push_back(*c);
    std::vector<double> v;
    for (PepId id : peps) v.push_back(s.peps[id]);
    points.push_back(v);
  }
  auto km = KMeans(points, kmeans);
  if (!km) return km.error();
  // counts[cluster][column]
  const int k = kmeans.k;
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
    return static_cast<int>(std::max_element(counts[c].begin(), counts[c].end()) -
                            counts[c].begin());
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return majority(x) < majority(y); });
  ClusterTable t;
  t.k = k;
  t.peps = peps.size();
  t.images = labels.size();
  for (int r = 0; r < k; ++r) t.counts.push_back(counts[order[r]]);
  t.purity = Purity(km->assignment, labels);
  return t;
}

std::string ClusterTableMarkdown(const ClusterTable& t, const std::string& peps_name,
                                 const KMeansOptions& kmeans) {
  std::string out = fmt::format(
      "k-means, k = {}, on {} PEPs ({}) of {} images; seed {}, best of {} restarts\n\n", t.k,
      t.peps, peps_name, t.images, kmeans.seed, kmeans.restarts);
  out += "| cluster |";
  for (const char* c : kTable4Columns) out += fmt::format(" {} |", c);
  out += " Total |\n|---|---|---|---|---|---|---|---|---|\n";
  std::array<int, 7> col_total{};
  for (size_t r = 0; r < t.counts.size(); ++r) {
    int total = 0;
    out += fmt::format("| C{} |", r + 1);
    for (int j = 0; j < 7; ++j) {
      out += fmt::format(" {} |", t.counts[r][j]);
      total += t.counts[r][j];
      col_total[j] += t.counts[r][j];
    }
    out += fmt::format(" {} |\n", total);
  }
  out += "| Total |";
  for (int j = 0; j < 7; ++j) out += fmt::format(" {} |", col_total[j]);
  out += fmt::format(" {} |\n\n", t.images);
  out += fmt::format("purity {:.3f} ({} of {}); the paper's Table 4: {:.3f} (131 of 213)\n",
                     t.purity, static_cast<int>(std::lround(t.purity * t.images)), t.images,
                     kPaperTable4Purity);
  return out;
}

Expected<NeutralFactory> StrangerNeutralFactory(const std::string& spec, bool mixture,
                                                double mixture_strength, bool mirror) {
  using Factory = NeutralFactory;
  if (spec == "default") {
    return Factory([](const std::string&) -> Expected<NeutralEstimator> {
      return NeutralEstimator::DefaultStranger();
    });
  }
  if (spec == "old") {
    return Factory([](const std::string&) -> Expected<NeutralEstimator> {
      return NeutralEstimator::Stranger(DefaultNeutralFacePrior());
    });
  }
  if (spec.rfind("loso:", 0) == 0) {
    const std::string path = spec.substr(5);
    auto text = ReadFile(path);
    if (!text) return Error{"--stranger: " + text.error().message};
    auto shapes = ParseShapeSamplesCsv(*text, path);
    if (!shapes) return Error{"--stranger: " + shapes.error().message};
    auto cache = std::make_shared<std::map<std::string, std::shared_ptr<const StrangerNeutralModel>>>();
    auto all = std::make_shared<std::vector<ShapeSample>>(std::move(*shapes));
    StrangerTrainOptions train;
    train.category_mixture = mixture;
    train.mixture_strength = mixture_strength;
    train.mirror_average = mirror;
    return Factory([cache, all, path, train](const std::string& subject) -> Expected<NeutralEstimator> {
      auto it = cache->find(subject);
      if (it == cache->end()) {
        std::vector<ShapeSample> kept;
        for (const ShapeSample& s : *all)
          if (s.subject != subject) kept.push_back(s);
        if (kept.size() == all->size()) {
          return Error{"--stranger loso: subject " + subject + " is not in " + path +
                       " (nothing would be left out)"};
        }
        auto m = TrainStrangerNeutral(kept, train);
        if (!m) return Error{"--stranger loso: without " + subject + ": " + m.error().message};
        it = cache->emplace(subject, std::make_shared<StrangerNeutralModel>(std::move(*m))).first;
      }
      return NeutralEstimator::Learned(it->second);
    });
  }
  auto model = LoadStrangerNeutralModel(spec);
  if (!model) return Error{"--stranger: " + model.error().message};
  auto shared = std::make_shared<const StrangerNeutralModel>(std::move(*model));
  return Factory([shared](const std::string&) -> Expected<NeutralEstimator> {
    return NeutralEstimator::Learned(shared);
  });
}

std::string RejectedCsv(const std::vector<std::string>& rejected) {
  std::string text = "image,reason\n";
  for (const std::string& r : rejected) {
    const size_t colon = r.find(": ");
    text += CsvField(r.substr(0, colon)) + "," + CsvField(r.substr(colon + 2)) + "\n";
  }
  return text;
}

Expected<LoadedDatabase> LoadDatabaseCsv(const std::string& path) {
  auto table = CsvTable::Load(path);
  if (!table) return table.error();
  auto samples = SamplesFromTable(*table);
  if (!samples) return samples.error();
  auto rows = ParsePepRows(*table, /*allow_extra_columns=*/true);  // per-image columns
  if (!rows) return rows.error();
  LoadedDatabase db{std::move(*samples), {}};
  for (const PepRow& r : rows->rows) db.observations.push_back(r.observation);
  return db;
}

LoadedDatabase WithObservedPeps(const LoadedDatabase& db, const LoadedDatabase& observed,
                                size_t* left_out) {
  std::map<std::string, PepObservation> by_name;
  for (size_t i = 0; i < observed.samples.size(); ++i)
    by_name[observed.samples[i].name] = observed.observations[i];
  LoadedDatabase out;
  *left_out = 0;
  for (const PadPepSample& sm : db.samples) {
    auto it = by_name.find(sm.name);
    if (it == by_name.end()) {
      ++*left_out;
      continue;
    }
    out.samples.push_back(sm);
    out.observations.push_back(it->second);
  }
  return out;
}

Expected<std::vector<inverse::JointHypotheses>> LoadJointHypotheses(
    const std::string& prefix, const std::vector<PadPepSample>& samples) {
  const std::string weights = prefix + ".weights.csv";
  auto wt = CsvTable::Load(weights);
  if (!wt) return wt.error();
  auto ci = wt->Column("image"), cc = wt->Column("category"), cl = wt->Column("log_posterior");
  if (!ci || !cc || !cl) return Error{weights + ": expected columns image, category, log_posterior"};
  std::map<std::string, std::map<std::string, double>> logp;  // category -> image -> log posterior
  for (size_t r = 0; r < wt->rows(); ++r) {
    auto v = ParseDouble(wt->At(r, *cl));
    if (!v || !std::isfinite(*v))
      return Error{fmt::format("{}:{}: log_posterior: expected a finite number", weights, wt->LineOf(r))};
    logp[wt->At(r, *cc)][wt->At(r, *ci)] = *v;
  }
  if (logp.empty()) return Error{weights + ": no hypothesis rows (only a header)"};
  std::vector<inverse::JointHypotheses> out;
  for (const auto& [category, by_image] : logp) {
    auto hdb = LoadDatabaseCsv(prefix + "." + category + ".csv");
    if (!hdb) return hdb.error();
    std::map<std::string, PepObservation> by_name;
    for (size_t i = 0; i < hdb->samples.size(); ++i) by_name[hdb->samples[i].name] = hdb->observations[i];
    inverse::JointHypotheses j;
    auto canon = CanonicalCategory(category);
    j.category = canon ? *canon : category;
    for (const PadPepSample& sm : samples) {
      auto it = by_name.find(sm.name);
      auto lt = by_image.find(sm.name);
      if (it == by_name.end() || lt == by_image.end())
        return Error{"image " + sm.name + " has no " + category + " hypothesis"};
      j.observations.push_back(it->second);
      j.log_posterior.push_back(lt->second);
    }
    out.push_back(std::move(j));
  }
  return out;
}

}  // namespace padface::database
