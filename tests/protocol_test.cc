// PAD labelling rule, the paper's split and protocol, k-means and purity.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "padface/core/csv.h"
#include "padface/core/emotion_words.h"
#include "padface/inverse/evaluation.h"
#include "padface/inverse/kmeans.h"
#include "padface/inverse/pad_labels.h"
#include "padface/inverse/protocol.h"
#include "padface/synth/forward.h"
#include "test_support.h"

namespace padface {
using inverse::JointHypotheses;
using synth::PadToPeps;
using inverse::CanonicalCategory;
using inverse::CategoryPriorOf;
using inverse::ChooseQuadraticRidge;
using inverse::CorrelationStats;
using inverse::EvaluateSubjectDisjoint;
using inverse::EvaluationPrior;
using inverse::GradedPadLabels;
using inverse::KMeans;
using inverse::LabelGaussianPrior;
using inverse::LabelItem;
using inverse::LabelMixturePrior;
using inverse::MakePaperSplit;
using inverse::MeanIgnoringNan;
using inverse::ModelOrder;
using inverse::PadPepSample;
using inverse::PadPrior;
using inverse::PadPriorMixture;
using inverse::Purity;
using inverse::RunPaperProtocol;
using inverse::SplitOptions;
using inverse::SubjectDisjointOptions;
using inverse::TrainWithPaperProtocol;
using inverse::kRatedEmotionNames;
using inverse::kRatedEmotions;
namespace {

Pad Table6(const std::string& c) { return FindWord("jaffe:" + c)->pad; }

TEST(PadLabels, UnratedItemsGetTheCategoryPad) {
  auto labels = GradedPadLabels({{"HA", std::nullopt}, {"neutral", std::nullopt}}, {});
  ASSERT_TRUE(labels.ok());
  EXPECT_DOUBLE_EQ((*labels)[0].p, 0.63);
  EXPECT_DOUBLE_EQ((*labels)[1].d, -0.07);
}

TEST(PadLabels, RejectsUnknownCategoriesAndBadRatings) {
  EXPECT_FALSE(GradedPadLabels({{"XX", std::nullopt}}, {}).ok());
  std::array<double, kRatedEmotions> r = {1, 1, 1, 1, 1, 6};
  auto bad = GradedPadLabels({{"HA", r}}, {});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("1..5"), std::string::npos);
}

TEST(PadLabels, ImageRatedStronglyForTwoEmotionsLandsBetweenThem) {
  // Ten happy images rated like typical JAFFE happy faces, and one also rated
  // strongly for surprise.
  std::vector<LabelItem> items;
  const std::array<double, kRatedEmotions> typical = {4.5, 1.5, 1.5, 1.3, 1.3, 1.3};
  for (int i = 0; i < 10; ++i) items.push_back({"HA", typical});
  std::array<double, kRatedEmotions> mixed = typical;
  mixed[2] = 4.6;  // SUR
  items.push_back({"HA", mixed});
  auto labels = GradedPadLabels(items, {});
  ASSERT_TRUE(labels.ok());
  const Pad hap = Table6("HAP"), sur = Table6("SUR"), got = labels->back();
  // On the segment HAP-SUR: collinear and strictly between.
  double t = -1;
  for (int d = 0; d < 3; ++d) {
    const double td = (got[d] - hap[d]) / (sur[d] - hap[d]);
    if (t < 0) t = td;
    EXPECT_NEAR(td, t, 0.02) << "dimension " << d;
  }
  EXPECT_GT(t, 0.1);
  EXPECT_LT(t, 0.9);
  // The typical ones stay near the category PAD.
  EXPECT_LT(Distance((*labels)[0], hap), Distance(got, hap));
}

TEST(PadLabels, WeakerOwnEmotionMovesTowardNeutral) {
  std::vector<LabelItem> items = {{"SU", std::array<double, 6>{2, 2, 5, 2, 2, 2}},
                                  {"SU", std::array<double, 6>{2, 2, 3, 2, 2, 2}}};
  auto labels = GradedPadLabels(items, {});
  ASSERT_TRUE(labels.ok());
  const Pad neu = Table6("NEU");
  EXPECT_LT(Distance((*labels)[1], neu), Distance((*labels)[0], neu));
}

// The rule on the real JAFFE ratings: category means equal Table 6 and the
// neutral images stay near NEU. Figures are printed for the README.
TEST(PadLabels, JaffeCategoryMeansAndNeutralImages) {
  PADFACE_REQUIRE_DATA_PATH(csv_path, "jaffe/jaffe_labels_with_ratings60.csv");
  auto table = CsvTable::Load(csv_path);
  ASSERT_TRUE(table.ok()) << table.error().message;
  std::vector<LabelItem> items;
  std::vector<std::string> cats;
  for (size_t r = 0; r < table->rows(); ++r) {
    std::array<double, kRatedEmotions> ratings{};
    for (int k = 0; k < kRatedEmotions; ++k) {
      ratings[k] = std::stod(table->At(r, *table->Column(kRatedEmotionNames[k])));
    }
    items.push_back({table->At(r, *table->Column("expression")), ratings});
    cats.push_back(*CanonicalCategory(items.back().category));
  }
  ASSERT_EQ(items.size(), 213u);
  auto labels = GradedPadLabels(items, {});
  ASSERT_TRUE(labels.ok());
  std::map<std::string, std::array<double, 4>> acc;
  double neu_max = 0, neu_sum = 0;
  int neu_n = 0;
  for (size_t i = 0; i < items.size(); ++i) {
    auto& a = acc[cats[i]];
    for (int d = 0; d < 3; ++d) a[d] += (*labels)[i][d];
    a[3] += 1;
    if (cats[i] == "NEU") {
      const double dist = Distance((*labels)[i], Table6("NEU"));
      neu_max = std::max(neu_max, dist);
      neu_sum += dist;
      ++neu_n;
    }
  }
  for (const auto& [c, a] : acc) {
    const Pad mean{a[0] / a[3], a[1] / a[3], a[2] / a[3]};
    std::printf("label mean %-4s %s  (Table 6 %s)\n", c.c_str(), FormatPad(mean, 3).c_str(),
                FormatPad(Table6(c)).c_str());
    EXPECT_LT(Distance(mean, Table6(c)), 0.02) << c;
  }
  std::printf("neutral images: mean distance to NEU %.3f, max %.3f\n", neu_sum / neu_n, neu_max);
  EXPECT_LT(neu_sum / neu_n, 0.1);
  EXPECT_LT(neu_max, 0.2);
}

// A JAFFE-like synthetic database: 10 subjects x 7 expressions x 3 images,
// PEPs from a known quadratic model plus noise; labels spread `spread` (sd
// per dimension) about their category's Table 6 PAD.
std::vector<PadPepSample> SyntheticDatabase(const PadPepModel& truth, double noise, uint64_t seed,
                                            double spread = 0.15) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const char* cats[] = {"AN", "DI", "FE", "HA", "NE", "SA", "SU"};
  const char* words[] = {"ANG", "DIS", "FEAR", "HAP", "NEU", "SAD", "SUR"};
  std::vector<PadPepSample> out;
  for (int s = 0; s < 10; ++s) {
    for (int c = 0; c < 7; ++c) {
      for (int i = 0; i < 3; ++i) {
        PadPepSample x;
        x.subject = "S" + std::to_string(s);
        x.label = cats[c];
        x.name = x.subject + "." + x.label + std::to_string(i);
        const Pad base = Table6(words[c]);
        for (int d = 0; d < 3; ++d) x.pad[d] = std::clamp(base[d] + spread * g(rng), -1.0, 1.0);
        x.peps = PadToPeps(truth, x.pad);
        for (double& v : x.peps.values()) v += noise * g(rng);
        out.push_back(x);
      }
    }
  }
  return out;
}

