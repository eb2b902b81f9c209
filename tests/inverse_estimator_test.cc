// Tests of the inverse (PadEstimator, PadFilter, the residual functors) on
// synthetic models. Figures (errors, success rates, coverage, lag) are
// printed with the prefix "[figures]" so that a run documents them.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "inverse_synthetic.h"
#include "padface/core/emotion_words.h"
#include "padface/inverse/estimator.h"
#include "padface/inverse/residuals.h"
#include "padface/synth/forward.h"

namespace padface {
using synth::PredictPep;
using inverse::CovarianceMethod;
using inverse::EstimatorOptions;
using inverse::FrameObjective;
using inverse::FrameResiduals;
using inverse::GaussianPadPrior;
using inverse::PadEstimate;
using inverse::PadEstimator;
using inverse::PadFilter;
using inverse::PadFilterOptions;
using inverse::PadPrior;
using inverse::PadPriorMixture;
using inverse::PepResidual;
using inverse::PriorKind;
using inverse::RobustLoss;
namespace {

using test::AddOutliers;
using test::DropPeps;
using test::Observe;
using test::RandomModel;
using test::RandomPad;

// Named tolerances.
constexpr double kNoiseFreeTolerance = 1e-6;   // PAD units
constexpr double kObjectiveTolerance = 1e-9;   // relative, same E two ways
constexpr double kCovarianceTolerance = 1e-8;  // GN vs ceres::Covariance, relative
const std::vector<const ceres::Manifold*>* const kNoManifolds = nullptr;  // Euclidean

ceres::NumericDiffOptions CheckerOptions() {
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-3;
  return nd;
}

PadEstimator MakeEstimator(const PadPepModel& m, const EstimatorOptions& o = {}) {
  auto e = PadEstimator::Create(m, o);
  EXPECT_TRUE(e.ok()) << (e.ok() ? "" : e.error().message);
  return *e;
}

// E(x) written out again here from the class comment, independently of the
// estimator's code (forward model from padface_synth): the tests' reference.
double ReferenceObjective(const PadPepModel& m, const PepObservation& o, const EstimatorOptions& eo,
                          const Pad& x) {
  const double k = eo.loss_scale;
  double e = 0.0;
  for (int i = 0; i < kPepCount; ++i) {
    const double c = o.confidence[PepAt(i)];
    if (c < eo.min_confidence || c <= 0) continue;
    const double y = o.value[PepAt(i)];
    const double diff = std::clamp(PredictPep(m.by_pep[i], x), -1.0, 1.0) - y;
    const double s = diff * diff / (m.by_pep[i].residual_sd * m.by_pep[i].residual_sd);
    double rho = s;
    if (eo.loss == RobustLoss::kHuber) rho = s <= k * k ? s : 2 * k * std::sqrt(s) - k * k;
    if (eo.loss == RobustLoss::kCauchy) rho = k * k * std::log1p(s / (k * k));
    e += 0.5 * c * rho;
  }
  for (int j = 0; j < 3; ++j) {
    const double r = (x[j] - eo.neutral[j]) / eo.neutral_sd;
    e += 0.5 * r * r;
  }
  return e;
}

// Coordinate pattern search inside the box from `x` (no derivatives, no Ceres).
Pad PatternSearch(const std::function<double(const Pad&)>& f, Pad x, double step) {
  double fx = f(x);
  while (step > 1e-9) {
    bool moved = false;
    for (int k = 0; k < 3; ++k) {
      for (double dir : {-1.0, 1.0}) {
        Pad y = x;
        y[k] = std::clamp(y[k] + dir * step, -1.0, 1.0);
        const double fy = f(y);
        if (fy < fx) {
          x = y;
          fx = fy;
          moved = true;
        }
      }
    }
    if (!moved) step *= 0.5;
  }
  return x;
}

struct GridResult {
  double best_cost;
  Pad best;
  int local_minima;  // distinct discrete local minima of the grid
};

// Dense grid over the box (n^3 points), the lowest few discrete local minima
// refined by pattern search.
GridResult DenseGridMinimum(const std::function<double(const Pad&)>& f, int n) {
  std::vector<double> v(n * n * n);
  auto at = [n](int i) { return -1.0 + 2.0 * i / (n - 1); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) v[(i * n + j) * n + k] = f(Pad{at(i), at(j), at(k)});
  std::vector<int> minima;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const int idx = (i * n + j) * n + k;
        bool is_min = true;
        for (int di = -1; di <= 1 && is_min; ++di)
          for (int dj = -1; dj <= 1 && is_min; ++dj)
            for (int dk = -1; dk <= 1 && is_min; ++dk) {
              const int a = i + di, b = j + dj, c = k + dk;
              if (a < 0 || b < 0 || c < 0 || a >= n || b >= n || c >= n) continue;
              if (v[(a * n + b) * n + c] < v[idx]) is_min = false;
            }
        if (is_min) minima.push_back(idx);
      }
  std::sort(minima.begin(), minima.end(), [&](int l, int r) { return v[l] < v[r]; });
  GridResult g{std::numeric_limits<double>::infinity(), Pad{}, static_cast<int>(minima.size())};
  for (size_t m = 0; m < minima.size() && m < 4; ++m) {
    const int idx = minima[m];
    const Pad start{at(idx / (n * n)), at((idx / n) % n), at(idx % n)};
    const Pad x = PatternSearch(f, start, 1.0 / (n - 1));
    const double fx = f(x);
    if (fx < g.best_cost) g = GridResult{fx, x, g.local_minima};
  }
  return g;
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

// ------------------------------------------------------------------ functors

TEST(InverseResiduals, PepResidualGradientChecked) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  const ceres::NumericDiffOptions nd = CheckerOptions();
  int checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    PadPepCoefficients c;
    for (int k = 0; k < 3; ++k) {
      c.a[k] = u(rng);
      c.b[k] = u(rng);
    }
    c.d = 0.2 * u(rng);
    c.residual_sd = 0.05 + 0.2 * std::abs(u(rng));
    const double y = trial % 3 == 0 ? 1.0 : trial % 3 == 1 ? -1.0 : std::clamp(u(rng), -0.99, 0.99);
    const Pad x = RandomPad(rng, 1.0);
    // GradientChecker differentiates numerically by Ridders' method from a
    // relative step of 1e-3: keep the probe that far from the clamp's kinks.
    if (std::abs(std::abs(PredictPep(c, x)) - 1.0) < 0.05) continue;
    std::unique_ptr<ceres::CostFunction> cost(PepResidual::Create(c, y));
    ceres::GradientChecker checker(cost.get(), kNoManifolds, nd);
    ceres::GradientChecker::ProbeResults results;
    const double xp[3] = {x.p, x.a, x.d};
    const double* params[] = {xp};
    const bool ok = checker.Probe(params, 1e-7, &results);
    EXPECT_TRUE(ok) << results.error_log;
    ++checked;
  }
  EXPECT_GT(checked, 200);
}

TEST(InverseResiduals, GaussianPadPriorGradientChecked) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  const ceres::NumericDiffOptions nd = CheckerOptions();
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix3d l;
    for (int i = 0; i < 9; ++i) l.data()[i] = u(rng);
    const Eigen::Matrix3d s = l + 3 * Eigen::Matrix3d::Identity();
    std::unique_ptr<ceres::CostFunction> cost(GaussianPadPrior::Create(RandomPad(rng, 1), s));
    ceres::GradientChecker checker(cost.get(), kNoManifolds, nd);
    ceres::GradientChecker::ProbeResults results;
    const Pad x = RandomPad(rng, 1);
    const double xp[3] = {x.p, x.a, x.d};
    const double* params[] = {xp};
    EXPECT_TRUE(checker.Probe(params, 1e-7, &results)) << results.error_log;
  }
}

