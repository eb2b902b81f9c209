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

Expected<size_t> WriteJointHypotheses(const DbBuildResult& db, const std::string& prefix) {
  if (db.records.empty()) return size_t{0};
  std::string weights = "image,category,log_posterior\n";
  const size_t n = db.records.front().hypotheses.size();
  for (size_t h = 0; h < n; ++h) {
    DbBuildResult one = db;
    for (DbRecord& r : one.records) {
      r.measurement = r.hypotheses[h].measurement;
      weights += fmt::format("{},{},{:.6f}\n", CsvField(r.entry.name), r.hypotheses[h].category,
                             r.hypotheses[h].log_posterior);
    }
    const std::string path = prefix + "." + db.records.front().hypotheses[h].category + ".csv";
    if (Status s = WriteFileAtomic(path, FormatDatabaseCsv(one)); !s) return s.error();
  }
  if (Status s = WriteFileAtomic(prefix + ".weights.csv", weights); !s) return s.error();
  return n;
}

Expected<std::vector<double>> ParseRidgeCandidates(const std::string& text) {
  static constexpr double kRidgeGrid[] = {0.0, 0.003, 0.01, 0.03, 0.1, 0.3};
  std::vector<double> ridge;
  if (text == "auto") return std::vector<double>(std::begin(kRidgeGrid), std::end(kRidgeGrid));
  if (text.empty()) return ridge;
  for (const std::string& t : SplitTrim(text, ',')) {
    auto v = ParseDouble(t);
    if (!v || !(*v >= 0.0) || !std::isfinite(*v)) return Error{"--ridge: '" + t + "' is not a number >= 0"};
    ridge.push_back(*v);
  }
  return ridge;
}

namespace {
// One number of the estimates CSV: six decimals, or an empty cell where
// there is none (no PEP used, no covariance).
std::string Cell(double v) { return std::isfinite(v) ? fmt::format("{:.6f}", v) : std::string(); }
}  // namespace

std::string EstimatesCsv(const std::vector<inverse::PadPepSample>& samples,
                         const inverse::SubjectDisjointResult& result) {
  std::vector<std::string> names;
  for (const inverse::HeldOutEstimate& h : result.estimates) {
    if (!h.component_categories.empty()) {
      names = h.component_categories;
      break;
    }
  }
  std::string out = "image,subject,expression,label_P,label_A,label_D,P,A,D,sigma_P,sigma_A,sigma_D,nearest,residual_rms";
  if (!names.empty()) out += ",winner";
  for (const std::string& n : names) out += ",score_" + n + ",evidence_" + n;
  out += "\n";
  for (const inverse::HeldOutEstimate& h : result.estimates) {
    const inverse::PadPepSample& s = samples[h.sample];
    const inverse::PadEstimate& e = h.estimate;
    out += fmt::format("{},{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{},{}", s.name,
                       s.subject, s.label, s.pad.p, s.pad.a, s.pad.d, e.pad.p, e.pad.a, e.pad.d,
                       e.sigma.p, e.sigma.a, e.sigma.d, h.nearest_category, Cell(e.residual_rms));
    if (!names.empty()) {
      out += "," + (h.winner < h.component_categories.size() ? h.component_categories[h.winner] : std::string());
    }
    for (const std::string& n : names) {
      const auto at = std::find(h.component_categories.begin(), h.component_categories.end(), n);
      if (at == h.component_categories.end()) {
        out += ",,";
        continue;
      }
      const inverse::MixtureComponentEstimate& c = h.components[at - h.component_categories.begin()];
      out += "," + Cell(c.score) + "," + Cell(c.evidence);
    }
    out += "\n";
  }
  return out;
}

std::string EvaluationReportMarkdown(const inverse::SubjectDisjointResult& result,
                                     const EvaluationReportInputs& in) {
  // The paper's perceptual PAD correlations (section 6.2), for comparison.
  static constexpr double kPaperPerceptual[3] = {0.89, 0.68, 0.70};
  std::string out = fmt::format(
      "Subject-disjoint inverse on {} ({} images): train on the other subjects, estimate "
      "each held-out subject's PAD from its PEPs{}.\n\n",
      in.db, in.images,
      in.observed.empty() ? std::string()
                          : fmt::format(" as measured in {} ({} images not in it left out)",
                                        in.observed, in.left_out));
  const auto row = [&](const char* what, const std::array<double, 3>& v, double scale,
                       const char* cell) {
    out += fmt::format("| {} |", what);
    for (double x : v) out += fmt::format(fmt::runtime(cell), scale * x);
    out += "\n";
  };
  out += "| | P | A | D |\n|---|---|---|---|\n";
  row("correlation, estimated vs labelled PAD", result.correlation, 1, " {:.2f} |");
  row("paper: perceived vs intended PAD (section 6.2)",
      {kPaperPerceptual[0], kPaperPerceptual[1], kPaperPerceptual[2]}, 1, " {:.2f} |");
  row("labels inside +-1 sigma", result.within_1sigma, 100, " {:.0f}% |");
  row("labels inside +-2 sigma", result.within_2sigma, 100, " {:.0f}% |");
  out += fmt::format("\nnearest-category accuracy over the 7 expressions: {:.1f}%\n\n",
                     100 * result.category_accuracy);
  if (in.ridge_candidates > 0) {
    out += fmt::format("ridge on the quadratic coefficients, per held-out subject{}:",
                       in.ridge_candidates > 1 ? " (nested choice)" : "");
    for (const auto& [subject, r] : result.ridge_by_subject) out += fmt::format(" {} {:g}", subject, r);
    out += "\n\n";
  }
  static const char* kCats[] = {"ANG", "DIS", "FEAR", "HAP", "NEU", "SAD", "SUR"};
  out += "| intended \\ estimated |";
  for (const char* c : kCats) out += fmt::format(" {} |", c);
  out += "\n|---|---|---|---|---|---|---|---|\n";
  for (int a = 0; a < 7; ++a) {
    out += fmt::format("| {} |", kCats[a]);
    for (int b = 0; b < 7; ++b) out += fmt::format(" {} |", result.confusion[a][b]);
    out += "\n";
  }
  return out;
}

}  // namespace padface::database
