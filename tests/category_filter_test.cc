// Tests of CategoryFilter (the category prior over time) on synthetic models
// whose category prior has the 7 category PADs of DESIGN.md (Table 6 of the
// paper). Figures are printed with the prefix "[figures]".
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "inverse_synthetic.h"
#include "padface/inverse/category_filter.h"
#include "padface/inverse/estimator.h"

namespace padface {
using inverse::CategoryFilter;
using inverse::CategoryFilterOptions;
using inverse::EstimatorOptions;
using inverse::MixtureOf;
using inverse::PadEstimate;
using inverse::PadEstimator;
using inverse::PadFilter;
using inverse::PadFilterOptions;
using inverse::PadPriorMixture;
using inverse::PriorKind;
namespace {

using test::DropPeps;
using test::Observe;
using test::RandomModel;

// Named tolerances.
constexpr double kSameTolerance = 1e-12;  // PAD units / sigma: the same computation
constexpr double kFps = 30.0;

const Pad kTable6[7] = {{-0.59, 0.08, 0.47}, {-0.59, -0.01, 0.40}, {-0.08, 0.18, -0.39},
                        {0.63, 0.40, 0.29},  {0.03, -0.04, -0.07}, {-0.28, -0.12, -0.37},
                        {0.41, 0.55, 0.19}};
const char* const kNames[7] = {"AN", "DI", "FE", "HA", "NE", "SA", "SU"};
constexpr double kCategorySd = 0.08;

// The temporal model of the synthetic clips (and of the filter that reads
// them): a category held 2 s on average, PAD within it with a 1 s time constant.
CategoryFilterOptions ClipModel() {
  CategoryFilterOptions co;
  co.category_hold_s = 2.0;
  co.pad_time_constant_s = 1.0;
  return co;
}

// A random quadratic model with the 7 categories as its category prior
// (sd kCategorySd per dimension, equal weights, no misfit).
PadPepModel CategoryModel(std::mt19937_64& rng, double residual_sd) {
  PadPepModel m = RandomModel(rng, 0.4, residual_sd, residual_sd);
  const double v = kCategorySd * kCategorySd;
  for (int k = 0; k < 7; ++k) {
    m.category_prior.push_back({kNames[k], 1.0 / 7, {kTable6[k].p, kTable6[k].a, kTable6[k].d},
                                {v, 0, 0, 0, v, 0, 0, 0, v}});
  }
  m.pad_misfit_sd = {0.0, 0.0, 0.0};
  m.category_prior_misfit_sd = {0.0, 0.0, 0.0};
  return m;
}

PadEstimator CategoryEstimator(const PadPepModel& m) {
  EstimatorOptions eo;
  eo.prior = PriorKind::kCategories;
  auto e = PadEstimator::Create(m, eo);
  EXPECT_TRUE(e.ok()) << (e.ok() ? "" : e.error().message);
  return *e;
}

PadFilter MakeFilter(const PadEstimator& est, bool temporal, const CategoryFilterOptions& co = {}) {
  PadFilterOptions fo;
  fo.temporal = temporal;
  fo.categories = co;
  auto f = PadFilter::Create(est, fo);
  EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message);
  return std::move(*f);
}

// A clip drawn from the filter's own model: the category kept with
// probability exp(-dt / hold) per frame, else redrawn uniformly (PAD then
// from its Gaussian); PAD within a category an Ornstein-Uhlenbeck process
// toward its mean, stationary sd kCategorySd.
struct Clip {
  std::vector<Pad> truth;
  std::vector<int> category;
};

Clip DrawClip(std::mt19937_64& rng, int frames, const CategoryFilterOptions& co) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 6);
  const double dt = 1.0 / kFps;
  const double keep = std::exp(-dt / co.category_hold_s);
  const double phi = std::exp(-dt / co.pad_time_constant_s);
  Clip c;
  int k = pick(rng);
  Pad x = kTable6[k];
  for (int j = 0; j < 3; ++j) x[j] += kCategorySd * g(rng);
  for (int f = 0; f < frames; ++f) {
    if (f > 0 && u(rng) > keep) {
      k = pick(rng);
      for (int j = 0; j < 3; ++j) x[j] = kTable6[k][j] + kCategorySd * g(rng);
    } else if (f > 0) {
      for (int j = 0; j < 3; ++j) {
        x[j] = kTable6[k][j] + phi * (x[j] - kTable6[k][j]) +
               kCategorySd * std::sqrt(1 - phi * phi) * g(rng);
      }
    }
    for (int j = 0; j < 3; ++j) x[j] = std::clamp(x[j], -1.0, 1.0);
    c.truth.push_back(x);
    c.category.push_back(k);
  }
  return c;
}