PadPepModel RandomQuadraticModel(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  PadPepModel m;
  for (auto& c : m.by_pep) {
    for (int k = 0; k < 3; ++k) {
      c.a[k] = 0.5 * u(rng);
      c.b[k] = 0.8 * u(rng);
    }
    c.d = 0.1 * u(rng);
  }
  return m;
}

TEST(Protocol, SplitFollowsThePaper) {
  const auto samples = SyntheticDatabase(RandomQuadraticModel(1), 0.0, 2);
  auto split = MakePaperSplit(samples, {});
  ASSERT_TRUE(split.ok()) << split.error().message;
  ASSERT_EQ(split->test.size(), 20u);
  ASSERT_EQ(split->folds.size(), 10u);
  // Test set: 2 per subject, of different expressions.
  std::map<std::string, std::set<std::string>> test_labels;
  std::map<std::string, int> test_count;
  for (size_t i : split->test) {
    test_labels[samples[i].subject].insert(samples[i].label);
    test_count[samples[i].subject]++;
  }
  EXPECT_EQ(test_count.size(), 10u);
  for (const auto& [s, n] : test_count) {
    EXPECT_EQ(n, 2) << s;
    EXPECT_EQ(test_labels[s].size(), 2u) << s;
  }
  // Folds: every subject in every fold; no image in two sets; all covered.
  std::vector<int> seen(samples.size(), 0);
  for (size_t i : split->test) seen[i]++;
  for (const auto& f : split->folds) {
    std::set<std::string> subjects;
    for (size_t i : f) {
      seen[i]++;
      subjects.insert(samples[i].subject);
    }
    EXPECT_EQ(subjects.size(), 10u);
  }
  for (int c : seen) EXPECT_EQ(c, 1);
  // Reproducible from the seed; another seed draws another test set.
  EXPECT_EQ(split->test, MakePaperSplit(samples, {}).value().test);
  SplitOptions other;
  other.seed = 99;
  EXPECT_NE(split->test, MakePaperSplit(samples, other).value().test);
}

