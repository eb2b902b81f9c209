// Forward model (Eq. 3 and Eq. 1) and least-squares fitting with the
// protocol helpers (k-fold, Pearson).
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "padface/core/faps.h"
#include "padface/core/model_files.h"
#include "padface/core/pad_pep_equation.h"
#include "padface/inverse/fit.h"
#include "padface/inverse/residuals.h"
#include "padface/synth/forward.h"
#include "test_support.h"

namespace padface {
using synth::PadToPeps;
using synth::PepToFaps;
using synth::PepsToFaps;
using synth::PredictPep;
using inverse::FitPep;
using inverse::GroupedKFold;
using inverse::ModelOrder;
using inverse::PearsonCorrelation;
using inverse::PepResidual;
using inverse::ReadPadPepSamples;
using inverse::SeededShuffle;
namespace {

TEST(Forward, PredictPepIsEquation3) {
  PadPepCoefficients c;
  c.a = {0.1, -0.2, 0.3};
  c.b = {0.5, 0.25, -0.75};
  c.d = 0.05;
  const Pad pad{0.4, -0.6, 0.2};
  // By hand: 0.1*0.16 - 0.2*0.36 + 0.3*0.04 + 0.5*0.4 - 0.25*0.6*... :
  const double expected = 0.1 * 0.16 - 0.2 * 0.36 + 0.3 * 0.04 + 0.5 * 0.4 + 0.25 * -0.6 +
                          -0.75 * 0.2 + 0.05;
  EXPECT_NEAR(PredictPep(c, pad), expected, 1e-15);
  EXPECT_NEAR(expected, -0.094, 1e-12);
}

// Eq. 3 is defined once (pad_pep_equation.h): the forward model, the
// inverse's residual (double and Jet) and the fit's regressors agree.
TEST(Forward, Equation3IsOneDefinitionForDoublesAndJets) {
  PadPepCoefficients c;
  c.a = {0.1, -0.2, 0.3};
  c.b = {0.5, 0.25, -0.75};
  c.d = 0.05;
  c.residual_sd = 0.5;
  const Pad pad{0.4, -0.6, 0.2};
  const double f = Eq3<double>(c, pad);
  EXPECT_EQ(PredictPep(c, pad), f);
  // The regressors against the coefficients: the same value (another order).
  const std::array<double, 6> u = Eq3Regressors(pad);
  double dot = c.d;
  for (int k = 0; k < 3; ++k) dot += c.a[k] * u[k] + c.b[k] * u[3 + k];
  EXPECT_NEAR(dot, f, 1e-15);
  // With Jets: the value bit for bit, the gradient 2 a x + b.
  using J = ceres::Jet<double, 3>;
  const J x[3] = {J(pad.p, 0), J(pad.a, 1), J(pad.d, 2)};
  const J fj = Eq3<J>(c, x);
  EXPECT_EQ(fj.a, f);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(fj.v[k], 2.0 * c.a[k] * pad[k] + c.b[k]);
  // The residual (templated and closed form) is Eq3 clamped, over sigma.
  const PepResidual r(c, 0.2);
  double z = 0, zj = 0, dz[3];
  const double xd[3] = {pad.p, pad.a, pad.d};
  EXPECT_TRUE(r.Evaluate(xd, &z, dz));
  EXPECT_EQ(z, (f - 0.2) / 0.5);
  EXPECT_TRUE(r(xd, &zj));
  EXPECT_EQ(zj, z);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(dz[k], fj.v[k] / 0.5);
  // Beyond the clamp: the PEP's range, and no slope.
  PadPepCoefficients big = c;
  big.d = 3.0;
  EXPECT_EQ(Eq3Clamped<double>(big, pad), 1.0);
  EXPECT_EQ(Eq3Clamped<J>(big, x).v.squaredNorm(), 0.0);
  big.d = -3.0;
  EXPECT_EQ(Eq3Clamped<double>(big, pad), -1.0);
}

TEST(Forward, PadToPepsClampsToUnitRange) {
  PadPepModel m;
  for (auto& c : m.by_pep) c.b = {3.0, 0.0, 0.0};
  m.by_pep[Index(PepId::k3_1)].b = {-3.0, 0.0, 0.0};
  m.by_pep[Index(PepId::k3_2)].b = {0.5, 0.0, 0.0};
  const Peps peps = PadToPeps(m, {0.9, 0, 0});
  EXPECT_EQ(peps[PepId::k1_1L], 1.0);
  EXPECT_EQ(peps[PepId::k3_1], -1.0);
  EXPECT_NEAR(peps[PepId::k3_2], 0.45, 1e-15);
}

double Fmax(PepId id) { return DefaultPepFapTemplates().by_pep[Index(id)].fmax; }

// The signs of the hand-designed set, key and non-key FAPs; the shipped
// (calibrated) set keeps the key FAP signs (checked below).
TEST(Forward, TemplateSignsMatchTable1AndTheFapDirections) {
  const PepFapTemplates& t = test::HandTemplates();
  auto fap_of = [&](PepId id, int fap) { return PepToFaps(t, id, 1.0)[fap]; };
  EXPECT_GT(fap_of(PepId::k1_1L, 33), 0);  // brow raised: raise_l_m_eyebrow up
  EXPECT_GT(fap_of(PepId::k1_1R, 34), 0);
  EXPECT_GT(fap_of(PepId::k1_2L, 37), 0);  // squeezed: toward midline
  EXPECT_GT(fap_of(PepId::k1_2R, 38), 0);
  // "/\": inner end higher than the outer end.
  EXPECT_GT(fap_of(PepId::k1_3L, 31), fap_of(PepId::k1_3L, 35));
  EXPECT_LT(fap_of(PepId::k2_1L, 19), 0);  // eye opens: upper lid up = negative F19
  EXPECT_LT(fap_of(PepId::k2_1L, 21), 0);  // and lower lid down = negative F21
  EXPECT_LT(fap_of(PepId::k2_1R, 20), 0);
  EXPECT_GT(fap_of(PepId::k2_2L, 23), 0);  // look left = positive yaw
  EXPECT_GT(fap_of(PepId::k2_2R, 24), 0);
  EXPECT_GT(fap_of(PepId::k2_3L, 25), 0);  // look down = positive pitch
  EXPECT_LT(fap_of(PepId::k3_1, 5), 0);    // mouth opens: lower lip down = negative F5
  EXPECT_LT(fap_of(PepId::k3_1, 52), 0);
  EXPECT_LT(fap_of(PepId::k3_1, 4), 0);    // and upper lip up = negative F4 (+ is down)
  EXPECT_GT(fap_of(PepId::k3_2, 12), 0);   // corners up
  EXPECT_GT(fap_of(PepId::k3_2, 13), 0);
  EXPECT_GT(fap_of(PepId::k3_2, 59), 0);
  EXPECT_GT(fap_of(PepId::k3_3, 16), 0);   // pout: lips forward
  EXPECT_GT(fap_of(PepId::k3_4, 6), 0);    // stretched out: both corners outward
  EXPECT_GT(fap_of(PepId::k3_4, 7), 0);
  EXPECT_GT(fap_of(PepId::k4_1, 3), 0);    // jaw lowered: open_jaw
  EXPECT_LT(fap_of(PepId::k4_2, 15), 0);   // jaw left = negative shift_jaw (+ is right)
  // A PEP moves only the FAPs of its own group.
  for (const PepInfo& p : PepTable()) {
    const Faps f = PepToFaps(t, p.id, 1.0);
    for (int n = 1; n <= kFapCount; ++n) {
      if (f[n] != 0.0) {
        EXPECT_TRUE(InGroup(p.id, n)) << p.code << " moves F" << n;
      }
    }
    EXPECT_EQ(f[p.key_fap], t.by_pep[Index(p.id)].fmax) << p.code;  // Eq. 1: F_key = PEP * Fmax
  }
}

TEST(Forward, ShippedTemplatesKeepTheKeyFapSigns) {
  for (const PepInfo& p : PepTable()) {
    EXPECT_EQ(std::signbit(DefaultPepFapTemplates().by_pep[Index(p.id)].fmax),
              std::signbit(test::HandTemplates().by_pep[Index(p.id)].fmax))
        << p.code;
  }
}

TEST(Forward, ContributionsOfDifferentPepsAreSummed) {
  const PepFapTemplates& t = DefaultPepFapTemplates();
  Peps peps;
  peps[PepId::k1_1L] = 0.5;
  peps[PepId::k1_3L] = -0.25;
  peps[PepId::k3_1] = 0.8;
  peps[PepId::k4_1] = 0.6;
  const Faps sum = PepsToFaps(t, peps);
  Faps expected;
  for (PepId id : {PepId::k1_1L, PepId::k1_3L, PepId::k3_1, PepId::k4_1}) {
    const Faps one = PepToFaps(t, id, peps[id]);
    for (int n = 1; n <= kFapCount; ++n) expected[n] += one[n];
  }
  for (int n = 1; n <= kFapCount; ++n) EXPECT_NEAR(sum[n], expected[n], 1e-12) << "F" << n;
  // F31 gets both brow PEPs: alpha(1.1L -> F31) * 0.5 * fmax(1.1L) + (-0.25) * fmax(1.3L).
  double alpha31 = 0;
  for (const FapAlpha& a : t.by_pep[Index(PepId::k1_1L)].alphas) {
    if (a.fap == 31) alpha31 = a.alpha;
  }
  ASSERT_NE(alpha31, 0.0);
  EXPECT_NEAR(sum[31], alpha31 * 0.5 * Fmax(PepId::k1_1L) - 0.25 * Fmax(PepId::k1_3L), 1e-9);
  EXPECT_NE(sum[31], 0.0);
  EXPECT_NE(sum[3], 0.0);  // 4.1 (jaw) and 3.1 (lips) both present
  EXPECT_NE(sum[5], 0.0);
}

// Coefficients drawn at random; PADs uniform in the box.
struct Synthetic {
  PadPepCoefficients truth;
  std::vector<Pad> pads;
  std::vector<double> y;
};

Synthetic MakeSynthetic(int n, double noise_sd, uint64_t seed, bool quadratic) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0.0, noise_sd > 0 ? noise_sd : 1.0);
  Synthetic s;
  for (int k = 0; k < 3; ++k) {
    s.truth.a[k] = quadratic ? 0.5 * u(rng) : 0.0;
    s.truth.b[k] = u(rng);
  }
  s.truth.d = 0.2 * u(rng);
  for (int i = 0; i < n; ++i) {
    Pad p{u(rng), u(rng), u(rng)};
    s.pads.push_back(p);
    s.y.push_back(PredictPep(s.truth, p) + (noise_sd > 0 ? g(rng) : 0.0));
  }
  return s;
}

