// The learned stranger neutral (tracking/stranger_model.h) on synthetic
// shapes with a known identity / expression structure, the learned estimator
// (still, causal convergence), and the neutral profile file. No data needed.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "padface/tracking/neutral.h"
#include "padface/tracking/pep_measure.h"
#include "padface/tracking/stranger_model.h"
#include "test_support.h"

namespace padface {
using tracking::MirrorShape;
using tracking::DefaultNeutralFacePrior;
using tracking::DefaultStrangerNeutralModel;
using tracking::FromHeadFrame;
using tracking::HeadFrameTransform;
using tracking::MakeNeutralFace;
using tracking::MeasurePeps;
using tracking::NeutralEstimator;
using tracking::NeutralFace;
using tracking::NeutralMode;
using tracking::NeutralPepSd;
using tracking::NeutralProfileJson;
using tracking::ParseNeutralProfile;
using tracking::ParseStrangerNeutralModel;
using tracking::PepMeasureOptions;
using tracking::PepMeasurement;
using tracking::PupilPair;
using tracking::ShapeComponent;
using tracking::ShapeCovariance;
using tracking::ShapeSample;
using tracking::StrangerNeutralModel;
using tracking::StrangerNeutralSolver;
using tracking::StrangerTrainOptions;
using tracking::TrainStrangerNeutral;
using tracking::kShapeDims;
namespace {

// A synthetic population: the shipped per-coordinate prior's mean as the
// mean face; identity = face length (chin and jaw down), mouth width and nose
// length, and mouth corners set a little up or down (which a smile also
// moves); expression = smile (corners up and out), brow raise, mouth open.
struct Synthetic {
  // Made left/right symmetric (the average with its mirror image), so that
  // the population is as symmetric as faces are and the mirror average of
  // the default training (sixth round) reads it as it reads real faces.
  Landmarks68 mean = [] {
    const Landmarks68 m = DefaultNeutralFacePrior().mean_hf, r = MirrorShape(m);
    Landmarks68 s;
    for (int i = 0; i < kLandmarkCount; ++i) s[i] = {0.5 * (m[i].x + r[i].x), 0.5 * (m[i].y + r[i].y)};
    return s;
  }();
  std::mt19937 rng{2026};