TEST(Protocol, SplitFailsWithTooFewExpressions) {
  auto samples = SyntheticDatabase(RandomQuadraticModel(1), 0.0, 2);
  for (auto& s : samples) {
    if (s.subject == "S3") s.label = "NE";
  }
  auto split = MakePaperSplit(samples, {});
  ASSERT_FALSE(split.ok());
  EXPECT_NE(split.error().message.find("S3"), std::string::npos);
}

TEST(Protocol, RecoversAKnownModelAndPrefersTheRightOrder) {
  const PadPepModel truth = RandomQuadraticModel(5);
  const auto samples = SyntheticDatabase(truth, 0.02, 6);
  auto split = MakePaperSplit(samples, {});
  ASSERT_TRUE(split.ok());
  auto quad = RunPaperProtocol(samples, *split, ModelOrder::kQuadratic, PaperPeps());
  auto lin = RunPaperProtocol(samples, *split, ModelOrder::kLinear, PaperPeps());
  ASSERT_TRUE(quad.ok() && lin.ok());
  std::vector<double> q, l;
  for (int p = 0; p < kPepCount; ++p) {
    const CorrelationStats& s = quad->per_pep[p];
    EXPECT_EQ(s.valid_folds, 10);
    EXPECT_LE(s.min, s.avg);
    EXPECT_LE(s.avg, s.max);
    q.push_back(s.avg);
    l.push_back(lin->per_pep[p].avg);
    // Validation residuals close to the noise level (0.02, plus clamping).
    EXPECT_LT(quad->validation_residual_sd[p], 0.05);
  }
  EXPECT_GT(MeanIgnoringNan(q), MeanIgnoringNan(l));
  EXPECT_GE(quad->selected_fold, 0);
  EXPECT_LT(quad->selected_fold, 10);
}

std::vector<PepObservation> FullConfidence(const std::vector<PadPepSample>& samples) {
  std::vector<PepObservation> out;
  for (const PadPepSample& s : samples) {
    PepObservation o;
    o.value = s.peps;
    for (double& c : o.confidence.values()) c = 1.0;
    out.push_back(o);
  }
  return out;
}