TEST(Fit, ExactRecoveryFromNoiseFreeRows) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const Synthetic s = MakeSynthetic(30, 0.0, seed, true);
    auto c = FitPep(s.pads, s.y, ModelOrder::kQuadratic);
    ASSERT_TRUE(c.ok()) << c.error().message;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(c->a[k], s.truth.a[k], 1e-10);
      EXPECT_NEAR(c->b[k], s.truth.b[k], 1e-10);
    }
    EXPECT_NEAR(c->d, s.truth.d, 1e-10);
    EXPECT_LT(c->residual_sd, 1e-10);
  }
}

TEST(Fit, CloseRecoveryFromNoisyRows) {
  const double sd = 0.05;
  const Synthetic s = MakeSynthetic(2000, sd, 7, true);
  auto c = FitPep(s.pads, s.y, ModelOrder::kQuadratic);
  ASSERT_TRUE(c.ok());
  // Standard errors are about sd / sqrt(n * var(x)) ~ 0.003 here; allow 5x.
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(c->a[k], s.truth.a[k], 0.02) << k;
    EXPECT_NEAR(c->b[k], s.truth.b[k], 0.015) << k;
  }
  EXPECT_NEAR(c->d, s.truth.d, 0.015);
  EXPECT_NEAR(c->residual_sd, sd, 0.005);
}