// A noisy observation of a random PAD with two outliers, one PEP at
// confidence 0.3 and one missing.
PepObservation MixedObservation(const PadPepModel& m, std::mt19937_64& rng) {
  PepObservation o = Observe(m, RandomPad(rng, 0.9), 1.0, rng);
  AddOutliers(&o, 2, rng);
  o.confidence[PepId::k3_2] = 0.3;
  o.confidence[PepId::k1_2L] = 0.0;
  return o;
}

TEST(InverseResiduals, FrameResidualsGradientCheckedForEveryLoss) {
  std::mt19937_64 rng(3);
  const ceres::NumericDiffOptions nd = CheckerOptions();
  for (int loss = 0; loss < 3; ++loss) {
    for (int trial = 0; trial < 40; ++trial) {
      const PadPepModel m = RandomModel(rng, 0.5, 0.05, 0.2);
      const PepObservation o = MixedObservation(m, rng);
      FrameResiduals frame(loss, 2.0, Pad{0.1, -0.1, 0}, Eigen::Matrix3d::Identity() / 0.6);
      std::vector<int> used;
      for (int i = 0; i < kPepCount; ++i) {
        const double c = o.confidence[PepAt(i)];
        if (c == 0) continue;
        frame.SetPep(i, m.by_pep[i], o.value[PepAt(i)], c);
        used.push_back(i);
      }
      ceres::AutoDiffCostFunction<FrameResiduals, FrameResiduals::kResiduals, 3> cost(
          new FrameResiduals(frame));
      ceres::GradientChecker checker(&cost, kNoManifolds, nd);
      ceres::GradientChecker::ProbeResults results;
      // Probe away (by Ridders' steps) from the Huber knee |z| = 2 and the
      // clamp's kinks f = +-1: the residuals are not smooth there.
      Pad x;
      for (int tries = 0; tries < 1000; ++tries) {
        x = RandomPad(rng, 1.0);
        bool far = true;
        for (int i : used) {
          const double f = PredictPep(m.by_pep[i], x);
          const double z = (std::clamp(f, -1.0, 1.0) - o.value[PepAt(i)]) / m.by_pep[i].residual_sd;
          far = far && std::abs(std::abs(z) - 2.0) > 0.3 && std::abs(std::abs(f) - 1.0) > 0.05;
        }
        if (far) break;
      }
      const double xp[3] = {x.p, x.a, x.d};
      const double* params[] = {xp};
      EXPECT_TRUE(checker.Probe(params, 1e-6, &results))
          << "loss " << loss << ": " << results.error_log;
    }
  }
}

// FrameObjective (the screening descents' E with its exact derivatives):
// its value is the reference E, its gradient J^T r of FrameResiduals by
// automatic differentiation, its Hessian the derivative of that gradient
// (central differences), for every loss, with low-confidence PEPs, outliers
// and PEPs beyond the clamp.
TEST(InverseResiduals, FrameObjectiveDerivativesMatchAutodiff) {
  std::mt19937_64 rng(32);
  using Jet = ceres::Jet<double, 3>;
  int clamped = 0, checked = 0;
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    EstimatorOptions eo;
    eo.loss = loss;
    eo.loss_scale = 2.0;
    for (int trial = 0; trial < 60; ++trial) {
      const PadPepModel m = RandomModel(rng, 0.8, 0.05, 0.2);
      const PepObservation o = MixedObservation(m, rng);
      const Pad mean{0.1, -0.1, 0.05};
      Eigen::Matrix3d s = Eigen::Matrix3d::Identity() / 0.6;
      s(0, 1) = 0.3;
      FrameResiduals frame(static_cast<int>(loss), eo.loss_scale, mean, s);
      FrameObjective objective(static_cast<int>(loss), eo.loss_scale, mean, s.transpose() * s);
      for (int i = 0; i < kPepCount; ++i) {
        const double c = o.confidence[PepAt(i)];
        if (c == 0) continue;
        frame.SetPep(i, m.by_pep[i], o.value[PepAt(i)], c);
        objective.AddPep(m.by_pep[i], o.value[PepAt(i)], c);
      }
      // Away from the Huber knee and the clamp's kinks (not smooth there).
      Pad x;
      for (int tries = 0; tries < 1000; ++tries) {
        x = RandomPad(rng, 1.0);
        bool far = true;
        for (int i = 0; i < kPepCount; ++i) {
          if (o.confidence[PepAt(i)] == 0) continue;
          const double f = PredictPep(m.by_pep[i], x);
          const double z = (std::clamp(f, -1.0, 1.0) - o.value[PepAt(i)]) / m.by_pep[i].residual_sd;
          far = far && std::abs(std::abs(z) - 2.0) > 0.05 && std::abs(std::abs(f) - 1.0) > 1e-3;
        }
        if (far) break;
      }
      for (int i = 0; i < kPepCount; ++i) clamped += std::abs(PredictPep(m.by_pep[i], x)) > 1.0;
      const Eigen::Vector3d xv(x.p, x.a, x.d);
      const Jet xj[3] = {Jet(x.p, 0), Jet(x.a, 1), Jet(x.d, 2)};
      Jet r[FrameResiduals::kResiduals];
      frame(xj, r);
      double e_auto = 0;
      Eigen::Vector3d g_auto = Eigen::Vector3d::Zero();
      for (const Jet& ri : r) {
        e_auto += 0.5 * ri.a * ri.a;
        g_auto += ri.a * ri.v;
      }
      EXPECT_NEAR(objective.Value(xv), e_auto, 1e-10 * (1 + e_auto));
      Eigen::Vector3d g;
      Eigen::Matrix3d h;
      objective.Derivatives(xv, &g, &h);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(g(k), g_auto(k), 1e-8 * (1 + g_auto.norm()));
      const double step = 1e-6;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d gp, gm;
        Eigen::Matrix3d unused;
        objective.Derivatives(xv + step * Eigen::Vector3d::Unit(k), &gp, &unused);
        objective.Derivatives(xv - step * Eigen::Vector3d::Unit(k), &gm, &unused);
        const Eigen::Vector3d column = (gp - gm) / (2 * step);
        for (int j = 0; j < 3; ++j) {
          EXPECT_NEAR(h(j, k), column(j), 1e-4 * (1 + h.norm())) << "loss " << int(loss) << " trial " << trial;
        }
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 180);
  EXPECT_GT(clamped, 20);  // PEPs beyond the clamp were part of it
}