TEST(Protocol, NestedRidgeChoiceScoresEveryCandidateAndKeepsTheBest) {
  // A truly quadratic model with little noise: a strong ridge hurts.
  const auto samples = SyntheticDatabase(RandomQuadraticModel(5), 0.02, 6);
  const auto obs = FullConfidence(samples);
  auto choice = ChooseQuadraticRidge(samples, obs, ModelOrder::kQuadratic, {},
                                     EvaluationPrior::kNeutral, {10.0, 0.0});
  ASSERT_TRUE(choice.ok()) << choice.error().message;
  ASSERT_EQ(choice->scores.size(), 2u);
  EXPECT_GT(choice->scores[1], choice->scores[0]);
  EXPECT_EQ(choice->ridge, 0.0);
  EXPECT_GT(choice->scores[1], 0.8);  // mean correlation of the nested estimates
  // Bad inputs.
  const EvaluationPrior neutral = EvaluationPrior::kNeutral;
  EXPECT_FALSE(ChooseQuadraticRidge(samples, obs, ModelOrder::kQuadratic, {}, neutral, {}).ok());
  EXPECT_FALSE(ChooseQuadraticRidge(samples, obs, ModelOrder::kQuadratic, {}, neutral, {-1.0}).ok());
  std::vector<PadPepSample> two;
  for (const PadPepSample& s : samples) {
    if (s.subject == "S0" || s.subject == "S1") two.push_back(s);
  }
  EXPECT_FALSE(
      ChooseQuadraticRidge(two, FullConfidence(two), ModelOrder::kQuadratic, {}, neutral, {0.0}).ok());
  EXPECT_FALSE(
      ChooseQuadraticRidge(samples, FullConfidence(two), ModelOrder::kQuadratic, {}, neutral, {0.0})
          .ok());
}

TEST(Protocol, SubjectDisjointEvaluationWithARidgeOfZeroIsThePlainOne) {
  const auto samples = SyntheticDatabase(RandomQuadraticModel(5), 0.05, 7);
  const auto obs = FullConfidence(samples);
  SubjectDisjointOptions zero_ridge, unit_ridge;
  zero_ridge.ridge_candidates = {0.0};
  unit_ridge.ridge_candidates = {1.0};
  auto plain = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {});
  auto zero = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, zero_ridge);
  auto ridged = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, unit_ridge);
  ASSERT_TRUE(plain.ok() && zero.ok() && ridged.ok());
  ASSERT_EQ(plain->estimates.size(), zero->estimates.size());
  bool any_differs = false;
  for (size_t i = 0; i < plain->estimates.size(); ++i) {
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(plain->estimates[i].estimate.pad[d], zero->estimates[i].estimate.pad[d]) << i;
      any_differs = any_differs ||
                    plain->estimates[i].estimate.pad[d] != ridged->estimates[i].estimate.pad[d];
    }
  }
  EXPECT_TRUE(any_differs);
  EXPECT_EQ(zero->ridge_by_subject.size(), 10u);
  for (const auto& [subject, r] : ridged->ridge_by_subject) EXPECT_EQ(r, 1.0) << subject;
}

TEST(Protocol, LabelPriorsFromTheTrainingLabels) {
  const auto samples = SyntheticDatabase(RandomQuadraticModel(5), 0.02, 8);
  const PadPriorMixture mix = LabelMixturePrior(samples);
  ASSERT_EQ(mix.components.size(), 7u);  // AN DI FE HA NE SA SU, in label order
  ASSERT_EQ(mix.weights.size(), 7u);
  const char* words[] = {"ANG", "DIS", "FEAR", "HAP", "NEU", "SAD", "SUR"};
  for (int c = 0; c < 7; ++c) {
    EXPECT_NEAR(mix.weights[c], 1.0 / 7.0, 1e-12);
    // 30 labels per category drawn with sd 0.15 around the Table 6 point.
    EXPECT_LT(Distance(mix.components[c].mean, Table6(words[c])), 0.1) << words[c];
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::sqrt(mix.components[c].covariance(k, k)), 0.15, 0.06);
  }
  // One Gaussian over all labels: wider than any category.
  const PadPrior g = LabelGaussianPrior(samples);
  for (int k = 0; k < 3; ++k) EXPECT_GT(g.covariance(k, k), mix.components[0].covariance(k, k));
  // A label with a single sample: covariance 1e-4 I.
  std::vector<PadPepSample> one(samples.begin(), samples.begin() + 1);
  const PadPriorMixture single = LabelMixturePrior(one);
  ASSERT_EQ(single.components.size(), 1u);
  EXPECT_TRUE(single.components[0].covariance.isApprox(1e-4 * Eigen::Matrix3d::Identity()));
}