TEST(Fit, LinearOrderHasNoQuadraticTermAndQuadraticFitsQuadraticDataBetter) {
  const Synthetic s = MakeSynthetic(200, 0.01, 11, true);
  auto lin = FitPep(s.pads, s.y, ModelOrder::kLinear);
  auto quad = FitPep(s.pads, s.y, ModelOrder::kQuadratic);
  ASSERT_TRUE(lin.ok() && quad.ok());
  EXPECT_EQ(lin->a, (std::array<double, 3>{0, 0, 0}));
  EXPECT_LT(quad->residual_sd, lin->residual_sd);
  const Synthetic l = MakeSynthetic(50, 0.0, 12, false);
  auto exact = FitPep(l.pads, l.y, ModelOrder::kLinear);
  ASSERT_TRUE(exact.ok());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(exact->b[k], l.truth.b[k], 1e-10);
}

TEST(Fit, QuadraticRidgeShrinksTheQuadraticTermTowardTheLinearFit) {
  const Synthetic s = MakeSynthetic(200, 0.01, 13, true);
  auto plain = FitPep(s.pads, s.y, ModelOrder::kQuadratic);
  auto zero = FitPep(s.pads, s.y, ModelOrder::kQuadratic, 0.0);
  auto lin = FitPep(s.pads, s.y, ModelOrder::kLinear);
  ASSERT_TRUE(plain.ok() && zero.ok() && lin.ok());
  // Ridge 0 is plain least squares, bit for bit.
  EXPECT_EQ(zero->a, plain->a);
  EXPECT_EQ(zero->b, plain->b);
  EXPECT_EQ(zero->d, plain->d);
  EXPECT_EQ(zero->residual_sd, plain->residual_sd);
  // Growing ridge: |a| falls, the in-sample residual grows (it stays the RMS
  // of the data residual: the penalty rows are not counted).
  double last_norm = std::numeric_limits<double>::infinity(), last_sd = 0.0;
  for (double ridge : {0.0, 0.001, 0.01, 0.1, 1.0, 10.0}) {
    auto c = FitPep(s.pads, s.y, ModelOrder::kQuadratic, ridge);
    ASSERT_TRUE(c.ok());
    const double norm = std::hypot(c->a[0], c->a[1], c->a[2]);
    EXPECT_LT(norm, last_norm) << ridge;
    EXPECT_GE(c->residual_sd, last_sd) << ridge;
    last_norm = norm;
    last_sd = c->residual_sd;
  }
  // A huge ridge approaches the linear fit; an infinite one is the linear fit.
  auto huge = FitPep(s.pads, s.y, ModelOrder::kQuadratic, 1e9);
  auto inf = FitPep(s.pads, s.y, ModelOrder::kQuadratic, std::numeric_limits<double>::infinity());
  ASSERT_TRUE(huge.ok() && inf.ok());
  EXPECT_EQ(inf->a, (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(inf->b, lin->b);
  EXPECT_EQ(inf->d, lin->d);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(huge->a[k], 0.0, 1e-6);
    EXPECT_NEAR(huge->b[k], lin->b[k], 1e-6);
  }
  EXPECT_NEAR(huge->d, lin->d, 1e-6);
  // The linear order has no quadratic coefficients to shrink.
  auto lin_ridge = FitPep(s.pads, s.y, ModelOrder::kLinear, 0.5);
  ASSERT_TRUE(lin_ridge.ok());
  EXPECT_EQ(lin_ridge->b, lin->b);
  EXPECT_EQ(lin_ridge->d, lin->d);
}

TEST(Fit, UnderdeterminedRowsFail) {
  const Synthetic s = MakeSynthetic(5, 0.0, 3, true);
  EXPECT_FALSE(FitPep(s.pads, s.y, ModelOrder::kQuadratic).ok());
  // Many rows, but every PAD the same: rank 1.
  std::vector<Pad> same(20, Pad{0.1, 0.2, 0.3});
  std::vector<double> y(20, 0.5);
  auto r = FitPep(same, y, ModelOrder::kLinear);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("rank"), std::string::npos);
}