// The estimator's E, 1/2 |FrameResiduals|^2, the Ceres problem's cost and the
// tests' reference formula agree at arbitrary points.
TEST(InverseResiduals, ObjectiveAgreesFourWays) {
  std::mt19937_64 rng(4);
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    EstimatorOptions eo;
    eo.loss = loss;
    for (int trial = 0; trial < 30; ++trial) {
      const PadPepModel m = RandomModel(rng, 0.8, 0.05, 0.2);
      PepObservation o = Observe(m, RandomPad(rng, 1.0), 1.0, rng);
      AddOutliers(&o, 2, rng);
      o.confidence[PepId::k2_1L] = 0.4;
      const PadEstimator est = MakeEstimator(m, eo);
      const Pad x = RandomPad(rng, 1.0);
      const double ref = ReferenceObjective(m, o, eo, x);
      EXPECT_NEAR(est.Objective(o, est.NeutralPrior(), x), ref, kObjectiveTolerance * ref);

      FrameResiduals frame(static_cast<int>(loss), eo.loss_scale, eo.neutral,
                           Eigen::Matrix3d::Identity() / eo.neutral_sd);
      ceres::Problem problem;
      double xp[3] = {x.p, x.a, x.d};
      for (int i = 0; i < kPepCount; ++i) {
        const double y = o.value[PepAt(i)], c = o.confidence[PepAt(i)];
        frame.SetPep(i, m.by_pep[i], y, c);
        ceres::LossFunction* rho = nullptr;
        if (loss == RobustLoss::kHuber) rho = new ceres::HuberLoss(eo.loss_scale);
        if (loss == RobustLoss::kCauchy) rho = new ceres::CauchyLoss(eo.loss_scale);
        problem.AddResidualBlock(PepResidual::Create(m.by_pep[i], y),
                                 new ceres::ScaledLoss(rho, c, ceres::TAKE_OWNERSHIP), xp);
      }
      problem.AddResidualBlock(
          GaussianPadPrior::Create(eo.neutral, Eigen::Matrix3d::Identity() / eo.neutral_sd),
          nullptr, xp);
      double r[FrameResiduals::kResiduals];
      frame(xp, r);
      double folded = 0;
      for (double v : r) folded += 0.5 * v * v;
      EXPECT_NEAR(folded, ref, kObjectiveTolerance * ref);
      double ceres_cost = 0;
      problem.Evaluate(ceres::Problem::EvaluateOptions(), &ceres_cost, nullptr, nullptr, nullptr);
      EXPECT_NEAR(ceres_cost, ref, kObjectiveTolerance * ref);
    }
  }
}

// ------------------------------------------------------------------ options

TEST(InverseEstimator, OptionsValidatedOnce) {
  const PadPepModel m = DefaultPadPepModel();
  auto expect_bad = [&](EstimatorOptions o, const char* field) {
    auto e = PadEstimator::Create(m, o);
    ASSERT_FALSE(e.ok()) << field;
    EXPECT_NE(e.error().message.find(field), std::string::npos) << e.error().message;
  };
  EstimatorOptions o;
  o.loss_scale = 0;
  expect_bad(o, "loss_scale");
  o = {};
  o.neutral = Pad{1.5, 0, 0};
  expect_bad(o, "neutral");
  o = {};
  o.neutral_sd = -1;
  expect_bad(o, "neutral_sd");
  o = {};
  o.min_confidence = 2;
  expect_bad(o, "min_confidence");
  o = {};
  o.grid_points_per_axis = 1;
  expect_bad(o, "grid_points_per_axis");
  o = {};
  o.max_local_solves = 0;
  expect_bad(o, "max_local_solves");
  o = {};
  o.max_iterations = 0;
  expect_bad(o, "max_iterations");
  o = {};
  o.outlier_z = 0;
  expect_bad(o, "outlier_z");
  EXPECT_TRUE(EstimatorOptions{}.Validate().ok());

  PadPepModel bad = m;
  bad.by_pep[Index(PepId::k3_2)].residual_sd = 0;
  auto e = PadEstimator::Create(bad, {});
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("3.2"), std::string::npos) << e.error().message;

  PadFilterOptions fo;
  fo.drift_sd_per_sqrt_s = 0;
  EXPECT_FALSE(PadFilter::Create(MakeEstimator(m), fo).ok());
  EstimatorOptions no_cov;
  no_cov.compute_covariance = false;
  fo = {};
  fo.temporal = true;
  EXPECT_FALSE(PadFilter::Create(MakeEstimator(m, no_cov), fo).ok());
}

TEST(InverseEstimator, SummaryDefaultsSayNotRun) {
  const PadEstimate e;
  EXPECT_EQ(e.solver.message, "not run");
  EXPECT_EQ(e.solver.local_solves, 0);
  EXPECT_FALSE(e.solver.covariance_ok);
  EXPECT_TRUE(std::isnan(e.sigma.p));
  EXPECT_TRUE(std::isnan(e.cost));
}

// ------------------------------------------------------------------ round trip

// Noise-free PEPs (clamped ones included) are explained exactly by the true PAD:
// with a model whose residual_sd says "noise-free" (1e-4), the prior's pull is
// negligible and the estimate recovers the PAD.
TEST(InverseEstimator, NoiseFreeRecoveryInsideTheBox) {
  std::mt19937_64 rng(5);
  double max_err = 0;
  int clamped = 0, total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const PadPepModel m = RandomModel(rng, trial % 3 == 0 ? 0.0 : 0.6, 1e-4, 1e-4);
    const PadEstimator est = MakeEstimator(m);
    const Pad truth = RandomPad(rng, 0.98);
    const PepObservation o = Observe(m, truth, 0.0, rng);
    for (int i = 0; i < kPepCount; ++i) clamped += std::abs(o.value[PepAt(i)]) >= 1.0;
    total += kPepCount;
    const PadEstimate e = est.Estimate(o);
    const double err = Distance(e.pad, truth);
    max_err = std::max(max_err, err);
    EXPECT_LT(err, kNoiseFreeTolerance)
        << "trial " << trial << " truth " << FormatPad(truth, 4) << " got " << FormatPad(e.pad, 8)
        << " E(truth) " << est.Objective(o, est.NeutralPrior(), truth) << " E(got) " << e.cost
        << " solves " << e.solver.local_solves << " it " << e.solver.iterations << " starts "
        << e.solver.starts_considered << " " << e.solver.message;
  }
  std::printf(
      "[figures] noise-free recovery: max |error| %.2e over 300 random models "
      "(%.1f%% of PEPs clamped at +-1)\n",
      max_err, 100.0 * clamped / total);
  // With a realistic residual_sd (0.1) the weak prior toward neutral biases the
  // estimate slightly: report how much.
  std::vector<double> bias;
  for (int trial = 0; trial < 200; ++trial) {
    const PadPepModel m = RandomModel(rng, 0.6, 0.1, 0.1);
    const Pad truth = RandomPad(rng, 0.9);
    bias.push_back(Distance(MakeEstimator(m).Estimate(Observe(m, truth, 0.0, rng)).pad, truth));
  }
  std::printf("[figures] noise-free, residual_sd 0.1: prior bias median %.4f, p90 %.4f\n",
              Percentile(bias, 0.5), Percentile(bias, 0.9));
  EXPECT_LT(Percentile(bias, 0.9), 0.05);
}

struct RoundTripFigures {
  double rms;         // RMS error per dimension, over P, A, D
  double median;      // median Euclidean error
  double p90;         // 90th percentile Euclidean error
  double mean_sigma;  // mean reported sigma per dimension
};

RoundTripFigures RoundTrip(double sd, int outliers, int missing, RobustLoss loss, uint64_t seed) {
  std::mt19937_64 rng(seed);
  EstimatorOptions eo;
  eo.loss = loss;
  std::vector<double> err;
  double sq = 0, sig = 0;
  const int n = 400;
  for (int trial = 0; trial < n; ++trial) {
    const PadPepModel m = RandomModel(rng, 0.5, sd, sd);
    const PadEstimator est = MakeEstimator(m, eo);
    const Pad truth = RandomPad(rng, 0.9);
    PepObservation o = Observe(m, truth, 1.0, rng);
    AddOutliers(&o, outliers, rng);
    DropPeps(&o, missing, rng);
    const PadEstimate e = est.Estimate(o);
    err.push_back(Distance(e.pad, truth));
    for (int k = 0; k < 3; ++k) sq += (e.pad[k] - truth[k]) * (e.pad[k] - truth[k]);
    sig += (e.sigma.p + e.sigma.a + e.sigma.d) / 3;
  }
  return {std::sqrt(sq / (3 * n)), Percentile(err, 0.5), Percentile(err, 0.9), sig / n};
}