double MedianAbsSecondDifference(const std::vector<Pad>& v) {
  std::vector<double> d;
  for (size_t i = 2; i < v.size(); ++i) {
    for (int k = 0; k < 3; ++k) d.push_back(std::abs(v[i][k] - 2 * v[i - 1][k] + v[i - 2][k]));
  }
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

TEST(CategoryFilter, OptionsValidatedOnce) {
  std::mt19937_64 rng(1);
  const PadPepModel m = CategoryModel(rng, 0.1);
  const PadEstimator est = CategoryEstimator(m);
  for (double bad : {-1.0, std::nan(""), HUGE_VAL}) {
    CategoryFilterOptions co;
    co.category_hold_s = bad;
    auto f = CategoryFilter::Create(est, co);
    ASSERT_FALSE(f.ok());
    EXPECT_NE(f.error().message.find("category_hold_s"), std::string::npos) << f.error().message;
    co = CategoryFilterOptions{};
    co.pad_time_constant_s = bad;
    PadFilterOptions fo;
    fo.temporal = true;
    fo.categories = co;
    auto pf = PadFilter::Create(est, fo);
    ASSERT_FALSE(pf.ok());
    EXPECT_NE(pf.error().message.find("pad_time_constant_s"), std::string::npos)
        << pf.error().message;
  }
  // A model without a category prior, an estimator without covariances.
  PadPepModel plain = m;
  plain.category_prior.clear();
  auto no_prior = CategoryFilter::Create(*PadEstimator::Create(plain, {}), {});
  ASSERT_FALSE(no_prior.ok());
  EXPECT_NE(no_prior.error().message.find("category prior"), std::string::npos);
  EstimatorOptions no_cov;
  no_cov.prior = PriorKind::kCategories;
  no_cov.compute_covariance = false;
  EXPECT_FALSE(CategoryFilter::Create(*PadEstimator::Create(m, no_cov), {}).ok());
  // The temporal PadFilter under the category prior is the category filter.
  const PadFilter f = MakeFilter(est, true);
  EXPECT_NE(f.category_filter(), nullptr);
  EXPECT_EQ(MakeFilter(est, false).category_filter(), nullptr);
}

// With no coupling in time (both time constants 0) every frame equals the
// per-frame category prior (PadFilter without the temporal prior: the same
// warm start), and the first frame always does.
TEST(CategoryFilter, EqualsThePerFrameCategoryPriorWithoutCoupling) {
  std::mt19937_64 rng(2);
  const PadPepModel m = CategoryModel(rng, 0.1);
  const PadEstimator est = CategoryEstimator(m);
  CategoryFilterOptions off;
  off.category_hold_s = 0.0;
  off.pad_time_constant_s = 0.0;
  PadFilter uncoupled = MakeFilter(est, true, off);
  PadFilter per_frame = MakeFilter(est, false);
  PadFilter coupled = MakeFilter(est, true);
  const Clip clip = DrawClip(rng, 90, ClipModel());
  for (int f = 0; f < 90; ++f) {
    PepObservation o = Observe(m, clip.truth[f], 1.0, rng);
    DropPeps(&o, f % 3, rng);
    const double t = f / kFps;
    const PadEstimate a = *uncoupled.Update(t, o, true);
    const PadEstimate b = *per_frame.Update(t, o, true);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(a.pad[k], b.pad[k], kSameTolerance) << "frame " << f;
      EXPECT_NEAR(a.sigma[k], b.sigma[k], kSameTolerance) << "frame " << f;
    }
    EXPECT_EQ(a.nearest_word, b.nearest_word);
    if (f == 0) {
      const PadEstimate c = *coupled.Update(t, o, true);
      const PadEstimate single = est.Estimate(o);
      EXPECT_FALSE(c.temporal_prior);
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(c.pad[k], single.pad[k], kSameTolerance);
        EXPECT_NEAR(c.sigma[k], single.sigma[k], kSameTolerance);
      }
    }
  }
}