TEST(Fit, PearsonOnHandComputedValues) {
  EXPECT_NEAR(PearsonCorrelation({1, 2, 3, 4}, {2, 4, 6, 8}), 1.0, 1e-15);
  EXPECT_NEAR(PearsonCorrelation({1, 2, 3, 4}, {8, 6, 4, 2}), -1.0, 1e-15);
  // x = 1,2,3; y = 1,3,2: cov = 0.5 (sum of products of deviations 1), sx = sy = 1.
  EXPECT_NEAR(PearsonCorrelation({1, 2, 3}, {1, 3, 2}), 0.5, 1e-15);
  EXPECT_TRUE(std::isnan(PearsonCorrelation({1, 1, 1}, {1, 2, 3})));
}

TEST(Fit, GroupedKFoldCoversEveryGroupInEveryFold) {
  std::vector<std::string> groups;
  for (int s = 0; s < 10; ++s) {
    for (int i = 0; i < 19 + (s % 3); ++i) groups.push_back("S" + std::to_string(s));
  }
  auto folds = GroupedKFold(groups, 10, 2007);
  ASSERT_TRUE(folds.ok()) << folds.error().message;
  ASSERT_EQ(folds->size(), 10u);
  std::vector<int> seen(groups.size(), 0);
  for (const auto& f : *folds) {
    std::set<std::string> covered;
    for (size_t i : f) {
      seen[i]++;
      covered.insert(groups[i]);
    }
    EXPECT_EQ(covered.size(), 10u);
    EXPECT_GE(f.size(), 19u);
    EXPECT_LE(f.size(), 22u);
  }
  for (int c : seen) EXPECT_EQ(c, 1);  // a partition: every row in exactly one fold
  // Reproducible for a seed, different for another.
  EXPECT_EQ(*folds, *GroupedKFold(groups, 10, 2007));
  EXPECT_NE(*folds, *GroupedKFold(groups, 10, 2008));
  // A group with fewer rows than folds cannot cover every fold.
  groups.push_back("lonely");
  auto bad = GroupedKFold(groups, 10, 1);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("lonely"), std::string::npos);
}

TEST(Fit, SeededShuffleIsAPermutationAndReproducible) {
  std::vector<size_t> v(50), w;
  for (size_t i = 0; i < v.size(); ++i) v[i] = i;
  w = v;
  SeededShuffle(&v, 42);
  SeededShuffle(&w, 42);
  EXPECT_EQ(v, w);
  std::set<size_t> s(v.begin(), v.end());
  EXPECT_EQ(s.size(), 50u);
  std::vector<size_t> id(50);
  for (size_t i = 0; i < id.size(); ++i) id[i] = i;
  EXPECT_NE(v, id);
}

TEST(Fit, ReadSamplesReportsLineAndColumn) {
  const std::string path = ::testing::TempDir() + "/padface_rows.csv";
  std::string text = "P,A,D";
  for (const PepInfo& p : PepTable()) text += "," + std::string(p.code);
  text += "\n0.1,0.2,0.3";
  for (int i = 0; i < kPepCount; ++i) text += ",0";
  text += "\n0.1,oops,0.3";
  for (int i = 0; i < kPepCount; ++i) text += ",0";
  text += "\n";
  FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs(text.c_str(), f);
  std::fclose(f);
  auto r = ReadPadPepSamples(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(":3: A:"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace padface