TEST(InverseEstimator, RoundTripWithNoiseOutliersAndMissingPeps) {
  std::printf(
      "[figures] round trip PAD -> PEPs (random quadratic models, PAD uniform in "
      "[-0.9, 0.9]^3, noise sd = residual_sd) -> PAD, 400 trials each:\n");
  std::printf("[figures] %-6s %-9s %-8s %-7s %9s %9s %9s %11s\n", "noise", "outliers", "missing",
              "loss", "rms/dim", "median", "p90", "mean sigma");
  const char* names[] = {"none", "huber", "cauchy"};
  for (double sd : {0.02, 0.05, 0.1, 0.2}) {
    const RoundTripFigures clean = RoundTrip(sd, 0, 0, RobustLoss::kCauchy, 10);
    const RoundTripFigures out = RoundTrip(sd, 2, 0, RobustLoss::kCauchy, 10);
    const RoundTripFigures out_ls = RoundTrip(sd, 2, 0, RobustLoss::kNone, 10);
    const RoundTripFigures miss = RoundTrip(sd, 0, 4, RobustLoss::kCauchy, 10);
    const RoundTripFigures both = RoundTrip(sd, 2, 4, RobustLoss::kCauchy, 10);
    auto row = [&](const RoundTripFigures& f, int o, int mi, RobustLoss l) {
      std::printf("[figures] %-6.2f %-9d %-8d %-7s %9.4f %9.4f %9.4f %11.4f\n", sd, o, mi,
                  names[static_cast<int>(l)], f.rms, f.median, f.p90, f.mean_sigma);
    };
    row(clean, 0, 0, RobustLoss::kCauchy);
    row(out, 2, 0, RobustLoss::kCauchy);
    row(out_ls, 2, 0, RobustLoss::kNone);
    row(miss, 0, 4, RobustLoss::kCauchy);
    row(both, 2, 4, RobustLoss::kCauchy);
    // Honest sigmas: the median Euclidean error of a 3-d Gaussian with sd
    // sigma per axis is 1.54 sigma.
    EXPECT_LT(clean.median, 1.3 * 1.54 * clean.mean_sigma) << "noise " << sd;
    EXPECT_GT(clean.median, 0.75 * 1.54 * clean.mean_sigma) << "noise " << sd;
    // Two wild PEPs out of 18 barely move the robust estimate...
    EXPECT_LT(out.median, 1.5 * clean.median + 0.01) << "noise " << sd;
    // ...while they drag the least-squares one.
    EXPECT_GT(out_ls.median, 1.5 * out.median) << "noise " << sd;
    EXPECT_LT(miss.rms, 1.5 * clean.rms) << "noise " << sd;
  }
}

// ------------------------------------------------------------------ global minimum

// On random strongly non-convex models, the estimator's E at its answer is
// never above the minimum of a dense grid search over the box (31^3 points,
// the best grid minima refined by pattern search), with E computed by the
// tests' own formula. Costs are compared, not PADs: distinct PADs can fit
// almost equally well.
TEST(InverseEstimator, FindsTheGlobalMinimum) {
  // quad: the spread of the quadratic coefficients (b ~ U(-1, 1)); 1.5 is far
  // more curved than any fitted PAD-PEP model and clamps a third of the PEPs.
  for (double quad : {0.5, 1.0, 1.5}) {
    std::mt19937_64 rng(6);
    const int n = 100;
    int ok = 0, ok_single = 0, multi = 0;
    double worst_gap = 0;
    for (int trial = 0; trial < n; ++trial) {
      const PadPepModel m = RandomModel(rng, quad, 0.1, 0.25);
      EstimatorOptions eo;
      const PadEstimator est = MakeEstimator(m, eo);
      EstimatorOptions single = eo;  // one descent, from the closed-form start
      single.max_local_solves = 1;
      const PadEstimator est1 = MakeEstimator(m, single);
      PepObservation o = Observe(m, RandomPad(rng, 1.0), 1.5, rng);
      if (trial % 2 == 0) AddOutliers(&o, 1, rng);
      if (trial % 3 == 0) DropPeps(&o, 6, rng);
      auto f = [&](const Pad& x) { return ReferenceObjective(m, o, eo, x); };
      const GridResult g = DenseGridMinimum(f, 31);
      multi += g.local_minima > 1;
      const PadEstimate e = est.Estimate(o);
      ASSERT_TRUE(e.pad.InUnitBox());
      EXPECT_NEAR(f(e.pad), e.cost, 1e-9 * (1 + e.cost));
      const double tol = 1e-7 * (1 + std::abs(g.best_cost));
      const bool found = f(e.pad) <= g.best_cost + tol;
      ok += found;
      ok_single += f(est1.Estimate(o).pad) <= g.best_cost + tol;
      worst_gap = std::max(worst_gap, f(e.pad) - g.best_cost);
      if (!found) {
        std::printf("[figures]   missed (quad %.1f, trial %d): E %.4f at %s, grid E %.4f at %s\n",
                    quad, trial, f(e.pad), FormatPad(e.pad, 3).c_str(), g.best_cost,
                    FormatPad(g.best, 3).c_str());
      }
    }
    std::printf(
        "[figures] global minimum, quadratic spread %.1f: %d/%d found (%.0f%%; worst E gap "
        "%.3f), %d with >1 grid local minimum; one descent only: %d/%d\n",
        quad, ok, n, 100.0 * ok / n, worst_gap, multi, ok_single, n);
    if (quad >= 1.0) {
      EXPECT_GE(multi, n / 2) << "the test models should be non-convex often";
    }
    // Misses are neighbouring minima (a clamped PEP folds E); see the figures.
    EXPECT_GE(ok, quad <= 1.0 ? (99 * n) / 100 : (94 * n) / 100) << "quad " << quad;
  }
}

// A face beyond the model's box: the descent leaves the box, the active set
// holds P at its bound; the answer is on the bound and the box's minimum.
TEST(InverseEstimator, BoundedSolveWhenTheMinimumIsOutsideTheBox) {
  std::mt19937_64 rng(7);
  PadPepModel m = RandomModel(rng, 0.0, 0.02, 0.02);
  for (auto& c : m.by_pep) {  // keep every PEP inside (-1, 1) for P up to 1.4
    for (int k = 0; k < 3; ++k) c.b[k] *= 0.3;
  }
  const PadEstimator est = MakeEstimator(m);
  PepObservation o;
  const Pad beyond{1.4, 0.2, -0.3};
  for (int i = 0; i < kPepCount; ++i) {
    o.value[PepAt(i)] = PredictPep(m.by_pep[i], beyond);
    o.confidence[PepAt(i)] = 1;
  }
  const PadEstimate e = est.Estimate(o);
  EXPECT_EQ(e.solver.at_bounds, 1);
  EXPECT_DOUBLE_EQ(e.pad.p, 1.0);
  EXPECT_TRUE(e.pad.InUnitBox());
  EstimatorOptions eo;
  const GridResult g =
      DenseGridMinimum([&](const Pad& x) { return ReferenceObjective(m, o, eo, x); }, 21);
  EXPECT_LE(e.cost, g.best_cost + 1e-7 * (1 + g.best_cost));
}