// A face that holds one category for 2 s and then another: the most probable
// category follows within a few frames, and the estimate is steadier than
// the per-frame category prior's while it holds.
TEST(CategoryFilter, TracksACategorySwitch) {
  int switched_in_time = 0, right_before = 0, runs = 0;
  double delay_sum = 0, jitter_filter = 0, jitter_frame = 0, err_filter = 0, err_frame = 0;
  int err_n = 0;
  for (int run = 0; run < 12; ++run) {
    std::mt19937_64 rng(100 + run);
    const PadPepModel m = CategoryModel(rng, 0.15);
    const PadEstimator est = CategoryEstimator(m);
    auto cf = CategoryFilter::Create(est, ClipModel());
    ASSERT_TRUE(cf.ok());
    PadFilter per_frame = MakeFilter(est, false);
    const int from = run % 7, to = (run * 3 + 2) % 7 == from ? (from + 1) % 7 : (run * 3 + 2) % 7;
    std::vector<Pad> filtered, single;
    int delay = -1;
    for (int f = 0; f < 4 * kFps; ++f) {
      const double t = f / kFps;
      const int k = t < 2.0 ? from : to;
      const Pad truth = kTable6[k];
      const PepObservation o = Observe(m, truth, 1.0, rng);
      const PadEstimate e = *cf->Update(t, o, true);
      const PadEstimate s = *per_frame.Update(t, o, true);
      filtered.push_back(e.pad);
      single.push_back(s.pad);
      if (f == 2 * kFps - 1) right_before += cf->most_probable() == kNames[from];
      if (t >= 2.0 && delay < 0 && cf->most_probable() == kNames[to]) delay = f - 2 * kFps;
      if ((t > 0.5 && t < 2.0) || t > 2.5) {
        for (int j = 0; j < 3; ++j) {
          err_filter += (e.pad[j] - truth[j]) * (e.pad[j] - truth[j]);
          err_frame += (s.pad[j] - truth[j]) * (s.pad[j] - truth[j]);
        }
        err_n += 3;
      }
    }
    ++runs;
    switched_in_time += delay >= 0 && delay <= 6;
    delay_sum += delay < 0 ? 60 : delay;
    jitter_filter += MedianAbsSecondDifference(filtered) / 12;
    jitter_frame += MedianAbsSecondDifference(single) / 12;
  }
  std::printf(
      "[figures] category switch at 30 fps (12 clips, noise sd 0.15): right category before "
      "the switch %d/%d, new one within 6 frames %d/%d (mean delay %.1f frames); median "
      "|second difference| %.4f filter vs %.4f per frame; RMS error %.4f vs %.4f\n",
      right_before, runs, switched_in_time, runs, delay_sum / runs, jitter_filter, jitter_frame,
      std::sqrt(err_filter / err_n), std::sqrt(err_frame / err_n));
  EXPECT_GE(right_before, runs - 1);
  EXPECT_GE(switched_in_time, runs - 1);
  EXPECT_LT(jitter_filter, 0.7 * jitter_frame);
  EXPECT_LT(err_filter, err_frame);
}