// padface train's model carries the category prior of all its samples and
// the misfit of estimates under it (measured like pad_misfit_sd).
TEST(Protocol, TrainingStoresTheCategoryPrior) {
  const auto samples = SyntheticDatabase(RandomQuadraticModel(5), 0.05, 7);
  auto trained = TrainWithPaperProtocol(samples, ModelOrder::kQuadratic, {});
  ASSERT_TRUE(trained.ok()) << trained.error().message;
  const PadPepModel& m = trained->model;
  const PadPriorMixture mix = LabelMixturePrior(samples);
  ASSERT_EQ(m.category_prior.size(), mix.components.size());
  for (size_t c = 0; c < mix.components.size(); ++c) {
    EXPECT_EQ(m.category_prior[c].weight, mix.weights[c]);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(m.category_prior[c].mean[k], mix.components[c].mean[k]);
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(m.category_prior_misfit_sd[k], 0.0);
    EXPECT_LT(m.category_prior_misfit_sd[k], 0.5);
  }
  EXPECT_NE(m.category_prior_misfit_sd, m.pad_misfit_sd);  // measured under its own prior
  std::printf("[figures] synthetic training: pad_misfit_sd %.3f %.3f %.3f, category prior misfit "
              "%.3f %.3f %.3f\n", m.pad_misfit_sd[0], m.pad_misfit_sd[1], m.pad_misfit_sd[2],
              m.category_prior_misfit_sd[0], m.category_prior_misfit_sd[1], m.category_prior_misfit_sd[2]);
  // Labels all at the box's corner give a mean exactly there (summed, then
  // divided once), so the model file written from them loads again.
  for (int count : {9, 11, 18, 21}) {
    std::vector<PadPepSample> corner(count);
    for (PadPepSample& s : corner) {
      s.label = "HA";
      s.pad = Pad{1.0, 1.0, -1.0};
    }
    const auto prior = CategoryPriorOf(corner);
    ASSERT_EQ(prior.size(), 1u);
    EXPECT_EQ(prior[0].mean, (std::array<double, 3>{1.0, 1.0, -1.0})) << count;
    PadPepModel with = DefaultPadPepModel();
    with.category_prior = prior;
    EXPECT_TRUE(ParsePadPepModel(ToJson(with), "corner.json").ok()) << count;
  }
  // Unlabelled samples: no category prior.
  auto unlabelled = samples;
  for (auto& s : unlabelled) s.label.clear();
  EXPECT_TRUE(CategoryPriorOf(unlabelled).empty());
}

TEST(Protocol, SubjectDisjointEvaluationUnderTheLabelMixturePrior) {
  const auto samples = SyntheticDatabase(RandomQuadraticModel(5), 0.05, 7);
  const auto obs = FullConfidence(samples);
  SubjectDisjointOptions mixture;
  mixture.prior = EvaluationPrior::kLabelMixture;
  auto plain = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {});
  auto mixed = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, mixture);
  ASSERT_TRUE(plain.ok() && mixed.ok());
  std::printf("[figures] synthetic subject-disjoint: neutral prior %.3f %.3f %.3f, %.1f%%; "
              "label mixture %.3f %.3f %.3f, %.1f%%\n",
              plain->correlation[0], plain->correlation[1], plain->correlation[2],
              100 * plain->category_accuracy, mixed->correlation[0], mixed->correlation[1],
              mixed->correlation[2], 100 * mixed->category_accuracy);
  // The labels cluster at the categories: the mixture prior classifies at
  // least as well as the weak neutral prior.
  EXPECT_GE(mixed->category_accuracy, plain->category_accuracy);
  for (int d = 0; d < 3; ++d) EXPECT_GT(mixed->correlation[d], 0.8);
}