// ------------------------------------------------------------------ uncertainty

TEST(InverseEstimator, CovarianceEqualsCeresCovariance) {
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 40; ++trial) {
    const PadPepModel m = RandomModel(rng, 0.6, 0.05, 0.2);
    PepObservation o = Observe(m, RandomPad(rng, 0.9), 1.0, rng);
    AddOutliers(&o, trial % 3, rng);
    o.confidence[PepId::k4_1] = 0.25;
    EstimatorOptions gn, cc;
    cc.covariance_method = CovarianceMethod::kCeres;
    const PadEstimate a = MakeEstimator(m, gn).Estimate(o);
    const PadEstimate b = MakeEstimator(m, cc).Estimate(o);
    ASSERT_TRUE(a.solver.covariance_ok && b.solver.covariance_ok);
    EXPECT_LT(Distance(a.pad, b.pad), 1e-12);
    EXPECT_LT((a.covariance - b.covariance).norm(), kCovarianceTolerance * b.covariance.norm())
        << a.covariance << "\nvs ceres::Covariance\n"
        << b.covariance;
  }
}

TEST(InverseEstimator, NoConfidenceGivesThePriorNeverAConfidentNumber) {
  std::mt19937_64 rng(9);
  const PadPepModel m = RandomModel(rng, 0.5, 0.1, 0.1);
  EstimatorOptions eo;
  eo.neutral = Pad{0.03, -0.04, -0.07};
  const PadEstimator est = MakeEstimator(m, eo);
  PepObservation o = Observe(m, Pad{0.7, 0.5, -0.4}, 1.0, rng);
  for (int i = 0; i < kPepCount; ++i) o.confidence[PepAt(i)] = 0.0;
  const PadEstimate none = est.Estimate(o);
  EXPECT_EQ(none.observed_peps, 0);
  EXPECT_LT(Distance(none.pad, eo.neutral), 1e-9);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(none.sigma[k], eo.neutral_sd, 1e-9);
  EXPECT_TRUE(std::isnan(none.residual_rms));

  // Low confidence everywhere: much larger sigmas than full confidence.
  for (int i = 0; i < kPepCount; ++i) o.confidence[PepAt(i)] = 1.0;
  const PadEstimate full = est.Estimate(o);
  for (int i = 0; i < kPepCount; ++i) o.confidence[PepAt(i)] = 0.01;
  const PadEstimate low = est.Estimate(o);
  std::printf(
      "[figures] sigma P/A/D: confidence 1: %.3f %.3f %.3f; 0.01: %.3f %.3f %.3f; "
      "0: %.3f %.3f %.3f\n",
      full.sigma.p, full.sigma.a, full.sigma.d, low.sigma.p, low.sigma.a, low.sigma.d, none.sigma.p,
      none.sigma.a, none.sigma.d);
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(low.sigma[k], 5 * full.sigma[k]);
    EXPECT_LE(low.sigma[k], eo.neutral_sd + 1e-12);
  }
}

TEST(InverseEstimator, MixturePriorIsTheBestComponentsEstimate) {
  std::mt19937_64 rng(21);
  const PadPepModel m = RandomModel(rng, 0.5, 0.1, 0.1);
  const PadEstimator est = MakeEstimator(m);
  const Pad truth{0.5, 0.3, -0.4};
  const PepObservation o = Observe(m, truth, 1.0, rng);
  PadPrior near, far;
  near.mean = Pad{0.45, 0.35, -0.3};
  near.covariance = 0.04 * Eigen::Matrix3d::Identity();
  far.mean = Pad{-0.6, -0.5, 0.5};
  far.covariance = 0.02 * Eigen::Matrix3d::Identity();
  // One component: the Gaussian estimate, cost shifted by -log w + 1/2 log|Sigma|.
  const PadEstimate single = est.Estimate(o, near, nullptr);
  const PadEstimate one = est.Estimate(o, PadPriorMixture{{0.5}, {near}}, nullptr);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(one.pad[k], single.pad[k], 1e-8);
  EXPECT_NEAR(one.cost, single.cost - std::log(0.5) + 0.5 * std::log(0.04 * 0.04 * 0.04), 1e-8);
  // Two components: the data pick the one they agree with, whatever the order.
  const PadEstimate two = est.Estimate(o, PadPriorMixture{{0.5, 0.5}, {far, near}}, nullptr);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(two.pad[k], single.pad[k], 1e-8);
  EXPECT_LT(Distance(two.pad, truth), 0.2);
  // No PEP observed: the mean of the component with the largest w / sqrt|Sigma|
  // (far: 0.1 / 0.02^1.5 = 35, near: 0.9 / 0.04^1.5 = 113).
  PepObservation none = o;
  for (int i = 0; i < kPepCount; ++i) none.confidence[PepAt(i)] = 0.0;
  const PadEstimate prior_only = est.Estimate(none, PadPriorMixture{{0.1, 0.9}, {far, near}}, nullptr);
  EXPECT_LT(Distance(prior_only.pad, near.mean), kNoiseFreeTolerance);
  // Same weight: the narrower component has the higher density.
  const PadEstimate narrow = est.Estimate(none, PadPriorMixture{{0.5, 0.5}, {far, near}}, nullptr);
  EXPECT_LT(Distance(narrow.pad, far.mean), kNoiseFreeTolerance);
}