// On clips drawn from the filter's own model, its sigmas (which include the
// uncertainty of the category) cover the truth as a Gaussian's would, and it
// is closer to the truth than the per-frame category prior.
TEST(CategoryFilter, SigmasCoverTheTruthOnSyntheticClips) {
  std::mt19937_64 rng(3);
  const CategoryFilterOptions co = ClipModel();
  int in1 = 0, in2 = 0, total = 0, right = 0, right_frame = 0, frames = 0;
  double err_filter = 0, err_frame = 0;
  for (int clip_i = 0; clip_i < 16; ++clip_i) {
    const PadPepModel m = CategoryModel(rng, 0.2);
    const PadEstimator est = CategoryEstimator(m);
    auto cf = CategoryFilter::Create(est, co);
    PadFilter per_frame = MakeFilter(est, false);
    const Clip clip = DrawClip(rng, 150, co);
    for (int f = 0; f < 150; ++f) {
      PepObservation o = Observe(m, clip.truth[f], 1.0, rng);
      DropPeps(&o, f % 4, rng);
      const PadEstimate e = *cf->Update(f / kFps, o, true);
      const PadEstimate s = *per_frame.Update(f / kFps, o, true);
      if (f < 15) continue;  // let it settle
      ++frames;
      right += cf->most_probable() == kNames[clip.category[f]];
      right_frame += NearestWords(s.pad, Vocabulary::kJaffe, 1).front().word.name ==
                     NearestWords(clip.truth[f], Vocabulary::kJaffe, 1).front().word.name;
      for (int k = 0; k < 3; ++k) {
        const double z = std::abs(e.pad[k] - clip.truth[f][k]) / e.sigma[k];
        in1 += z <= 1;
        in2 += z <= 2;
        ++total;
        err_filter += (e.pad[k] - clip.truth[f][k]) * (e.pad[k] - clip.truth[f][k]);
        err_frame += (s.pad[k] - clip.truth[f][k]) * (s.pad[k] - clip.truth[f][k]);
      }
    }
  }
  const double f1 = double(in1) / total, f2 = double(in2) / total;
  std::printf(
      "[figures] category filter on clips of its own model (%d frames x 3, noise sd 0.2): "
      "inside 1 sigma %.1f%%, 2 sigma %.1f%%; RMS error %.4f vs per frame %.4f; most probable "
      "category right %.1f%%\n",
      frames, 100 * f1, 100 * f2, std::sqrt(err_filter / total), std::sqrt(err_frame / total),
      100.0 * right / frames);
  EXPECT_GT(f1, 0.60);
  EXPECT_LT(f1, 0.80);
  EXPECT_GT(f2, 0.90);
  EXPECT_LT(f2, 0.99);
  EXPECT_LT(err_filter, err_frame);
  EXPECT_GT(right, 0.85 * frames);
}

TEST(CategoryFilter, TimeIsAnInputResetForgetsAndLostTrackingRelaxes) {
  std::mt19937_64 rng(4);
  const PadPepModel m = CategoryModel(rng, 0.1);
  const PadEstimator est = CategoryEstimator(m);
  auto cf = CategoryFilter::Create(est, {});
  ASSERT_TRUE(cf.ok());
  // Before any frame: no state, the category weights.
  EXPECT_FALSE(cf->has_state());
  EXPECT_TRUE(cf->most_probable().empty());
  for (double p : cf->probabilities()) EXPECT_NEAR(p, 1.0 / 7, 1e-12);
  // No face before any state: the prior toward neutral, as PadFilter's.
  const PadEstimate none = *cf->Update(0.0, PepObservation{}, false);
  EXPECT_FALSE(cf->has_state());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(none.sigma[k], est.options().neutral_sd, 1e-12);
  const PepObservation happy = Observe(m, kTable6[3], 1.0, rng);
  double t = 1.0;
  PadEstimate e;
  for (int f = 0; f < 30; ++f, t += 1 / kFps) e = *cf->Update(t, happy, true);
  EXPECT_EQ(cf->most_probable(), "HA");
  EXPECT_GT(cf->probabilities()[3], 0.99);
  const double tracked = e.sigma.p;
  // Time must move forward.
  auto back = cf->Update(t - 1.0, happy, true);
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.error().message.find("not after"), std::string::npos);
  EXPECT_FALSE(cf->Update(std::nan(""), happy, true).ok());
  // A longer gap: a wider prior, closer to the category weights.
  const PadPriorMixture soon = cf->PredictPrior(t);
  const PadPriorMixture later = cf->PredictPrior(t + 5.0);
  EXPECT_GT(later.components[3].covariance.trace(), soon.components[3].covariance.trace());
  EXPECT_LT(later.weights[3], soon.weights[3]);
  // Face lost for 20 s: the PEPs are ignored, sigmas grow to the category
  // prior's own spread (through a peak while HA still holds much of the
  // mass), the probabilities relax toward the weights.
  std::vector<double> sigma_p;
  for (int f = 0; f < 600; ++f, t += 1 / kFps) {
    e = *cf->Update(t, happy, false);
    EXPECT_FALSE(e.tracking_ok);
    EXPECT_EQ(e.observed_peps, 0);
    sigma_p.push_back(e.sigma.p);
  }
  std::printf(
      "[figures] category filter, face lost: sigma P %.3f tracked, %.3f after 0.5 s, %.3f "
      "after 2 s, %.3f after 20 s; P(HA) %.3f after 20 s (weight %.3f)\n",
      tracked, sigma_p[14], sigma_p[59], sigma_p.back(), cf->probabilities()[3], 1.0 / 7);
  double mean_p = 0, var_p = 0;
  for (const Pad& c : kTable6) mean_p += c.p / 7;
  for (const Pad& c : kTable6) var_p += (kCategorySd * kCategorySd + (c.p - mean_p) * (c.p - mean_p)) / 7;
  EXPECT_GT(sigma_p[14], 1.5 * tracked);
  EXPECT_NEAR(sigma_p.back(), std::sqrt(var_p), 0.01);
  EXPECT_NEAR(e.pad.p, mean_p, 0.01);
  EXPECT_NEAR(cf->probabilities()[3], 1.0 / 7, 0.01);
  // Reset: the next frame is the per-frame category prior's, whatever its time.
  cf->Reset();
  EXPECT_FALSE(cf->has_state());
  const PadEstimate again = *cf->Update(0.0, happy, true);
  EXPECT_FALSE(again.temporal_prior);
  const PadEstimate single = est.Estimate(happy);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(again.pad[k], single.pad[k], kSameTolerance);
}