// Category PEP offsets (TrainWithPaperProtocol's category_pep_offsets): two
// categories 0.11 apart in PAD (anger and disgust) whose faces differ in one
// PEP beyond what PAD drives (+-0.3 on 3.3) look the same to Eq. 3, so the
// category prior confuses them; with each category's mean residual as its
// PEP offset they are told apart, learned from the training subjects only.
TEST(Protocol, CategoryPepOffsetsSeparateCategoriesThatEq3CannotTellApart) {
  // Labels as tight about their category as JAFFE's (sd 0.03 to 0.1), and
  // PEPs driven by P alone, so that the PEPs of anger and disgust (both
  // P -0.59) differ only by their signature.
  PadPepModel truth = RandomQuadraticModel(5);
  for (auto& c : truth.by_pep) c.a[1] = c.a[2] = c.b[1] = c.b[2] = 0.0;
  auto samples = SyntheticDatabase(truth, 0.05, 7, 0.05);
  for (PadPepSample& s : samples) {
    if (s.label == "AN") s.peps[PepId::k3_3] += 0.3;
    if (s.label == "DI") s.peps[PepId::k3_3] -= 0.3;
  }
  const auto obs = FullConfidence(samples);
  SubjectDisjointOptions plain, offsets;
  plain.prior = offsets.prior = EvaluationPrior::kLabelMixture;
  offsets.category_pep_offsets = true;
  auto a = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, plain);
  auto b = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, offsets);
  ASSERT_TRUE(a.ok() && b.ok());
  const int right_a = a->confusion[0][0] + a->confusion[1][1];  // ANG, DIS rows
  const int right_b = b->confusion[0][0] + b->confusion[1][1];
  std::printf("[figures] synthetic ANG / DIS right of 60: %d without offsets, %d with; accuracy "
              "%.1f%% -> %.1f%%\n", right_a, right_b, 100 * a->category_accuracy,
              100 * b->category_accuracy);
  EXPECT_GT(right_b, right_a + 5);
  EXPECT_GE(right_b, 50);
  EXPECT_GE(b->category_accuracy, a->category_accuracy);
  // The shipped model's offsets are each category's mean residual, zero for
  // a PEP the categories do not move beyond Eq. 3 (the noise's mean: small).
  auto trained = TrainWithPaperProtocol(samples, ModelOrder::kQuadratic, {}, 0.0, {}, true);
  ASSERT_TRUE(trained.ok());
  for (const auto& c : trained->model.category_prior) {
    const double o = c.pep_offset[Index(PepId::k3_3)];
    if (c.category == "AN") EXPECT_GT(o, 0.1) << c.category;
    if (c.category == "DI") EXPECT_LT(o, -0.1) << c.category;
    EXPECT_LT(std::abs(c.pep_offset[Index(PepId::k4_1)]), 0.05) << c.category;
  }
  auto none = TrainWithPaperProtocol(samples, ModelOrder::kQuadratic, {});
  ASSERT_TRUE(none.ok());
  for (const auto& c : none->model.category_prior) {
    for (double v : c.pep_offset) EXPECT_EQ(v, 0.0);
  }
}

// The amplitude test (SubjectDisjointOptions::test_pep_scale): the held-out
// expression (the samples' own PEPs) scaled and clamped, whatever the
// observation adds to it kept; the same read as scaling the observations by
// hand; training untouched; a scale <= 0 or with the joint read refused.
TEST(Protocol, PepScaleReadsTheExpressionScaledAndKeepsTheNeutralsError) {
  const auto samples = SyntheticDatabase(RandomQuadraticModel(5), 0.05, 7);
  auto obs = FullConfidence(samples);
  for (size_t i = 0; i < obs.size(); ++i) obs[i].value[PepId::k1_1L] += 0.1 * ((i % 3) - 1.0);
  for (EvaluationPrior prior : {EvaluationPrior::kNeutral, EvaluationPrior::kLabelMixture}) {
    SubjectDisjointOptions plain, scaled;
    plain.prior = scaled.prior = prior;
    scaled.test_pep_scale = 1.7;
    std::vector<PepObservation> by_hand = obs;
    int clamped = 0;
    for (size_t i = 0; i < obs.size(); ++i) {
      for (int p = 0; p < kPepCount; ++p) {
        const double v = obs[i].value.values()[p] + 0.7 * samples[i].peps.values()[p];
        clamped += std::abs(v) > 1.0;
        by_hand[i].value.values()[p] = std::clamp(v, -1.0, 1.0);
      }
    }
    auto a = EvaluateSubjectDisjoint(samples, by_hand, ModelOrder::kQuadratic, {}, plain);
    auto b = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, scaled);
    auto c = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, plain);
    ASSERT_TRUE(a.ok() && b.ok() && c.ok());
    double moved = 0.0;
    for (size_t i = 0; i < samples.size(); ++i) {
      for (int d = 0; d < 3; ++d) {
        EXPECT_EQ(a->estimates[i].estimate.pad[d], b->estimates[i].estimate.pad[d]) << i;
        moved = std::max(moved, std::abs(b->estimates[i].estimate.pad[d] -
                                         c->estimates[i].estimate.pad[d]));
      }
    }
    EXPECT_GT(moved, 0.05);  // the scale changes the read
    EXPECT_GT(clamped, 0);   // and the clamp was exercised
  }
  SubjectDisjointOptions bad;
  bad.test_pep_scale = 0.0;
  EXPECT_FALSE(EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, bad).ok());
  bad.test_pep_scale = std::nan("");
  EXPECT_FALSE(EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, bad).ok());
  bad.test_pep_scale = 2.0;
  bad.prior = EvaluationPrior::kLabelMixture;
  bad.joint.push_back({"ANG", obs, std::vector<double>(samples.size(), 0.0)});
  auto refused = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("joint"), std::string::npos);
}