// MixtureDecision::kEvidence (issue 13, eighteenth round): on a linear toy
// under a Gaussian loss the PEPs' marginal likelihood under component k is
// in closed form, y ~ N(F m_k + d, F Sigma_k F^T + R) (R the PEP noise, its
// correlation too when the observation carries one); each component's
// `evidence` differs from -log w_k N(y; ...) by one constant, and the
// winner is the component of highest w_k N(y; ...). Weak PEPs between a
// narrow component and a wide one: the joint MAP takes the narrow one (its
// 1/2 log|Sigma_k|), the marginal likelihood the one that explains them.
TEST(InverseEstimator, MixtureEvidenceIsTheMarginalLikelihood) {
  PadPepModel model;
  model.order = 1;
  const std::array<PepId, 3> ids = {PepId::k1_1L, PepId::k1_1R, PepId::k3_2};
  const std::array<std::array<double, 3>, 3> b = {{{0.3, 0.4, -0.1}, {0.35, 0.3, 0.0}, {0.5, 0.1, 0.3}}};
  const std::array<double, 3> sd = {0.3, 0.3, 0.35}, d = {0.02, -0.01, 0.0};
  const std::array<double, 3> y = {0.17, 0.15, 0.20}, c = {0.6, 0.6, 0.5};
  for (int a = 0; a < 3; ++a) {
    PadPepCoefficients& k = model.by_pep[Index(ids[a])];
    k.b = b[a];
    k.d = d[a];
    k.residual_sd = sd[a];
  }
  PepObservation independent;
  for (int a = 0; a < 3; ++a) {
    independent.value[ids[a]] = y[a];
    independent.confidence[ids[a]] = c[a];
  }
  // The same PEPs with the brows sharing part of their error.
  PepObservation shared = independent;
  auto noise = std::make_shared<PepNoiseCorrelation>();
  for (int i = 0; i < kPepCount; ++i) noise->correlation[i * kPepCount + i] = 1.0;
  const double rho = 0.8;
  noise->correlation[Index(ids[0]) * kPepCount + Index(ids[1])] = rho;
  noise->correlation[Index(ids[1]) * kPepCount + Index(ids[0])] = rho;
  for (int a = 0; a < 3; ++a) noise->share[ids[a]] = 0.7;
  shared.correlated_noise = noise;
  PadPrior narrow, wide;
  narrow.mean = Pad{0.0, 0.0, 0.0};
  narrow.covariance = Eigen::Vector3d(0.05 * 0.05, 0.04 * 0.04, 0.04 * 0.04).asDiagonal();
  wide.mean = Pad{0.45, 0.25, 0.1};
  wide.covariance = Eigen::Vector3d(0.15 * 0.15, 0.12 * 0.12, 0.12 * 0.12).asDiagonal();
  const PadPriorMixture mix{{0.5, 0.5}, {narrow, wide}, {}};
  EstimatorOptions map_options, evidence_options;
  map_options.loss = evidence_options.loss = RobustLoss::kNone;
  evidence_options.mixture_decision = inverse::MixtureDecision::kEvidence;
  const PadEstimator by_map = MakeEstimator(model, map_options);
  const PadEstimator by_evidence = MakeEstimator(model, evidence_options);
  for (const PepObservation* obs : {&independent, &shared}) {
    const bool correlated = obs == &shared;
    // Closed form in z units: z = A x - u, noise covariance Cz.
    Eigen::Matrix3d am, cz;
    Eigen::Vector3d u;
    for (int a = 0; a < 3; ++a) {
      for (int k = 0; k < 3; ++k) am(a, k) = b[a][k] / sd[a];
      u(a) = (y[a] - d[a]) / sd[a];
      for (int e = 0; e < 3; ++e) {
        const double r = a == e ? 1.0 : correlated && a + e == 1 ? rho : 0.0;
        cz(a, e) = a == e ? 1.0 / c[a] : r * std::sqrt(0.7 * 0.7 / (c[a] * c[e]));
      }
    }
    std::array<double, 2> closed{};  // -log w_k N(u; A m_k, A Sigma_k A^T + Cz) + log(2 pi)^1.5
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d m(mix.components[k].mean.p, mix.components[k].mean.a, mix.components[k].mean.d);
      const Eigen::Matrix3d s = am * mix.components[k].covariance * am.transpose() + cz;
      const Eigen::Vector3d r = u - am * m;
      closed[k] = -std::log(mix.weights[k]) + 0.5 * r.dot(s.inverse() * r) + 0.5 * std::log(s.determinant());
    }
    const inverse::MixtureEstimate me =
        by_evidence.EstimateMixture(*obs, mix, nullptr, {0.0, 0.0, 0.0});
    ASSERT_EQ(me.components.size(), 2u);
    ASSERT_TRUE(me.components[0].covariance_ok && me.components[1].covariance_ok);
    // Up to the constant 1/2 log|Cz| (the same for both), evidence_k = closed_k.
    EXPECT_NEAR(me.components[1].evidence - me.components[0].evidence, closed[1] - closed[0], 1e-6)
        << (correlated ? "correlated" : "independent");
    const size_t best = closed[1] < closed[0] ? 1 : 0;
    EXPECT_EQ(me.winner, best);
    EXPECT_EQ(best, 1u);  // the toy's point: the PEPs are the wide component's
    // The joint MAP chooses the narrow one here (the decisions differ: not vacuous).
    const inverse::MixtureEstimate mm = by_map.EstimateMixture(*obs, mix, nullptr, {0.0, 0.0, 0.0});
    EXPECT_EQ(mm.winner, 0u) << (correlated ? "correlated" : "independent");
    // The estimate is the winner's minimum; its responsibilities are the
    // evidences: the reported covariance mixes both components' parts.
    EXPECT_NEAR(me.estimate.pad.p, me.components[1].pad.p, 1e-8);
    const double r0 = 1.0 / (1.0 + std::exp(me.components[0].evidence - me.components[1].evidence));
    const double dp = me.components[0].pad.p - me.components[1].pad.p;
    ASSERT_GT(r0, 0.01);  // both parts count
    EXPECT_NEAR(me.estimate.covariance(0, 0),
                r0 * (me.components[0].covariance(0, 0) + dp * dp) +
                    (1 - r0) * me.components[1].covariance(0, 0),
                1e-8);
  }
  // No PEP observed: the evidence is the prior probability, the larger weight
  // wins whatever the widths (the joint MAP: the narrow one's density).
  PepObservation none = independent;
  for (int i = 0; i < kPepCount; ++i) none.confidence[PepAt(i)] = 0.0;
  const PadPriorMixture unequal{{0.4, 0.6}, {narrow, wide}, {}};
  EXPECT_LT(Distance(by_evidence.Estimate(none, unequal, nullptr).pad, wide.mean), kNoiseFreeTolerance);
  EXPECT_LT(Distance(by_map.Estimate(none, unequal, nullptr).pad, narrow.mean), kNoiseFreeTolerance);
  // Without covariances the decision cannot be made: refused by name.
  EstimatorOptions no_cov = evidence_options;
  no_cov.compute_covariance = false;
  auto refused = PadEstimator::Create(model, no_cov);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("mixture_decision"), std::string::npos) << refused.error().message;
}

// The mixture estimate solves in full only the components whose one
// screening descent comes near the best: it must find an answer as good as
// solving every component in full.
TEST(InverseEstimator, MixtureScreeningFindsTheExhaustiveAnswer) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0.05, 0.2);
  int same = 0, better = 0, solved = 0, trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    const PadPepModel m = RandomModel(rng, 0.5, 0.05, 0.2);
    const PadEstimator est = MakeEstimator(m);
    PadPriorMixture mix;
    for (int k = 0; k < 7; ++k) {
      PadPrior c;
      c.mean = RandomPad(rng, 0.7);
      c.covariance = Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseAbs2().asDiagonal();
      mix.components.push_back(c);
      mix.weights.push_back(0.5 + u(rng));
    }
    PepObservation o = Observe(m, trial % 2 ? mix.components[trial % 7].mean : RandomPad(rng, 0.9),
                               1.0, rng);
    if (trial % 3 == 0) DropPeps(&o, 6, rng);
    double exhaustive = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 7; ++k) {
      const double c = est.Estimate(o, mix.components[k], nullptr).cost - std::log(mix.weights[k]) +
                       0.5 * std::log(mix.components[k].covariance.determinant());
      exhaustive = std::min(exhaustive, c);
    }
    const PadEstimate e = est.Estimate(o, mix, nullptr);
    same += e.cost <= exhaustive + 1e-9 * (1 + std::abs(exhaustive));
    better += e.cost < exhaustive - 1e-9 * (1 + std::abs(exhaustive));
    solved += e.solver.local_solves > 0;
  }
  std::printf("[figures] mixture prior, 7 components: screened answer as low as the exhaustive one "
              "in %d/%d (lower in %d)\n", same, trials, better);
  EXPECT_EQ(solved, trials);
  EXPECT_GE(same, (98 * trials) / 100);
}