// The category PEP offsets (EstimatorOptions::use_category_pep_offsets): a
// model that carries them reads exactly as one without while they are off
// (the library default, the stranger path); on, the category prior explains
// the PEPs as clamp(f(x) + offset) (tenth round: inside the clamp). Switched on mid-clip (a calibration ended), the
// filter keeps its state: identical to the filter without offsets before,
// joining the filter with offsets throughout within half a second after,
// with no step at the switch beyond the gap between the two.
// The offsets sit inside the clamp: with the same offset o on every
// component, the mixture with offsets reads exactly as the model whose
// constants are d + o, also where f(x) + o passes 1 and the PEP is read at
// its clamp (y = 1). (The old form compared y - o with clamp(f(x)): the
// two differ exactly where f(x) + o passes 1.)
TEST(CategoryFilter, PepOffsetsAreInsideTheClamp) {
  std::mt19937_64 rng(21);
  PadPepModel m = CategoryModel(rng, 0.1);
  PadPepModel shifted = m;
  std::array<double, kPepCount> o{};
  o[Index(PepId::k3_2)] = 0.35;   // mouth corners up
  o[Index(PepId::k1_1L)] = -0.2;
  // A PEP whose Eq. 3 already sits near the top of its range.
  m.by_pep[Index(PepId::k3_2)].d = 0.8;
  shifted.by_pep[Index(PepId::k3_2)].d = 0.8;
  for (auto& c : m.category_prior) c.pep_offset = o;
  for (int i = 0; i < kPepCount; ++i) shifted.by_pep[i].d += o[i];
  EstimatorOptions eo;
  eo.prior = PriorKind::kCategories;
  eo.use_category_pep_offsets = true;
  const PadEstimator with = *PadEstimator::Create(m, eo);
  const PadEstimator moved = CategoryEstimator(shifted);
  int clamped = 0;
  for (const Pad& c : kTable6) {
    PepObservation y = Observe(shifted, c, 1.0, rng);
    y.value[PepId::k3_2] = 1.0;  // read at the clamp
    ++clamped;
    const PadEstimate a = with.Estimate(y), b = moved.Estimate(y);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(a.pad[k], b.pad[k], 1e-6) << "category at P " << c.p;
      EXPECT_NEAR(a.sigma[k], b.sigma[k], 1e-6);
    }
  }
  EXPECT_EQ(clamped, 7);
}