  Landmarks68 Person(double length, double mouth, double nose, double corners = 0) const {
    Landmarks68 p = mean;
    for (int i : {48, 54, 60, 64}) p[i].y += corners;
    for (int i = 3; i <= 13; ++i) p[i].y -= length * (1.0 - std::abs(i - 8) / 6.0);
    for (int i = 48; i <= 67; ++i) p[i].x *= 1.0 + mouth;
    for (int i = 30; i <= 35; ++i) p[i].y -= nose;
    return p;
  }
  static Landmarks68 Express(Landmarks68 p, double smile, double brows, double open) {
    for (int i : {48, 60}) p[i] = {p[i].x - 0.5 * smile, p[i].y + smile};
    for (int i : {54, 64}) p[i] = {p[i].x + 0.5 * smile, p[i].y + smile};
    for (int i = 17; i <= 26; ++i) p[i].y += brows;
    for (int i = 55; i <= 59; ++i) p[i].y -= open;
    for (int i = 65; i <= 67; ++i) p[i].y -= open;
    p[8].y -= 0.5 * open;
    return p;
  }
  double N(double sd) { return std::normal_distribution<double>(0.0, sd)(rng); }
  Landmarks68 Noisy(Landmarks68 p, double sd) {
    for (Point2& q : p) q = {q.x + N(sd), q.y + N(sd)};
    return p;
  }
  // `persons` with two neutral photos and three expressive ones each.
  std::vector<ShapeSample> Samples(int persons) {
    std::vector<ShapeSample> out;
    const char* cats[] = {"HAP", "SUR", "ANG"};
    for (int k = 0; k < persons; ++k) {
      const Landmarks68 p = Person(N(0.08), N(0.08), N(0.05), N(0.02));
      for (int r = 0; r < 2; ++r)
        out.push_back({"syn", std::to_string(k), "n" + std::to_string(r), true, "", Noisy(p, 0.005)});
      for (int c = 0; c < 3; ++c) {
        const Landmarks68 x =
            Express(p, c == 0 ? 0.08 + N(0.02) : 0, c == 1 ? 0.1 + N(0.02) : N(0.01), c == 1 ? 0.2 : 0);
        out.push_back({"syn", std::to_string(k), "e" + std::to_string(c), false, cats[c], Noisy(x, 0.005)});
      }
    }
    return out;
  }
};

double Rms(const Landmarks68& a, const Landmarks68& b) {
  double s = 0;
  for (int i = 0; i < kLandmarkCount; ++i)
    s += std::pow(a[i].x - b[i].x, 2) + std::pow(a[i].y - b[i].y, 2);
  return std::sqrt(s / kLandmarkCount);
}

TEST(StrangerNeutralModel, SeparatesIdentityFromExpression) {
  Synthetic syn;
  StrangerTrainOptions o;
  o.min_noise_sd = 0.001;  // below the data's: measured
  auto model = TrainStrangerNeutral(syn.Samples(80), o);
  ASSERT_TRUE(model.ok()) << model.error().message;
  EXPECT_GE(model->identity.components.size(), 3u);
  EXPECT_GE(model->expression.components.size(), 3u);
  EXPECT_NEAR(model->noise_sd, 0.005, 0.0015);  // from the repeated neutrals
  // A new person (long face, wide mouth), smiling and surprised.
  const Landmarks68 person = syn.Person(0.12, 0.1, -0.06);
  double err_model = 0, err_mean = 0, err_self = 0;
  for (const Landmarks68& x : {Synthetic::Express(person, 0.09, 0, 0),
                               Synthetic::Express(person, 0, 0.12, 0.2)}) {
    const Landmarks68 n = model->PredictNeutral(x);
    err_model += Rms(n, person);
    err_mean += Rms(model->mean_hf, person);
    err_self += Rms(x, person);
  }
  // Far closer to the person's own neutral than the population mean or the
  // expressive frame itself is.
  EXPECT_LT(err_model, 0.3 * err_mean);
  EXPECT_LT(err_model, 0.3 * err_self);
  // A calm face is read as itself (almost), and scores low expression energy.
  const Landmarks68 calm = model->PredictNeutral(person);
  EXPECT_LT(Rms(calm, person), 0.2 * Rms(model->mean_hf, person));
  const double e_calm = model->ExpressionEnergy(person, calm);
  const double e_smile = model->ExpressionEnergy(Synthetic::Express(person, 0.09, 0, 0), calm);
  EXPECT_LT(e_calm, 0.2 * e_smile);
  EXPECT_LT(e_calm, 0.3);
}

// The noise floor (StrangerTrainOptions::min_noise_sd): the repeated
// neutrals of the training set spread by 0.005 here, but new faces come with
// a landmark error of 0.02 (another camera and detector run). The default
// floor (0.02) is what the model then states, and it reads those faces'
// neutrals closer than a model that believes its training spread (the error
// taken for identity and expression otherwise).
TEST(StrangerNeutralModel, NoiseFloorCoversTheDetectorErrorOfNewFaces) {
  Synthetic syn;
  const std::vector<ShapeSample> samples = syn.Samples(80);
  auto floored = TrainStrangerNeutral(samples);
  StrangerTrainOptions o;
  o.min_noise_sd = 0.001;
  auto measured = TrainStrangerNeutral(samples, o);
  ASSERT_TRUE(floored.ok() && measured.ok());
  EXPECT_NEAR(floored->noise_sd, StrangerTrainOptions{}.min_noise_sd, 1e-7);
  EXPECT_NEAR(StrangerTrainOptions{}.min_noise_sd, 0.02, 1e-12);
  EXPECT_LT(measured->noise_sd, 0.0065);
  double err_floored = 0, err_measured = 0;
  for (int k = 0; k < 200; ++k) {
    const Landmarks68 person = syn.Person(syn.N(0.08), syn.N(0.08), syn.N(0.05), syn.N(0.02));
    const Landmarks68 frame =
        syn.Noisy(Synthetic::Express(person, k % 2 ? 0.08 + syn.N(0.02) : 0, k % 3 ? 0 : 0.1, 0), 0.02);
    err_floored += Rms(floored->PredictNeutral(frame), person);
    err_measured += Rms(measured->PredictNeutral(frame), person);
  }
  std::printf("neutral RMS error over 200 new faces: floor 0.02 %.4f, measured noise %.4f\n",
              err_floored / 200, err_measured / 200);
  EXPECT_LT(err_floored, 0.9 * err_measured);
}

TEST(StrangerNeutralModel, FileRoundTripAndBadFiles) {
  Synthetic syn;
  auto model = TrainStrangerNeutral(syn.Samples(30));
  ASSERT_TRUE(model.ok()) << model.error().message;
  auto again = ParseStrangerNeutralModel(ToJson(*model), "round");
  ASSERT_TRUE(again.ok()) << again.error().message;
  const Landmarks68 x = Synthetic::Express(syn.Person(0.05, 0.05, 0), 0.08, 0, 0);
  EXPECT_LT(Rms(model->PredictNeutral(x), again->PredictNeutral(x)), 1e-6);
  const auto err = [](const std::string& text) {
    auto m = ParseStrangerNeutralModel(text, "m.json");
    return m.ok() ? std::string("ok") : m.error().message;
  };
  EXPECT_NE(err("{").find("m.json: not valid JSON"), std::string::npos);
  EXPECT_NE(err(R"({"schema":"padface.neutral_face","version":1})").find("schema"), std::string::npos);
  EXPECT_NE(err(R"({"schema":"padface.stranger_neutral","version":2})").find("version: expected 1"),
            std::string::npos);
  std::string text = ToJson(*model);
  const auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? t : t.replace(at, from.size(), to);
  };
  EXPECT_NE(err(replace("\"noise_sd\": ", "\"noise_sd\": -")).find("noise_sd: must be finite and > 0"),
            std::string::npos);
  EXPECT_NE(err(replace("\"variance\": ", "\"variance\": \"x\", \"was\": "))
                .find("identity.components[0].variance: expected a number"),
            std::string::npos);
  EXPECT_NE(err(replace("\"direction\": [", "\"direction\": [7, ")).find("direction: expected 136"),
            std::string::npos);
  // Too few persons to learn from: named.
  auto few = TrainStrangerNeutral(syn.Samples(5));
  ASSERT_FALSE(few.ok());
  EXPECT_NE(few.error().message.find("5 persons with a neutral shape; at least 10"), std::string::npos);
}

TEST(StrangerNeutralModel, ShippedModelLoads) {
  const StrangerNeutralModel& m = DefaultStrangerNeutralModel();
  EXPECT_GE(m.identity.components.size(), 5u);
  EXPECT_GE(m.expression.components.size(), 5u);
  EXPECT_GT(m.noise_sd, 0.0);
  EXPECT_FALSE(m.sources.empty());
  // The shipped kind is the tempered category mixture (README, "Unseen
  // faces", fifth round).
  EXPECT_FALSE(m.categories.empty());
  // The mean face reads as neutral. Under the single Gaussian (the same
  // model without its categories) it is predicted as itself exactly; under
  // the mixture the categories' responsibility-weighted mean is not exactly
  // zero at the mean face, so the prediction moves, but by far less than the
  // landmark noise.
  // The mirror average (sixth round) reads the mean face's mirror image
  // too, which is not exactly the mean face: also checked without it.
  EXPECT_TRUE(m.mirror_average);
  StrangerNeutralModel single = m;
  single.categories.clear();
  single.mirror_average = false;
  EXPECT_LT(Rms(single.PredictNeutral(m.mean_hf), m.mean_hf), 1e-9);
  StrangerNeutralModel unmirrored = m;
  unmirrored.mirror_average = false;
  EXPECT_LT(Rms(unmirrored.PredictNeutral(m.mean_hf), m.mean_hf), 0.1 * m.noise_sd);
  // With the mirror average the mean face's own left/right asymmetry is
  // partly read as identity; the read stays within half of it (it moves the
  // face toward its mirror image, never past the midpoint) and well under
  // the landmark noise.
  const double asymmetry = Rms(MirrorShape(m.mean_hf), m.mean_hf);
  const double moved = Rms(m.PredictNeutral(m.mean_hf), m.mean_hf);
  std::printf("mean face: asymmetry %.4f, moved by the mirror-averaged read %.4f (noise %.3f)\n",
              asymmetry, moved, m.noise_sd);
  EXPECT_LT(moved, 0.5 * asymmetry + 0.1 * m.noise_sd);
  EXPECT_LT(moved, 0.25 * m.noise_sd);
}

// The solver (dense matrices made once) is a cache, not a new method: for
// the shipped model and variants of it (no mirror average, no categories, a
// trained synthetic model), faces and n_eff values, its predictions and
// uncertainties are the model's own to the last bit, also with the once-made
// n_eff = 1 uncertainty read again, and from four threads sharing it.
TEST(StrangerNeutralSolver, SameBitsAsTheModel) {
  Synthetic syn;
  std::vector<StrangerNeutralModel> models;
  models.push_back(DefaultStrangerNeutralModel());
  models.push_back(models[0]);
  models.back().mirror_average = false;
  models.push_back(models[1]);
  models.back().categories.clear();
  auto trained = TrainStrangerNeutral(syn.Samples(40));
  ASSERT_TRUE(trained.ok());
  models.push_back(*trained);
  const std::vector<Landmarks68> faces = {
      models[0].mean_hf, Synthetic::Express(syn.Person(0.05, -0.03, 0.02), 0.08, 0.0, 0.1),
      syn.Noisy(syn.Person(-0.04, 0.05, -0.02, 0.01), 0.01)};
  const auto same = [](const std::vector<ShapeComponent>& a, const std::vector<ShapeComponent>& b) {
    if (a.size() != b.size()) return false;
    for (size_t k = 0; k < a.size(); ++k) {
      if (a[k].variance != b[k].variance || a[k].direction != b[k].direction) return false;
    }
    return true;
  };
  const auto bits = [](const Landmarks68& a, const Landmarks68& b) {
    return std::memcmp(a.data(), b.data(), sizeof(Landmarks68)) == 0;
  };
  int compared = 0;
  for (const StrangerNeutralModel& m : models) {
    const StrangerNeutralSolver solver(std::make_shared<const StrangerNeutralModel>(m));
    for (double n_eff : {1.0, 1.37, 12.5}) {
      for (const Landmarks68& x : faces) {
        EXPECT_TRUE(bits(solver.PredictNeutral(x, n_eff), m.PredictNeutral(x, n_eff))) << n_eff;
        EXPECT_TRUE(bits(solver.PredictOne(x, n_eff), m.PredictOne(x, n_eff))) << n_eff;
        compared += 2;
      }
      EXPECT_TRUE(same(solver.NeutralUncertainty(n_eff), m.NeutralUncertainty(n_eff))) << n_eff;
      EXPECT_TRUE(same(solver.NeutralUncertainty(n_eff, 1.0, kShapeDims),
                       m.NeutralUncertainty(n_eff, 1.0, kShapeDims)))
          << n_eff;
    }
    EXPECT_TRUE(same(solver.NeutralUncertainty(1.0), m.NeutralUncertainty(1.0)));  // again
    EXPECT_FALSE(solver.NeutralUncertainty(1.0).empty());
  }
  EXPECT_EQ(compared, 4 * 3 * 3 * 2);
  // Shared by four threads, the once-made result first asked for by all.
  const auto shared = std::make_shared<const StrangerNeutralSolver>(
      std::make_shared<const StrangerNeutralModel>(models[0]));
  const std::vector<ShapeComponent> u1 = models[0].NeutralUncertainty(1.0);
  const Landmarks68 p = models[0].PredictNeutral(faces[1], 3.0);
  std::vector<int> ok(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      ok[t] = same(shared->NeutralUncertainty(1.0), u1) && bits(shared->PredictNeutral(faces[1], 3.0), p);
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(ok, std::vector<int>(4, 1));
}

// The mirror average: a face and its mirror image are read as mirror images
// of one neutral (the model learned from unmirrored faces is not exactly
// symmetric; without the average the shipped model breaks this by more);
// MirrorShape is an involution; the file keeps the field, an old file
// without it means false, a non-boolean is named.
TEST(StrangerNeutralModel, MirrorAverageReadsAMirroredFaceAsTheMirroredNeutral) {
  StrangerNeutralModel m = DefaultStrangerNeutralModel();
  ASSERT_TRUE(m.mirror_average);
  StrangerNeutralModel plain = m;
  plain.mirror_average = false;
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 0.03);
  double worst_avg = 0, worst_plain = 0;
  for (int k = 0; k < 10; ++k) {
    Landmarks68 x = m.mean_hf;
    for (Point2& p : x) p = {p.x + g(rng), p.y + g(rng)};
    const Landmarks68 mx = MirrorShape(x);
    EXPECT_LT(Rms(MirrorShape(mx), x), 1e-15);
    worst_avg = std::max(worst_avg, Rms(m.PredictNeutral(mx), MirrorShape(m.PredictNeutral(x))));
    worst_plain =
        std::max(worst_plain, Rms(plain.PredictNeutral(mx), MirrorShape(plain.PredictNeutral(x))));
  }
  std::printf("mirror asymmetry of the neutral read: plain %.5f, mirror average %.2g\n", worst_plain,
              worst_avg);
  EXPECT_LT(worst_avg, 1e-9);
  EXPECT_GT(worst_plain, 1e-4);
  // Hypotheses too: every category's neutral of the mirrored face is the
  // mirrored neutral, with the same posterior.
  const Landmarks68 x = Synthetic::Express(m.mean_hf, 0.08, 0, 0);
  const auto a = m.NeutralHypotheses(x), b = m.NeutralHypotheses(MirrorShape(x));
  ASSERT_EQ(a.size(), m.categories.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_LT(Rms(b[k].neutral_hf, MirrorShape(a[k].neutral_hf)), 1e-9) << a[k].category;
    EXPECT_NEAR(a[k].log_posterior, b[k].log_posterior, 1e-9) << a[k].category;
  }
  std::string text = ToJson(m);
  auto again = ParseStrangerNeutralModel(text, "m.json");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_TRUE(again->mirror_average);
  const std::string field = "\"mirror_average\": true";
  const size_t at = text.find(field);
  ASSERT_NE(at, std::string::npos);
  std::string old_file = text;
  old_file.replace(at, field.size(), "\"was_mirror_average\": true");
  auto old = ParseStrangerNeutralModel(old_file, "m.json");
  ASSERT_TRUE(old.ok()) << old.error().message;
  EXPECT_FALSE(old->mirror_average);
  std::string bad_file = text;
  bad_file.replace(at, field.size(), "\"mirror_average\": 1");
  auto bad = ParseStrangerNeutralModel(bad_file, "m.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("m.json: mirror_average: expected true or false"), std::string::npos)
      << bad.error().message;
}

// The joint read's hypotheses (NeutralHypotheses): one per category, their
// posteriors sum to 1, and under the full mixture the posterior-weighted
// mean of their neutrals is the mixture's own read (PredictNeutral); a clear
// smile makes HAP the most probable.
TEST(StrangerNeutralModel, HypothesesAverageToTheFullMixtureRead) {
  Synthetic syn;
  StrangerTrainOptions o;
  o.mixture_strength = 1.0;
  o.mirror_average = false;
  auto full = TrainStrangerNeutral(syn.Samples(80), o);
  ASSERT_TRUE(full.ok()) << full.error().message;
  const Landmarks68 person = syn.Person(0.04, -0.03, 0.02, 0.01);
  const Landmarks68 x = Synthetic::Express(person, 0.1, 0, 0);
  const auto h = full->NeutralHypotheses(x);
  ASSERT_EQ(h.size(), full->categories.size());
  double total = 0;
  Landmarks68 mean{};
  size_t best = 0;
  for (size_t k = 0; k < h.size(); ++k) {
    EXPECT_EQ(h[k].category, full->categories[k].name);
    const double p = std::exp(h[k].log_posterior);
    total += p;
    for (int i = 0; i < kLandmarkCount; ++i) {
      mean[i].x += p * h[k].neutral_hf[i].x;
      mean[i].y += p * h[k].neutral_hf[i].y;
    }
    if (h[k].log_posterior > h[best].log_posterior) best = k;
  }
  EXPECT_NEAR(total, 1.0, 1e-9);
  EXPECT_LT(Rms(mean, full->PredictNeutral(x)), 1e-9);
  EXPECT_EQ(h[best].category, "HAP");
  EXPECT_LT(Rms(h[best].neutral_hf, person), Rms(x, person));
  StrangerTrainOptions single;
  single.category_mixture = false;
  auto g = TrainStrangerNeutral(syn.Samples(30), single);
  ASSERT_TRUE(g.ok());
  EXPECT_TRUE(g->NeutralHypotheses(x).empty());
}

// The category mixture expression prior (neutral train --category-mixture):
// on a population whose expressions are set shapes, conditioning on the
// category reads the neutral of an expressive frame closer than the single
// Gaussian does; the file keeps it (optional fields), bad ones are named.
TEST(StrangerNeutralModel, CategoryMixtureReadsTheNeutralOfSetExpressions) {
  Synthetic syn;
  const std::vector<ShapeSample> samples = syn.Samples(80);
  StrangerTrainOptions o;
  o.category_mixture = false;  // the single Gaussian
  auto single = TrainStrangerNeutral(samples, o);
  o.category_mixture = true;
  o.mixture_strength = 1.0;  // the full mixture
  auto mixture = TrainStrangerNeutral(samples, o);
  ASSERT_TRUE(single.ok() && mixture.ok());
  EXPECT_TRUE(single->categories.empty());
  ASSERT_EQ(mixture->categories.size(), 4u);  // ANG, HAP, SUR, NEU
  EXPECT_EQ(mixture->categories.back().name, "NEU");
  EXPECT_FALSE(mixture->within.components.empty());
  double err_single = 0, err_mixture = 0;
  for (int k = 0; k < 20; ++k) {
    const Landmarks68 person = syn.Person(syn.N(0.08), syn.N(0.08), syn.N(0.05), syn.N(0.02));
    for (const Landmarks68& x : {Synthetic::Express(person, 0.08, 0, 0),
                                 Synthetic::Express(person, 0, 0.1, 0.2)}) {
      err_single += Rms(single->PredictNeutral(x), person);
      err_mixture += Rms(mixture->PredictNeutral(x), person);
    }
  }
  std::printf("neutral error: single Gaussian %.4f, category mixture %.4f\n", err_single / 40,
              err_mixture / 40);
  EXPECT_LT(err_mixture, 0.8 * err_single);
  auto again = ParseStrangerNeutralModel(ToJson(*mixture), "round");
  ASSERT_TRUE(again.ok()) << again.error().message;
  const Landmarks68 x = Synthetic::Express(syn.Person(0.05, 0.05, 0), 0.08, 0, 0);
  EXPECT_LT(Rms(mixture->PredictNeutral(x), again->PredictNeutral(x)), 1e-5);
  std::string text = ToJson(*mixture);
  const size_t at = text.find("\"weight\": ");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 10, "\"weight\": -");
  auto bad = ParseStrangerNeutralModel(text, "m.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("m.json: categories[0].weight: must be finite and > 0"),
            std::string::npos)
      << bad.error().message;
}

// The mixture's strength (mixture_strength, lambda): 0 is the single
// Gaussian exactly (prediction and uncertainty), 1 the full mixture; the
// file keeps it, an old file without it means 1, a value outside [0, 1] is
// named.
TEST(StrangerNeutralModel, MixtureStrengthGoesFromTheSingleGaussianToTheMixture) {
  Synthetic syn;
  const std::vector<ShapeSample> samples = syn.Samples(80);
  StrangerTrainOptions o;
  o.category_mixture = false;  // the single Gaussian
  auto single = TrainStrangerNeutral(samples, o);
  o.category_mixture = true;
  o.mixture_strength = 0.0;
  auto zero = TrainStrangerNeutral(samples, o);
  o.mixture_strength = 1.0;
  auto full = TrainStrangerNeutral(samples, o);
  o.mixture_strength = StrangerTrainOptions().mixture_strength;
  auto tempered = TrainStrangerNeutral(samples, o);
  ASSERT_TRUE(single.ok() && zero.ok() && full.ok() && tempered.ok());
  EXPECT_GT(tempered->mixture_strength, 0.0);
  EXPECT_LT(tempered->mixture_strength, 1.0);
  double e_single = 0, e_zero = 0, e_full = 0, e_tempered = 0;
  for (int k = 0; k < 20; ++k) {
    const Landmarks68 person = syn.Person(syn.N(0.08), syn.N(0.08), syn.N(0.05), syn.N(0.02));
    const Landmarks68 x = Synthetic::Express(person, 0.08, 0, 0);
    EXPECT_LT(Rms(zero->PredictNeutral(x), single->PredictNeutral(x)), 1e-12);
    e_single += Rms(single->PredictNeutral(x), person);
    e_zero += Rms(zero->PredictNeutral(x), person);
    e_full += Rms(full->PredictNeutral(x), person);
    e_tempered += Rms(tempered->PredictNeutral(x), person);
  }
  std::printf("neutral error of a smile: single %.4f, lambda 0 %.4f, lambda %.2f %.4f, lambda 1 %.4f\n",
              e_single / 20, e_zero / 20, tempered->mixture_strength, e_tempered / 20, e_full / 20);
  // On this population the full mixture reads the smile's neutral best; a
  // tempered one is no better than the single Gaussian here (0.0050 both):
  // its worth is measured on the real sets (README), not asserted here.
  EXPECT_LT(e_full, 0.8 * e_zero);
  const auto u_single = single->NeutralUncertainty(1.0);
  const auto u_zero = zero->NeutralUncertainty(1.0);
  ASSERT_EQ(u_single.size(), u_zero.size());
  for (size_t k = 0; k < u_single.size(); ++k) {
    EXPECT_NEAR(u_single[k].variance, u_zero[k].variance, 1e-12 + 1e-9 * u_single[k].variance);
  }
  // The file keeps it; without the field a mixture file means 1.
  std::string text = ToJson(*tempered);
  auto again = ParseStrangerNeutralModel(text, "m.json");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_NEAR(again->mixture_strength, tempered->mixture_strength, 1e-9);
  const size_t at = text.find("\"mixture_strength\": ");
  ASSERT_NE(at, std::string::npos);
  std::string old_file = text;
  old_file.replace(at, std::string("\"mixture_strength\": ").size(), "\"was_mixture_strength\": ");
  auto old = ParseStrangerNeutralModel(old_file, "m.json");
  ASSERT_TRUE(old.ok()) << old.error().message;
  EXPECT_EQ(old->mixture_strength, 1.0);
  std::string bad_file = text;
  bad_file.replace(at, std::string("\"mixture_strength\": ").size(), "\"mixture_strength\": 1");
  auto bad = ParseStrangerNeutralModel(bad_file, "m.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("m.json: mixture_strength: must be in [0, 1]"), std::string::npos)
      << bad.error().message;
  StrangerTrainOptions wrong;
  wrong.mixture_strength = 1.5;
  EXPECT_FALSE(TrainStrangerNeutral(samples, wrong).ok());
}

// The neutral's uncertainty is the model's posterior: for faces drawn from
// the model itself (mu + identity + expression + noise), the error of the
// predicted neutral has the stated spread along the stated directions, and
// it shrinks as more independent looks (n_eff) come in.
TEST(StrangerNeutralModel, NeutralUncertaintyIsThePosteriorOfTheNeutral) {
  Synthetic syn;
  // The measured noise (0.005), not the default floor (0.02, which does not
  // average over frames and would swamp the synthetic identities' n_eff
  // dependence).
  StrangerTrainOptions o;
  o.min_noise_sd = 0.001;
  auto model = TrainStrangerNeutral(syn.Samples(80), o);
  ASSERT_TRUE(model.ok());
  // Every component (the default keeps 99% of the trace, at most 40).
  const std::vector<ShapeComponent> u1 = model->NeutralUncertainty(1.0, 1.0, kShapeDims);
  const std::vector<ShapeComponent> u9 = model->NeutralUncertainty(9.0, 1.0, kShapeDims);
  ASSERT_FALSE(u1.empty());
  for (size_t k = 1; k < u1.size(); ++k) EXPECT_LE(u1[k].variance, u1[k - 1].variance);
  const auto trace = [](const std::vector<ShapeComponent>& u) {
    double t = 0;
    for (const ShapeComponent& c : u) t += c.variance;
    return t;
  };
  double prior_trace = kShapeDims * model->identity.variance_floor;
  for (const ShapeComponent& c : model->identity.components) prior_trace += c.variance;
  EXPECT_LT(trace(u1), prior_trace);
  EXPECT_LT(trace(u9), 0.8 * trace(u1));
  // Faces drawn from the model's own Gaussians, one frame each.
  std::mt19937 rng(7);
  std::normal_distribution<double> z(0.0, 1.0);
  const auto draw = [&](const ShapeCovariance& c, std::vector<double>* v) {
    for (const ShapeComponent& k : c.components) {
      const double a = std::sqrt(k.variance) * z(rng);
      for (int i = 0; i < kShapeDims; ++i) (*v)[i] += a * k.direction[i];
    }
    for (double& x : *v) x += std::sqrt(c.variance_floor) * z(rng);
  };
  const int n = 400;
  double sq_total = 0, sq_top = 0;
  for (int r = 0; r < n; ++r) {
    std::vector<double> id(kShapeDims, 0.0), ex(kShapeDims, 0.0);
    draw(model->identity, &id);
    draw(model->expression, &ex);
    Landmarks68 neutral = model->mean_hf, frame;
    for (int i = 0; i < kLandmarkCount; ++i) {
      neutral[i] = {neutral[i].x + id[2 * i], neutral[i].y + id[2 * i + 1]};
      frame[i] = {neutral[i].x + ex[2 * i] + model->noise_sd * z(rng),
                  neutral[i].y + ex[2 * i + 1] + model->noise_sd * z(rng)};
    }
    const Landmarks68 p = model->PredictNeutral(frame);
    double along = 0;
    for (int i = 0; i < kLandmarkCount; ++i) {
      const double dx = p[i].x - neutral[i].x, dy = p[i].y - neutral[i].y;
      sq_total += dx * dx + dy * dy;
      along += dx * u1[0].direction[2 * i] + dy * u1[0].direction[2 * i + 1];
    }
    sq_top += along * along;
  }
  // 400 draws: the sample variance is within ~15% of the truth.
  EXPECT_NEAR(sq_total / n / trace(u1), 1.0, 0.2);
  EXPECT_NEAR(sq_top / n / u1[0].variance, 1.0, 0.25);
}

// The neutral's uncertainty carried to the PEPs: every PEP's confidence is
// the inverse-variance weight r^2 / (r^2 + sd^2) of the one measured against
// a known neutral; more looks at the person (n_eff) leave the PEPs surer.
// The carried uncertainty replaces the stranger neutral's blanket confidence
// (0.7; issue 13, eleventh round), which the same neutral without its
// uncertainty still gets; carried_uncertainty_replaces_confidence = false
// applies both (the behaviour before).
TEST(NeutralEstimator, NeutralUncertaintyWeighsThePeps) {
  const StrangerNeutralModel& m = DefaultStrangerNeutralModel();
  auto shared = std::make_shared<const StrangerNeutralModel>(m);
  NeutralEstimator e = NeutralEstimator::Learned(shared);
  Landmarks68 x = m.mean_hf;
  for (int i : {48, 54}) x[i].y += 0.03;  // a slight smile
  e.Observe(0.0, x, std::nullopt, std::nullopt, 0.9);
  ASSERT_TRUE(e.Current().has_value());
  NeutralFace known = *e.Current();
  ASSERT_FALSE(known.uncertainty_hf.empty());
  const PepFapTemplates& tpl = test::HandTemplates();
  const Peps sd1 = NeutralPepSd(known, known.uncertainty_hf, tpl);
  const Peps sd50 = NeutralPepSd(known, m.NeutralUncertainty(50.0), tpl);
  double sum1 = 0, sum50 = 0;
  for (int k = 0; k < kPepCount; ++k) {
    const PepId id = PepAt(k);
    EXPECT_TRUE(std::isfinite(sd1[id]) && sd1[id] >= 0) << Info(id).code;
    sum1 += sd1[id];
    sum50 += sd50[id];
  }
  std::printf("PEP sd from one frame's neutral (n_eff 1 / 50):");
  for (int k = 0; k < kPepCount; ++k) std::printf(" %s %.2f/%.2f", std::string(Info(PepAt(k)).code).c_str(), sd1[PepAt(k)], sd50[PepAt(k)]);
  std::printf("\n");
  EXPECT_GT(sd1[PepId::k1_3L], 0.05);  // brow slant: people differ in it
  EXPECT_LT(sum50, 0.7 * sum1);
  // The frame measured against that neutral, with and without its uncertainty.
  Landmarks68 px;
  const HeadFrameTransform t{{320.0, 240.0}, 0.0, 80.0};
  for (int i = 0; i < kLandmarkCount; ++i) px[i] = FromHeadFrame(t, x[i]);
  const PepMeasurement with = MeasurePeps(px, known, tpl);
  PepMeasureOptions both;
  both.carried_uncertainty_replaces_confidence = false;
  const PepMeasurement with_both = MeasurePeps(px, known, tpl, {}, both);
  const double blanket = known.confidence;
  EXPECT_NEAR(blanket, tracking::StrangerNeutralOptions{}.neutral_confidence, 1e-12);
  ASSERT_LT(blanket, 1.0);
  known.uncertainty_hf.clear();
  const PepMeasurement without = MeasurePeps(px, known, tpl);
  const double r = PepMeasureOptions{}.neutral_noise_reference_sd;
  int weighed = 0;
  for (int k = 0; k < kPepCount; ++k) {
    const PepId id = PepAt(k);
    EXPECT_NEAR(with.raw[id], without.raw[id], 1e-12) << Info(id).code;
    const double w = r * r / (r * r + sd1[id] * sd1[id]);
    EXPECT_NEAR(with.observation.confidence[id], without.observation.confidence[id] / blanket * w, 1e-9)
        << Info(id).code;
    EXPECT_NEAR(with_both.observation.confidence[id], without.observation.confidence[id] * w, 1e-9)
        << Info(id).code;
    weighed += without.observation.confidence[id] > 0;
  }
  EXPECT_GT(weighed, 12);  // the relations above are not all 0 = 0
}

TEST(NeutralEstimator, LearnedStillIsTheSingleFramePrediction) {
  Synthetic syn;
  auto model = TrainStrangerNeutral(syn.Samples(60));
  ASSERT_TRUE(model.ok());
  auto shared = std::make_shared<const StrangerNeutralModel>(*model);
  NeutralEstimator e = NeutralEstimator::Learned(shared);
  const Landmarks68 x = Synthetic::Express(syn.Person(0.1, -0.05, 0.03), 0.09, 0, 0);
  // A still is read with the model's mirror average, a video frame without.
  ASSERT_TRUE(model->mirror_average);
  e.Observe(0.0, x, std::nullopt, std::nullopt, 0.9, /*still=*/true);
  ASSERT_TRUE(e.Current().has_value());
  EXPECT_EQ(e.mode(), NeutralMode::kStranger);
  EXPECT_LT(Rms(e.Current()->landmarks_hf, model->PredictNeutral(x)), 1e-12);
  e.Reset();
  EXPECT_FALSE(e.Current().has_value());
  e.Observe(0.0, x, std::nullopt, std::nullopt, 0.9);
  ASSERT_TRUE(e.Current().has_value());
  EXPECT_LT(Rms(e.Current()->landmarks_hf, model->PredictOne(x)), 1e-12);
  EXPECT_GT(Rms(model->PredictOne(x), model->PredictNeutral(x)), 1e-6);
}

// Live / replay: a person whose mouth corners are set high (identity that
// one frame cannot tell from a smile) keeps a calm face: within a few
// seconds the neutral comes much closer to theirs than one frame gets; a
// broad smile held throughout is not taken for the neutral.
TEST(NeutralEstimator, LearnedCausalNeutralConvergesOnCalmFace) {
  Synthetic syn;
  auto model = TrainStrangerNeutral(syn.Samples(80));
  ASSERT_TRUE(model.ok());
  auto shared = std::make_shared<const StrangerNeutralModel>(*model);
  const Landmarks68 person = syn.Person(0.1, 0.08, -0.05, 0.05);
  const double err_one_frame = Rms(model->PredictNeutral(person), person);
  NeutralEstimator e = NeutralEstimator::Learned(shared);
  double t = 0;
  for (; t < 0.5; t += 1.0 / 30) e.Observe(t, syn.Noisy(person, 0.004), std::nullopt, std::nullopt, 0.9);
  const double err_half_second = Rms(e.Current()->landmarks_hf, person);
  for (; t < 3.0; t += 1.0 / 30) e.Observe(t, syn.Noisy(person, 0.004), std::nullopt, std::nullopt, 0.9);
  const double err_three_seconds = Rms(e.Current()->landmarks_hf, person);
  std::printf("one frame %.4f, 0.5 s %.4f, 3 s %.4f (calm %.2f s)\n", err_one_frame, err_half_second, err_three_seconds, e.calm_seconds());
  EXPECT_GT(e.calm_seconds(), 1.5);
  EXPECT_LT(err_three_seconds, 0.75 * err_one_frame);
  EXPECT_LT(err_three_seconds, err_half_second);
  // A broad smile held for 10 s: mostly expressive samples, so the neutral's
  // mouth corners stay well below the smile's.
  const Landmarks68 smile = Synthetic::Express(person, 0.12, 0, 0);
  NeutralEstimator held = NeutralEstimator::Learned(shared);
  for (double u = 0; u < 10.0; u += 1.0 / 30)
    held.Observe(u, syn.Noisy(smile, 0.004), std::nullopt, std::nullopt, 0.9);
  const Landmarks68& n = held.Current()->landmarks_hf;
  EXPECT_GT(smile[54].y - n[54].y, 0.5 * (smile[54].y - person[54].y));
}

// The clip neutral of `analyze`'s two-pass read (issue 13, thirteenth
// round): the model's posterior of one identity given every frame.
double Trace(const std::vector<ShapeComponent>& u) {
  double t = 0;
  for (const ShapeComponent& c : u) t += c.variance;
  return t;
}

// A clip whose frames run through expressions over a known neutral (calm,
// smile, brows raised with the mouth open, calm, ...) converges to that
// neutral: closer than one frame of the calm face, than the causal neutral
// of the same frames (StrangerNeutralOptions' calm weighting), and its
// posterior narrower than one frame's; the estimator's ClipPosteriorNeutral
// carries that uncertainty, with a stranger's confidence.
TEST(StrangerNeutralSolver, ClipPosteriorOfAnExpressionSequenceConvergesToTheNeutral) {
  Synthetic syn;
  // The model's landmark noise at the frames' own (0.004), not the default
  // floor (0.02, which the posterior does not average over frames and which
  // would swamp every PEP's sd here).
  StrangerTrainOptions o;
  o.min_noise_sd = 0.004;
  auto model = TrainStrangerNeutral(syn.Samples(80), o);
  ASSERT_TRUE(model.ok());
  auto shared = std::make_shared<const StrangerNeutralModel>(*model);
  const StrangerNeutralSolver solver(shared);
  const Landmarks68 person = syn.Person(0.1, 0.08, -0.05, 0.05);
  const double err_one_frame = Rms(model->PredictOne(person), person);
  NeutralEstimator e = NeutralEstimator::Learned(shared);
  for (double t = 0; t < 4.0; t += 1.0 / 30) {
    const int phase = static_cast<int>(t / 0.5) % 4;  // 0.5 s each
    const Landmarks68 x = phase == 1   ? Synthetic::Express(person, 0.1, 0, 0)
                          : phase == 3 ? Synthetic::Express(person, 0, 0.08, 0.15)
                                       : person;
    e.Observe(t, syn.Noisy(x, 0.004), std::nullopt, std::nullopt, 0.9);
  }
  ASSERT_TRUE(e.Current().has_value());
  const double err_causal = Rms(e.Current()->landmarks_hf, person);
  tracking::ClipNeutralPosterior post;
  const auto clip = e.ClipPosteriorNeutral(&post);
  ASSERT_TRUE(clip.has_value());
  const double err_clip = Rms(clip->landmarks_hf, person);
  std::printf("one frame %.4f, causal %.4f, clip posterior %.4f (%d iterations, %.1f looks, mean weight %.2f)\n",
              err_one_frame, err_causal, err_clip, post.iterations, post.effective_looks, post.mean_weight);
  EXPECT_LT(err_clip, 0.5 * err_one_frame);
  EXPECT_LT(err_clip, err_causal);
  EXPECT_LT(post.iterations, tracking::ClipNeutralOptions{}.max_iterations);  // converged
  EXPECT_GT(post.effective_looks, 5.0);
  // Narrower than one frame's posterior where the clip varies: the PEPs of
  // the mouth and brows the expressions moved.
  const PepFapTemplates& tpl = test::HandTemplates();
  const Peps sd_clip = NeutralPepSd(*clip, post.uncertainty, tpl);
  const Peps sd_one = NeutralPepSd(*clip, solver.NeutralUncertainty(1.0), tpl);
  double sum_clip = 0, sum_one = 0;
  std::printf("PEP sd, clip / one frame:");
  for (int k = 0; k < kPepCount; ++k) {
    const PepId id = PepAt(k);
    std::printf(" %s %.3f/%.3f", std::string(Info(id).code).c_str(), sd_clip[id], sd_one[id]);
    EXPECT_LE(sd_clip[id], 1.01 * sd_one[id] + 1e-9) << Info(id).code;
    sum_clip += sd_clip[id];
    sum_one += sd_one[id];
  }
  std::printf("\n");
  EXPECT_LT(sum_clip, 0.9 * sum_one);
  ASSERT_EQ(clip->uncertainty_hf.size(), post.uncertainty.size());
  EXPECT_EQ(clip->uncertainty_hf[0].variance, post.uncertainty[0].variance);
  EXPECT_EQ(clip->confidence, tracking::StrangerNeutralOptions{}.neutral_confidence);
}

// A clip of one held expression (a broad smile throughout, detector noise
// only) is one look at the person however long it is: the neutral's
// uncertainty stays that of one frame (every PEP's sd within 5% of the
// single-frame value: the documented margin) and the smile is not taken for
// the neutral (as in the causal test above). One frame is the single-frame
// posterior exactly (NeutralUncertainty(1), the prediction within the
// category offsets' re-estimation).
TEST(StrangerNeutralSolver, ClipPosteriorOfOneHeldExpressionKeepsTheOneFrameUncertainty) {
  Synthetic syn;
  StrangerTrainOptions o;  // as in the test above
  o.min_noise_sd = 0.004;
  auto model = TrainStrangerNeutral(syn.Samples(80), o);
  ASSERT_TRUE(model.ok());
  auto shared = std::make_shared<const StrangerNeutralModel>(*model);
  const StrangerNeutralSolver solver(shared);
  const Landmarks68 person = syn.Person(0.1, 0.08, -0.05, 0.05);
  const Landmarks68 smile = Synthetic::Express(person, 0.12, 0, 0);
  std::vector<Landmarks68> frames;
  for (int k = 0; k < 100; ++k) frames.push_back(syn.Noisy(smile, 0.004));  // 10 s at 0.1 s
  tracking::ClipNeutralOptions co;
  co.looks = 41;
  const tracking::ClipNeutralPosterior held = solver.ClipPosterior(frames, co);
  const std::vector<ShapeComponent> one = solver.NeutralUncertainty(1.0);
  std::printf("held smile: trace %.3g vs one frame %.3g, %d iterations, corner 54 %.4f (smile %.4f, person %.4f)\n",
              Trace(held.uncertainty), Trace(one), held.iterations, held.neutral_hf[54].y, smile[54].y,
              person[54].y);
  EXPECT_GT(Trace(held.uncertainty), 0.95 * Trace(one));
  EXPECT_GT(smile[54].y - held.neutral_hf[54].y, 0.5 * (smile[54].y - person[54].y));
  auto face = MakeNeutralFace({held.neutral_hf}, {}, 0.7);
  ASSERT_TRUE(face.ok());
  const PepFapTemplates& tpl = test::HandTemplates();
  const Peps sd_held = NeutralPepSd(*face, held.uncertainty, tpl);
  const Peps sd_one = NeutralPepSd(*face, one, tpl);
  for (int k = 0; k < kPepCount; ++k) {
    const PepId id = PepAt(k);
    EXPECT_GE(sd_held[id], 0.95 * sd_one[id]) << Info(id).code;
  }
  // One frame: the single-frame posterior.
  co.looks = 1;
  const tracking::ClipNeutralPosterior single = solver.ClipPosterior(std::vector<Landmarks68>{frames[0]}, co);
  ASSERT_EQ(single.uncertainty.size(), one.size());
  for (size_t k = 0; k < one.size(); ++k)
    EXPECT_NEAR(single.uncertainty[k].variance, one[k].variance, 1e-9 * one[0].variance) << k;
  EXPECT_LT(Rms(single.neutral_hf, solver.PredictOne(frames[0])), 0.2 * Rms(frames[0], solver.PredictOne(frames[0])));
}

TEST(NeutralProfile, RoundTripAndBadFiles) {
  const Landmarks68 shape = DefaultNeutralFacePrior().mean_hf;
  PupilPair pupils;
  pupils.right = {-0.5, 0.01};
  pupils.left = {0.5, -0.01};
  pupils.right_confidence = 0.8;
  pupils.left_confidence = 0.9;
  auto face = MakeNeutralFace({shape}, {pupils}, 0.7);
  ASSERT_TRUE(face.ok());
  face->yaw_rad = 0.05;
  face->pitch_rad = -0.1;
  auto back = ParseNeutralProfile(NeutralProfileJson(*face, "clip.mp4"), "me.neutral.json");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_LT(Rms(back->landmarks_hf, face->landmarks_hf), 1e-6);
  ASSERT_TRUE(back->pupils_hf.has_value());
  EXPECT_NEAR(back->pupils_hf->left.y, -0.01, 1e-9);
  EXPECT_NEAR(back->yaw_rad, 0.05, 1e-9);
  EXPECT_NEAR(back->pitch_rad, -0.1, 1e-9);
  EXPECT_NEAR(back->confidence, 0.7, 1e-9);
  EXPECT_NEAR(back->fapu.mns, face->fapu.mns, 1e-6);
  const auto err = [](const std::string& text) {
    auto f = ParseNeutralProfile(text, "me.neutral.json");
    return f.ok() ? std::string("ok") : f.error().message;
  };
  EXPECT_NE(err("[").find("me.neutral.json: not valid JSON"), std::string::npos);
  EXPECT_NE(err(R"({"schema":"padface.neutral_profile","version":1,"landmarks":[]})")
                .find("landmarks: expected 68"),
            std::string::npos);
  std::string text = NeutralProfileJson(*face, "clip.mp4");
  std::string bad = text;
  bad.replace(bad.find("\"confidence\": "), 14, "\"confidence\": 3, \"x\": ");
  EXPECT_NE(err(bad).find("confidence: must lie in [0"), std::string::npos);
  // A finite but absurd landmark (a jaw point, which no FAPU distance uses,
  // so the degenerate-face check cannot see it) is refused by its index.
  nlohmann::json j = nlohmann::json::parse(text);
  j["landmarks"][3] = {1e300, 1e300};
  EXPECT_NE(err(j.dump()).find("landmarks[3]: [1e+300, 1e+300] is outside the face"),
            std::string::npos)
      << err(j.dump());
  j["landmarks"][3] = {-4.9, 4.9};  // inside the documented bound: read
  EXPECT_EQ(err(j.dump()), "ok");
  j["pupils"]["left"] = {1e300, 0.0};  // the pupils are held to the same bound
  EXPECT_NE(err(j.dump()).find("pupils.left: [1e+300, 0] is outside the face"), std::string::npos)
      << err(j.dump());
}

}  // namespace
}  // namespace padface