// PriorKind::kCategories: the model's category prior as the per-frame prior,
// with the category misfit in the sigmas; refused without one; the category
// filter with the temporal prior; the prior toward neutral when nothing is
// observed.
TEST(InverseEstimator, CategoryPriorOfTheModel) {
  std::mt19937_64 rng(22);
  PadPepModel m = RandomModel(rng, 0.5, 0.1, 0.1);
  EstimatorOptions eo;
  eo.prior = PriorKind::kCategories;
  auto refused = PadEstimator::Create(m, eo);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("category prior"), std::string::npos) << refused.error().message;

  m.category_prior = {{"far", 0.5, {-0.6, -0.5, 0.5}, {0.02, 0, 0, 0, 0.02, 0, 0, 0, 0.02}},
                      {"near", 0.5, {0.45, 0.35, -0.3}, {0.04, 0, 0, 0, 0.04, 0, 0, 0, 0.04}}};
  m.pad_misfit_sd = {0.3, 0.3, 0.3};
  m.category_prior_misfit_sd = {0.05, 0.06, 0.07};
  PadPepModel broken = m;  // a model built in code is checked too
  broken.category_prior[1].weight = 0.0;
  EXPECT_FALSE(PadEstimator::Create(broken, eo).ok());
  broken = m;
  broken.category_prior[0].covariance[8] = -0.01;
  EXPECT_FALSE(PadEstimator::Create(broken, eo).ok());
  const PadEstimator est = MakeEstimator(m, eo);
  const PadEstimator neutral = MakeEstimator(m);
  ASSERT_EQ(est.CategoryPrior().components.size(), 2u);
  const PepObservation o = Observe(m, Pad{0.5, 0.3, -0.4}, 1.0, rng);
  const PadEstimate e = est.Estimate(o);
  const PadEstimate ref = neutral.Estimate(o, est.CategoryPrior(), nullptr);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(e.pad[k], ref.pad[k]);
    // The same fit covariance; the sigma adds the category misfit, not pad_misfit_sd.
    EXPECT_NEAR(e.sigma[k] * e.sigma[k],
                e.covariance(k, k) + m.category_prior_misfit_sd[k] * m.category_prior_misfit_sd[k], 1e-12);
  }
  EXPECT_LT(Distance(e.pad, Pad{0.45, 0.35, -0.3}), 0.2);
  // Nothing observed: the prior toward neutral (not a confident category).
  const PadEstimate lost = est.Estimate(PepObservation{});
  EXPECT_LT(Distance(lost.pad, eo.neutral), 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(lost.sigma[k], eo.neutral_sd, 1e-12);
  // With the temporal prior: the category filter (category_filter_test.cc).
  PadFilterOptions temporal;
  temporal.temporal = true;
  auto over_time = PadFilter::Create(est, temporal);
  ASSERT_TRUE(over_time.ok());
  EXPECT_NE(over_time->category_filter(), nullptr);
  auto per_frame = PadFilter::Create(est, PadFilterOptions{});
  ASSERT_TRUE(per_frame.ok());
  const auto u = per_frame->Update(0.0, o, true);
  ASSERT_TRUE(u.ok());
  for (int k = 0; k < 3; ++k) EXPECT_EQ(u->pad[k], e.pad[k]);
}

// Fraction of true PADs inside the reported 1-sigma and 2-sigma intervals when
// the noise is what the model's residual_sd says.
TEST(InverseEstimator, SigmasAreCalibrated) {
  for (RobustLoss loss : {RobustLoss::kCauchy, RobustLoss::kHuber, RobustLoss::kNone}) {
    std::mt19937_64 rng(11);
    EstimatorOptions eo;
    eo.loss = loss;
    int in1 = 0, in2 = 0, total = 0;
    for (int trial = 0; trial < 1500; ++trial) {
      const PadPepModel m = RandomModel(rng, 0.5, 0.05, 0.2);
      const Pad truth = RandomPad(rng, 0.8);
      PepObservation o = Observe(m, truth, 1.0, rng);
      DropPeps(&o, trial % 4, rng);
      const PadEstimate e = MakeEstimator(m, eo).Estimate(o);
      for (int k = 0; k < 3; ++k) {
        const double z = std::abs(e.pad[k] - truth[k]) / e.sigma[k];
        in1 += z <= 1;
        in2 += z <= 2;
        ++total;
      }
    }
    const double f1 = double(in1) / total, f2 = double(in2) / total;
    std::printf(
        "[figures] calibration (%s loss, 1500 frames x 3 dims): inside 1 sigma %.1f%%, "
        "inside 2 sigma %.1f%% (Gaussian: 68.3%%, 95.4%%)\n",
        loss == RobustLoss::kCauchy  ? "cauchy"
        : loss == RobustLoss::kHuber ? "huber"
                                     : "no",
        100 * f1, 100 * f2);
    EXPECT_GT(f1, 0.62);
    EXPECT_LT(f1, 0.76);
    EXPECT_GT(f2, 0.91);
    EXPECT_LT(f2, 0.985);
  }
}

// ------------------------------------------------------------------ over time

struct StepFigures {
  double rise63_s, rise90_s;  // mean over runs and dimensions
  double jitter;              // sd of the estimate around the truth before the step
};

// 30 fps, PAD steps from `from` to `to` at t = 2 s; noise sd = residual_sd.
StepFigures StepResponse(bool temporal, double drift, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Pad from{-0.4, -0.2, -0.3}, to{0.5, 0.4, 0.3};
  const double fps = 30;
  double r63 = 0, r90 = 0, jit = 0;
  int jn = 0;
  const int runs = 20;
  for (int run = 0; run < runs; ++run) {
    const PadPepModel m = RandomModel(rng, 0.4, 0.1, 0.1);
    PadFilterOptions fo;
    fo.temporal = temporal;
    fo.drift_sd_per_sqrt_s = drift;
    auto filter = PadFilter::Create(MakeEstimator(m), fo);
    std::array<double, 3> t63{-1, -1, -1}, t90{-1, -1, -1};
    for (int f = 0; f < 4 * fps; ++f) {
      const double t = f / fps;
      const Pad truth = t < 2.0 ? from : to;
      const PadEstimate e = *filter->Update(t, Observe(m, truth, 1.0, rng), true);
      if (t >= 1.0 && t < 2.0) {
        for (int k = 0; k < 3; ++k) jit += (e.pad[k] - from[k]) * (e.pad[k] - from[k]);
        jn += 3;
      }
      if (t >= 2.0) {
        for (int k = 0; k < 3; ++k) {
          const double frac = (e.pad[k] - from[k]) / (to[k] - from[k]);
          if (t63[k] < 0 && frac >= 0.632) t63[k] = t - 2.0;
          if (t90[k] < 0 && frac >= 0.9) t90[k] = t - 2.0;
        }
      }
    }
    for (int k = 0; k < 3; ++k) {
      r63 += (t63[k] < 0 ? 2.0 : t63[k]) / (3 * runs);
      r90 += (t90[k] < 0 ? 2.0 : t90[k]) / (3 * runs);
    }
  }
  return {r63, r90, std::sqrt(jit / jn)};
}

TEST(InverseFilter, TemporalPriorIsSteadyButResponsive) {
  const StepFigures frame = StepResponse(false, 1.0, 12);
  // Rise times count from the first frame after the step (0: that frame
  // already reaches the level); jitter: RMS error over the second before it.
  std::printf(
      "[figures] step response at 30 fps, noise sd 0.1: per frame: 63%% after %.3f s, "
      "90%% after %.3f s, jitter %.4f\n",
      frame.rise63_s, frame.rise90_s, frame.jitter);
  for (double drift : {0.25, 0.5, 1.0, 2.0}) {
    const StepFigures f = StepResponse(true, drift, 12);
    std::printf(
        "[figures] temporal, drift %.2f/sqrt(s): 63%% after %.3f s (%.1f frames), 90%% "
        "after %.3f s (%.1f frames), jitter %.4f (%.0f%% of per frame)\n",
        drift, f.rise63_s, f.rise63_s * 30, f.rise90_s, f.rise90_s * 30, f.jitter,
        100 * f.jitter / frame.jitter);
    if (drift == PadFilterOptions{}.drift_sd_per_sqrt_s) {
      EXPECT_LT(f.jitter, 0.75 * frame.jitter);
      EXPECT_LT(f.rise90_s, 0.2);
    }
  }
}