TEST(CategoryFilter, PepOffsetsOnlyWhenOnAndSwitchedMidClipKeepTheState) {
  std::mt19937_64 rng(9);
  PadPepModel m = CategoryModel(rng, 0.1);
  PadPepModel plain = m;
  m.category_prior[0].pep_offset[Index(PepId::k3_3)] = 0.3;   // AN
  m.category_prior[1].pep_offset[Index(PepId::k3_3)] = -0.3;  // DI
  m.category_prior[3].pep_offset[Index(PepId::k4_1)] = 0.2;   // HA
  const PadEstimator off = CategoryEstimator(m), none = CategoryEstimator(plain);
  EXPECT_TRUE(off.CategoryPrior().pep_offsets.empty());
  EXPECT_FALSE(off.options().use_category_pep_offsets);
  EstimatorOptions eo;
  eo.prior = PriorKind::kCategories;
  eo.use_category_pep_offsets = true;
  const PadEstimator on = *PadEstimator::Create(m, eo);
  ASSERT_EQ(on.CategoryPrior().pep_offsets.size(), 7u);
  PadEstimator switched = off;
  switched.UseCategoryPepOffsets(true);
  // The person's own PEPs of anger: Eq. 3 at the category plus its offset.
  PepObservation angry = Observe(m, kTable6[0], 1.0, rng);
  angry.value[PepId::k3_3] += 0.3;
  const PadEstimate a = off.Estimate(angry), b = none.Estimate(angry);
  const PadEstimate c = on.Estimate(angry), d = switched.Estimate(angry);
  const PadEstimate e = off.Estimate(angry, MixtureOf(m.category_prior), nullptr);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.pad[k], b.pad[k], kSameTolerance);
    EXPECT_NEAR(a.sigma[k], b.sigma[k], kSameTolerance);
    EXPECT_NEAR(c.pad[k], d.pad[k], kSameTolerance);
    EXPECT_NEAR(c.pad[k], e.pad[k], kSameTolerance);
  }
  EXPECT_GT(Distance(a.pad, c.pad), 0.01);  // the offsets matter for this face
  // Over time: stranger (off) for 2 s, then the person's own neutral (on).
  PadFilter f_off = MakeFilter(off, true), f_on = MakeFilter(on, true), f_sw = MakeFilter(off, true);
  EXPECT_FALSE(f_sw.uses_category_pep_offsets());
  double before_gap = 0, after_gap = 0, step_at_switch = 0, gap_at_switch = 0;
  Pad last{};
  for (int f = 0; f < 4 * kFps; ++f) {
    const double t = f / kFps;
    if (f == 2 * kFps) {
      f_sw.UseCategoryPepOffsets(true);
      EXPECT_TRUE(f_sw.uses_category_pep_offsets());
    }
    PepObservation o = Observe(m, kTable6[0], 1.0, rng);
    o.value[PepId::k3_3] += 0.3;
    const PadEstimate x = *f_sw.Update(t, o, true);
    const PadEstimate y = *f_off.Update(t, o, true);
    const PadEstimate z = *f_on.Update(t, o, true);
    ASSERT_TRUE(x.pad.InUnitBox());
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(std::isfinite(x.sigma[k]) && x.sigma[k] > 0);
    if (f < 2 * kFps) before_gap = std::max(before_gap, Distance(x.pad, y.pad));
    if (f == 2 * kFps) {
      step_at_switch = Distance(x.pad, last);
      gap_at_switch = Distance(y.pad, z.pad);
    }
    if (f >= 2 * kFps + kFps / 2) after_gap = std::max(after_gap, Distance(x.pad, z.pad));
    last = x.pad;
  }
  std::printf("[figures] PEP offsets switched on at 2 s: max |PAD - off| before %.2g, step at the "
              "switch %.3f (off vs on there %.3f), max |PAD - on| from 2.5 s %.2g\n",
              before_gap, step_at_switch, gap_at_switch, after_gap);
  EXPECT_LT(before_gap, kSameTolerance);
  EXPECT_LT(after_gap, 0.01);
  EXPECT_LT(step_at_switch, gap_at_switch + 0.05);
  EXPECT_GT(gap_at_switch, 0.01);
}

}  // namespace
}  // namespace padface