// The joint read (SubjectDisjointOptions::joint): with every category's
// hypothesis the image's own PEPs and no shape evidence, the best
// hypothesis is the category prior's hard assignment, so the PAD is the
// label-mixture estimate's; bad input is named.
TEST(Protocol, JointReadWithEqualHypothesesIsTheCategoryPriorRead) {
  const auto samples = SyntheticDatabase(RandomQuadraticModel(5), 0.05, 7);
  const auto obs = FullConfidence(samples);
  SubjectDisjointOptions mixture;
  mixture.prior = EvaluationPrior::kLabelMixture;
  SubjectDisjointOptions joint = mixture;
  for (const char* c : {"ANG", "DIS", "FEAR", "HAP", "NEU", "SAD", "SUR"}) {
    joint.joint.push_back({c, obs, std::vector<double>(samples.size(), 0.0)});
  }
  auto mixed = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, mixture);
  auto read = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, joint);
  ASSERT_TRUE(mixed.ok() && read.ok()) << (read.ok() ? "" : read.error().message);
  double worst = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    for (int d = 0; d < 3; ++d) {
      worst = std::max(worst, std::abs(read->estimates[i].estimate.pad[d] - mixed->estimates[i].estimate.pad[d]));
      EXPECT_GT(read->estimates[i].estimate.sigma[d], 0.0);
    }
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_EQ(read->category_accuracy, mixed->category_accuracy);
  // A shape that rules every category but the labelled one out reads each
  // image under its own category's Gaussian: at least as many right.
  SubjectDisjointOptions told = joint;
  for (JointHypotheses& h : told.joint) {
    for (size_t i = 0; i < samples.size(); ++i) {
      auto c = CanonicalCategory(samples[i].label);
      ASSERT_TRUE(c.ok());
      h.log_posterior[i] = *c == h.category ? 0.0 : -1e3;
    }
  }
  auto informed = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, told);
  ASSERT_TRUE(informed.ok());
  EXPECT_GE(informed->category_accuracy, mixed->category_accuracy);
  SubjectDisjointOptions weak = joint;
  weak.prior = EvaluationPrior::kNeutral;
  auto refused = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, weak);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("joint read needs the category prior"), std::string::npos);
  SubjectDisjointOptions shortened = joint;
  shortened.joint[2].observations.pop_back();
  auto bad = EvaluateSubjectDisjoint(samples, obs, ModelOrder::kQuadratic, {}, shortened);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("joint hypothesis FEAR: not one observation per sample"),
            std::string::npos);
}

TEST(KMeans, RecoversSeparatedClustersDeterministically) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.05);
  std::vector<std::vector<double>> pts;
  std::vector<std::string> labels;
  for (int c = 0; c < 7; ++c) {
    for (int i = 0; i < 20; ++i) {
      std::vector<double> p(12, 0.0);
      p[c] = 1.0;
      for (double& v : p) v += g(rng);
      pts.push_back(p);
      labels.push_back("L" + std::to_string(c));
    }
  }
  auto r = KMeans(pts, {});
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(Purity(r->assignment, labels), 1.0);
  EXPECT_EQ(r->assignment, KMeans(pts, {}).value().assignment);
  EXPECT_FALSE(KMeans({{1.0}, {2.0}}, {}).ok());
}

TEST(KMeans, PurityByHand) {
  // Clusters {a,a,b} and {b,c}: majorities 2 + 1 = 3 of 5.
  EXPECT_DOUBLE_EQ(Purity({0, 0, 0, 1, 1}, {"a", "a", "b", "b", "c"}), 0.6);
}

}  // namespace
}  // namespace padface