// When PAD moves as the temporal prior assumes (the Ornstein-Uhlenbeck
// process of PadFilterOptions), the filter's sigmas are honest too.
TEST(InverseFilter, TemporalSigmasAreCalibrated) {
  std::mt19937_64 rng(16);
  std::normal_distribution<double> g(0.0, 1.0);
  PadFilterOptions fo;
  fo.temporal = true;
  fo.drift_sd_per_sqrt_s = 0.25;
  const double s = EstimatorOptions{}.neutral_sd, q = fo.drift_sd_per_sqrt_s;
  const double tau = 2 * s * s / (q * q), dt = 1.0 / 30;
  const double phi = std::exp(-dt / tau), step_sd = s * std::sqrt(1 - phi * phi);
  int in1 = 0, in2 = 0, total = 0;
  double err_temporal = 0, err_frame = 0;
  for (int clip = 0; clip < 20; ++clip) {
    const PadPepModel m = RandomModel(rng, 0.4, 0.1, 0.2);
    const PadEstimator est = MakeEstimator(m);
    auto filter = PadFilter::Create(est, fo);
    Pad truth = RandomPad(rng, 0.5);
    for (int f = 0; f < 150; ++f) {
      for (int k = 0; k < 3; ++k) {
        truth[k] = std::clamp(phi * truth[k] + step_sd * g(rng), -0.95, 0.95);
      }
      const PepObservation o = Observe(m, truth, 1.0, rng);
      const PadEstimate e = *filter->Update(f * dt, o, true);
      const PadEstimate single = est.Estimate(o);
      if (f < 30) continue;  // let the filter settle
      for (int k = 0; k < 3; ++k) {
        const double z = std::abs(e.pad[k] - truth[k]) / e.sigma[k];
        in1 += z <= 1;
        in2 += z <= 2;
        ++total;
        err_temporal += (e.pad[k] - truth[k]) * (e.pad[k] - truth[k]);
        err_frame += (single.pad[k] - truth[k]) * (single.pad[k] - truth[k]);
      }
    }
  }
  const double f1 = double(in1) / total, f2 = double(in2) / total;
  std::printf(
      "[figures] temporal calibration (PAD drifting as the prior assumes, %d frames x 3): "
      "inside 1 sigma %.1f%%, 2 sigma %.1f%%; RMS error temporal %.4f vs per frame %.4f\n",
      total / 3, 100 * f1, 100 * f2, std::sqrt(err_temporal / total), std::sqrt(err_frame / total));
  EXPECT_GT(f1, 0.60);
  EXPECT_LT(f1, 0.77);
  EXPECT_GT(f2, 0.90);
  EXPECT_LT(err_temporal, err_frame);
}

TEST(InverseFilter, TimeIsAnInputAndResetForgets) {
  std::mt19937_64 rng(13);
  const PadPepModel m = RandomModel(rng, 0.4, 0.1, 0.1);
  PadFilterOptions fo;
  fo.temporal = true;
  auto filter = PadFilter::Create(MakeEstimator(m), fo);
  ASSERT_TRUE(filter.ok());
  const PepObservation o = Observe(m, Pad{0.5, 0.3, 0.1}, 1.0, rng);
  const PadEstimate first = *filter->Update(10.0, o, true);
  EXPECT_FALSE(first.temporal_prior);
  // A longer gap widens the temporal prior.
  const PadPrior soon = filter->PredictPrior(10.0 + 1.0 / 30);
  const PadPrior later = filter->PredictPrior(12.0);
  EXPECT_GT(later.covariance.trace(), 2 * soon.covariance.trace());
  EXPECT_TRUE(filter->Update(10.0 + 1.0 / 30, o, true)->temporal_prior);
  // Time must move forward.
  auto back = filter->Update(10.0, o, true);
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.error().message.find("not after"), std::string::npos) << back.error().message;
  EXPECT_FALSE(filter->Update(std::nan(""), o, true).ok());
  // After Reset the next frame is a fresh per-frame estimate, whatever its time.
  filter->Reset();
  const PadEstimate again = *filter->Update(0.0, o, true);
  EXPECT_FALSE(again.temporal_prior);
  EXPECT_LT(Distance(again.pad, MakeEstimator(m).Estimate(o).pad), 1e-6);
}

TEST(InverseFilter, LostTrackingRelaxesToTheNeutralPrior) {
  std::mt19937_64 rng(14);
  const PadPepModel m = RandomModel(rng, 0.4, 0.1, 0.1);
  const PadEstimator est = MakeEstimator(m);
  for (bool temporal : {false, true}) {
    PadFilterOptions fo;
    fo.temporal = temporal;
    auto filter = PadFilter::Create(est, fo);
    double t = 0;
    PadEstimate e;
    for (int f = 0; f < 30; ++f, t += 1.0 / 30) {
      e = *filter->Update(t, Observe(m, Pad{0.6, 0.4, 0.3}, 1.0, rng), true);
    }
    const double tracked_sigma = e.sigma.p;
    std::vector<double> sigma_p;
    for (int f = 0; f < 1200; ++f, t += 1.0 / 30) {  // 40 s without a face
      e = *filter->Update(t, Observe(m, Pad{0.6, 0.4, 0.3}, 1.0, rng), false);
      EXPECT_FALSE(e.tracking_ok);
      EXPECT_EQ(e.observed_peps, 0);
      sigma_p.push_back(e.sigma.p);
    }
    if (temporal) {
      std::printf(
          "[figures] temporal (drift %.2f/sqrt(s)), face lost: sigma P %.3f tracked, "
          "%.3f after 0.5 s, %.3f after 2 s, %.3f after 10 s, %.3f after 40 s "
          "(neutral_sd %.2f)\n",
          fo.drift_sd_per_sqrt_s, tracked_sigma, sigma_p[14], sigma_p[59], sigma_p[299],
          sigma_p.back(), est.options().neutral_sd);
      EXPECT_GT(sigma_p[14], 2 * tracked_sigma);
      for (size_t i = 1; i < sigma_p.size(); ++i) EXPECT_GE(sigma_p[i], sigma_p[i - 1] - 1e-12);
    } else {
      EXPECT_NEAR(sigma_p.front(), est.options().neutral_sd, 1e-9);
    }
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(e.sigma[k], est.options().neutral_sd, 0.03);
    EXPECT_LT(Distance(e.pad, est.options().neutral), 0.05);
  }
}

TEST(InverseEstimator, ReportsNearestWordAndOutliers) {
  std::mt19937_64 rng(15);
  const PadPepModel m = RandomModel(rng, 0.3, 0.05, 0.05);
  const EmotionWord happy = *FindWord("happy");
  PepObservation o = Observe(m, happy.pad, 1.0, rng);
  AddOutliers(&o, 2, rng);
  const PadEstimate e = MakeEstimator(m).Estimate(o);
  EXPECT_EQ(e.nearest_word, happy.name);
  EXPECT_EQ(e.outlier_peps, 2);
  EXPECT_EQ(e.observed_peps, 18);
  EXPECT_GT(e.residual_rms, 1.5);  // two wild PEPs among 18 show in the fit residual
  const PadEstimate clean = MakeEstimator(m).Estimate(Observe(m, happy.pad, 1.0, rng));
  EXPECT_LT(clean.residual_rms, 1.5);
  EXPECT_EQ(clean.outlier_peps, 0);
}

}  // namespace
}  // namespace padface
