#include "padface/tracking/stranger_model.h"

#include <fmt/core.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "padface/core/text.h"
#include "padface_tracking_embedded.h"
#include "median.h"
#include "mirror.h"

namespace padface::tracking {
namespace {

constexpr int kSchemaVersion = 1;
constexpr const char* kSchema = "padface.stranger_neutral";

using Vec = Eigen::VectorXd;  // kShapeDims
using Mat = Eigen::MatrixXd;  // kShapeDims x kShapeDims

Vec Flatten(const Landmarks68& l) {
  Vec v(kShapeDims);
  for (int i = 0; i < kLandmarkCount; ++i) {
    v(2 * i) = l[i].x;
    v(2 * i + 1) = l[i].y;
  }
  return v;
}

Landmarks68 Unflatten(const Vec& v) {
  Landmarks68 l;
  for (int i = 0; i < kLandmarkCount; ++i) l[i] = {v(2 * i), v(2 * i + 1)};
  return l;
}

Mat Dense(const ShapeCovariance& c) {
  Mat m = c.variance_floor * Mat::Identity(kShapeDims, kShapeDims);
  for (const ShapeComponent& k : c.components) {
    const Vec u = Eigen::Map<const Vec>(k.direction.data(), kShapeDims);
    m += k.variance * u * u.transpose();
  }
  return m;
}

// Components of a symmetric PSD matrix: the largest eigenvalues until
// `kept` of the trace is explained (at most max_components); the floor is
// the mean of the remaining eigenvalues (at least min_floor).
ShapeCovariance Compress(const Mat& m, double kept, int max_components, double min_floor) {
  Eigen::SelfAdjointEigenSolver<Mat> es(m);
  const Vec ev = es.eigenvalues().cwiseMax(0.0);  // ascending
  const double total = ev.sum();
  ShapeCovariance c;
  double explained = 0;
  int k = 0;
  for (int j = kShapeDims - 1; j >= 0 && k < max_components; --j, ++k) {
    if (total > 0 && explained >= kept * total) break;
    explained += ev(j);
  }
  const int rest = kShapeDims - k;
  const double floor = rest > 0 ? (total - explained) / rest : 0.0;
  c.variance_floor = std::max(floor, min_floor);
  for (int j = kShapeDims - 1; j >= kShapeDims - k; --j) {
    if (ev(j) <= c.variance_floor) break;
    ShapeComponent comp;
    comp.variance = ev(j) - c.variance_floor;
    Vec u = es.eigenvectors().col(j);
    // A deterministic sign: the largest entry positive.
    Eigen::Index imax = 0;
    u.cwiseAbs().maxCoeff(&imax);
    if (u(imax) < 0) u = -u;
    comp.direction.assign(u.data(), u.data() + kShapeDims);
    c.components.push_back(std::move(comp));
  }
  return c;
}

double Round(double v, double q) { return std::round(v / q) * q; }

// The expression spread the prediction uses: C_ex without categories, else
// lambda C_w + (1 - lambda) C_ex (lambda = mixture_strength).
Mat ExpressionSpread(const StrangerNeutralModel& m) {
  if (m.categories.empty()) return Dense(m.expression);
  const double lam = m.mixture_strength;
  if (lam >= 1.0) return Dense(m.within);
  return lam * Dense(m.within) + (1.0 - lam) * Dense(m.expression);
}

// The point-by-point mean of two shapes.
Landmarks68 MeanShape(const Landmarks68& a, const Landmarks68& b) {
  Landmarks68 out;
  for (int i = 0; i < kLandmarkCount; ++i) out[i] = {0.5 * (a[i].x + b[i].x), 0.5 * (a[i].y + b[i].y)};
  return out;
}

// Shifts the hypotheses' log posteriors so that their probabilities sum to 1.
void NormaliseLogPosteriors(std::vector<NeutralHypothesis>* hypotheses) {
  double top = -std::numeric_limits<double>::infinity();
  for (const NeutralHypothesis& h : *hypotheses) top = std::max(top, h.log_posterior);
  double sum = 0;
  for (const NeutralHypothesis& h : *hypotheses) sum += std::exp(h.log_posterior - top);
  const double log_norm = top + std::log(sum);
  for (NeutralHypothesis& h : *hypotheses) h.log_posterior -= log_norm;
}

}  // namespace

Landmarks68 MirrorShape(const Landmarks68& shape_hf) {
  // iBUG-68 left/right pairs (jaw, brows, nose wings, eyes, lips).
  const std::array<int, kLandmarkCount>& kMirror = internal::MirroredLandmarkIndex();
  Landmarks68 out;
  for (int i = 0; i < kLandmarkCount; ++i) out[i] = {-shape_hf[kMirror[i]].x, shape_hf[kMirror[i]].y};
  return out;
}

Landmarks68 StrangerNeutralModel::PredictNeutral(const Landmarks68& xbar, double n_eff) const {
  PADFACE_CHECK(n_eff >= 1.0 && std::isfinite(n_eff), "PredictNeutral: n_eff must be >= 1");
  if (mirror_average) {
    // The mirrored face read by the same model, mirrored back, averaged with
    // the direct read (a model learned from unmirrored faces is not exactly
    // mirror-symmetric; the average is).
    return MeanShape(PredictOne(xbar, n_eff), MirrorShape(PredictOne(MirrorShape(xbar), n_eff)));
  }
  return PredictOne(xbar, n_eff);
}

namespace {

// PredictOne's S = C_id + spread / n_eff + s^2 I, factorised.
Eigen::LDLT<Mat> FactorS(const StrangerNeutralModel& m, const Mat& cid, const Mat& spread,
                         double n_eff) {
  const Mat r = spread / n_eff + m.noise_sd * m.noise_sd * Mat::Identity(kShapeDims, kShapeDims);
  return Eigen::LDLT<Mat>(cid + r);
}

// The model's category means as vectors.
std::vector<Vec> CategoryMeans(const StrangerNeutralModel& model) {
  std::vector<Vec> means;
  for (const ExpressionCategory& c : model.categories)
    means.push_back(Eigen::Map<const Vec>(c.mean.data(), kShapeDims));
  return means;
}

// The expected category mean of an expression offset `e` whose covariance
// about each category's mean `cov` factorises: the categories'
// responsibilities (their weights times the Gaussian of e - mean_k,
// log-sum-exp) times their means.
Vec ExpectedCategoryMean(const StrangerNeutralModel& model, const std::vector<Vec>& means,
                         const Eigen::LDLT<Mat>& cov, const Vec& e) {
  std::vector<double> logp;
  for (size_t k = 0; k < means.size(); ++k) {
    const Vec ek = e - means[k];
    logp.push_back(std::log(model.categories[k].weight) - 0.5 * ek.dot(cov.solve(ek)));
  }
  const double top = *std::max_element(logp.begin(), logp.end());
  double sum = 0;
  for (double& l : logp) sum += (l = std::exp(l - top));
  Vec m = Vec::Zero(kShapeDims);
  for (size_t k = 0; k < means.size(); ++k) m += logp[k] / sum * means[k];
  return m;
}

// PredictOne given C_id and S's factorisation.
Landmarks68 PredictWith(const StrangerNeutralModel& model, const Mat& cid, const Eigen::LDLT<Mat>& s,
                        const Landmarks68& xbar) {
  const Vec mu = Flatten(model.mean_hf);
  Vec d = Flatten(xbar) - mu;
  // The expected category mean is taken off before the identity part is read.
  if (!model.categories.empty())
    d -= model.mixture_strength * ExpectedCategoryMean(model, CategoryMeans(model), s, d);
  return Unflatten(mu + cid * s.solve(d));
}

std::vector<ShapeComponent> PosteriorComponents(Mat post, double kept, int max_components);

// NeutralUncertainty given C_id and the expression spread.
std::vector<ShapeComponent> UncertaintyWith(const StrangerNeutralModel& model, const Mat& cid,
                                            const Mat& spread, double n_eff, double kept,
                                            int max_components) {
  PADFACE_CHECK(n_eff >= 1.0 && std::isfinite(n_eff) && kept > 0 && kept <= 1 && max_components >= 1,
                "NeutralUncertainty: n_eff >= 1, kept in (0, 1], max_components >= 1");
  return PosteriorComponents(cid - cid * FactorS(model, cid, spread, n_eff).solve(cid), kept,
                             max_components);
}

// A posterior covariance as its principal components, largest first, until
// `kept` of its trace is explained (at most max_components).
std::vector<ShapeComponent> PosteriorComponents(Mat post, double kept, int max_components) {
  post = 0.5 * (post + post.transpose());
  Eigen::SelfAdjointEigenSolver<Mat> es(post);
  const Vec ev = es.eigenvalues().cwiseMax(0.0);  // ascending
  const double total = ev.sum();
  std::vector<ShapeComponent> out;
  double explained = 0;
  for (int j = kShapeDims - 1; j >= 0 && static_cast<int>(out.size()) < max_components; --j) {
    if (!(ev(j) > 0) || explained >= kept * total) break;
    explained += ev(j);
    ShapeComponent c;
    c.variance = ev(j);
    const Vec u = es.eigenvectors().col(j);
    c.direction.assign(u.data(), u.data() + kShapeDims);
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace

Landmarks68 StrangerNeutralModel::PredictOne(const Landmarks68& xbar, double n_eff) const {
  const Mat cid = Dense(identity);
  return PredictWith(*this, cid, FactorS(*this, cid, ExpressionSpread(*this), n_eff), xbar);
}

std::vector<NeutralHypothesis> StrangerNeutralModel::NeutralHypotheses(const Landmarks68& xbar,
                                                                       double n_eff) const {
  PADFACE_CHECK(n_eff >= 1.0 && std::isfinite(n_eff), "NeutralHypotheses: n_eff must be >= 1");
  if (!mirror_average) return HypothesesOne(xbar, n_eff);
  // As PredictNeutral: the face and its mirror image, each category's
  // neutral and log posterior averaged (a category is its own mirror image).
  std::vector<NeutralHypothesis> a = HypothesesOne(xbar, n_eff);
  const std::vector<NeutralHypothesis> b = HypothesesOne(MirrorShape(xbar), n_eff);
  for (size_t k = 0; k < a.size(); ++k) {
    a[k].neutral_hf = MeanShape(a[k].neutral_hf, MirrorShape(b[k].neutral_hf));
    a[k].log_posterior = 0.5 * (a[k].log_posterior + b[k].log_posterior);
  }
  NormaliseLogPosteriors(&a);
  return a;
}

std::vector<NeutralHypothesis> StrangerNeutralModel::HypothesesOne(const Landmarks68& xbar,
                                                                   double n_eff) const {
  std::vector<NeutralHypothesis> out;
  if (categories.empty()) return out;
  const Mat cid = Dense(identity);
  const Mat r = Dense(within) / n_eff + noise_sd * noise_sd * Mat::Identity(kShapeDims, kShapeDims);
  const Eigen::LDLT<Mat> s(cid + r);
  const Vec mu = Flatten(mean_hf);
  const Vec d = Flatten(xbar) - mu;
  for (const ExpressionCategory& c : categories) {
    const Vec e = d - Eigen::Map<const Vec>(c.mean.data(), kShapeDims);
    const Vec se = s.solve(e);
    NeutralHypothesis h;
    h.category = c.name;
    h.log_posterior = std::log(c.weight) - 0.5 * e.dot(se);
    h.neutral_hf = Unflatten(mu + cid * se);
    out.push_back(std::move(h));
  }
  NormaliseLogPosteriors(&out);
  return out;
}

std::vector<ShapeComponent> StrangerNeutralModel::NeutralUncertainty(double n_eff, double kept,
                                                                      int max_components) const {
  return UncertaintyWith(*this, Dense(identity), ExpressionSpread(*this), n_eff, kept,
                         max_components);
}

struct StrangerNeutralSolver::Impl {
  Mat cid;     // Dense(identity)
  Mat spread;  // ExpressionSpread
  Eigen::LDLT<Mat> s1;  // S at n_eff = 1
};

StrangerNeutralSolver::StrangerNeutralSolver(std::shared_ptr<const StrangerNeutralModel> model)
    : model_(std::move(model)) {
  PADFACE_CHECK(model_ != nullptr, "StrangerNeutralSolver needs a model");
  auto impl = std::make_unique<Impl>();
  impl->cid = Dense(model_->identity);
  impl->spread = ExpressionSpread(*model_);
  impl->s1 = FactorS(*model_, impl->cid, impl->spread, 1.0);
  impl_ = std::move(impl);
}

StrangerNeutralSolver::~StrangerNeutralSolver() = default;

Landmarks68 StrangerNeutralSolver::PredictNeutral(const Landmarks68& xbar, double n_eff) const {
  PADFACE_CHECK(n_eff >= 1.0 && std::isfinite(n_eff), "PredictNeutral: n_eff must be >= 1");
  if (!model_->mirror_average) return PredictOne(xbar, n_eff);
  // As StrangerNeutralModel::PredictNeutral, both reads with one factorisation.
  const Eigen::LDLT<Mat> other =
      n_eff == 1.0 ? Eigen::LDLT<Mat>() : FactorS(*model_, impl_->cid, impl_->spread, n_eff);
  const Eigen::LDLT<Mat>& s = n_eff == 1.0 ? impl_->s1 : other;
  return MeanShape(PredictWith(*model_, impl_->cid, s, xbar),
                   MirrorShape(PredictWith(*model_, impl_->cid, s, MirrorShape(xbar))));
}

Landmarks68 StrangerNeutralSolver::PredictOne(const Landmarks68& xbar, double n_eff) const {
  if (n_eff == 1.0) return PredictWith(*model_, impl_->cid, impl_->s1, xbar);
  return PredictWith(*model_, impl_->cid, FactorS(*model_, impl_->cid, impl_->spread, n_eff), xbar);
}

std::vector<ShapeComponent> StrangerNeutralSolver::NeutralUncertainty(double n_eff, double kept,
                                                                       int max_components) const {
  if (n_eff == 1.0 && kept == kNeutralUncertaintyKept &&
      max_components == kNeutralUncertaintyMaxComponents) {
    std::call_once(uncertainty_1_once_, [&] {
      uncertainty_1_ = UncertaintyWith(*model_, impl_->cid, impl_->spread, 1.0, kept, max_components);
    });
    return uncertainty_1_;
  }
  return UncertaintyWith(*model_, impl_->cid, impl_->spread, n_eff, kept, max_components);
}

ClipNeutralPosterior StrangerNeutralSolver::ClipPosterior(const std::vector<Landmarks68>& frames,
                                                          const ClipNeutralOptions& o) const {
  PADFACE_CHECK(!frames.empty() && o.looks >= 1 && std::isfinite(o.looks) && o.student_nu > 0 &&
                    o.max_iterations >= 1 && o.tolerance >= 0,
                "ClipPosterior: frames, looks >= 1, student_nu > 0, max_iterations >= 1");
  const StrangerNeutralModel& m = *model_;
  const Mat& cid = impl_->cid;
  const Mat& spread = impl_->spread;
  const double s2 = m.noise_sd * m.noise_sd;
  const Mat noise = s2 * Mat::Identity(kShapeDims, kShapeDims);
  const int n = static_cast<int>(frames.size());
  const Vec mu = Flatten(m.mean_hf);
  std::vector<Vec> d(n);
  for (int t = 0; t < n; ++t) d[t] = Flatten(frames[t]) - mu;
  // The expression directions: the principal directions of the spread
  // along which the expression varies more than the landmark noise (the
  // clip can tell its frames apart there), and its variance along each.
  const Eigen::SelfAdjointEigenSolver<Mat> es(spread);
  int k_dirs = 0;
  for (int j = kShapeDims - 1; j >= 0 && es.eigenvalues()(j) > s2; --j) ++k_dirs;
  const Mat u = es.eigenvectors().rightCols(k_dirs);
  const Vec lam = es.eigenvalues().tail(k_dirs);
  const std::vector<Vec> cat_means = CategoryMeans(m);
  const double looks = std::min(o.looks, static_cast<double>(n));
  const double dof = static_cast<double>(std::max<size_t>(1, m.expression.components.size()));

  // The prior probability that what the clip holds is no expression: the
  // neutral category's share of the mixture's weights.
  double held_neutral_prior = 0;
  double weights = 0;
  for (const ExpressionCategory& c : m.categories) {
    weights += c.weight;
    if (c.name == "NEU") held_neutral_prior += c.weight;
  }
  if (weights > 0) held_neutral_prior /= weights;
  ClipNeutralPosterior out;
  out.shared.assign(k_dirs, 1.0);
  // Start: the single-frame read of the frames' median.
  Vec i_mean = Flatten(PredictOne(internal::MedianShape(frames), 1.0)) - mu;
  Mat i_cov = cid - cid * impl_->s1.solve(cid);
  std::vector<Vec> y(n);
  std::vector<double> w(n, 1.0);
  for (int it = 1; it <= o.max_iterations; ++it) {
    // Each frame's category offset given the identity so far.
    if (!cat_means.empty()) {
      const Eigen::LDLT<Mat> r(i_cov + spread + noise);
      for (int t = 0; t < n; ++t)
        y[t] = d[t] - m.mixture_strength * ExpectedCategoryMean(m, cat_means, r, d[t] - i_mean);
    } else {
      y = d;
    }
    // Each frame's Student-t weight from its expression energy about the
    // current neutral.
    const std::vector<double> energy = m.ExpressionEnergies(frames, Unflatten(mu + i_mean));
    double sum_w = 0;
    Vec ybar = Vec::Zero(kShapeDims);
    for (int t = 0; t < n; ++t) {
      w[t] = (o.student_nu + dof) / (o.student_nu + dof * energy[t]);
      sum_w += w[t];
      ybar += w[t] * y[t];
    }
    ybar /= sum_w;
    const double eff = std::clamp(looks / n * sum_w, 1.0, looks);
    // The shared fraction of the expression along each direction.
    Vec root_g(k_dirs);
    for (int j = 0; j < k_dirs; ++j) {
      double v = 0;
      if (n > 1) {
        for (int t = 0; t < n; ++t) {
          const double p = u.col(j).dot(y[t] - ybar);
          v += w[t] * p * p;
        }
        v = v / sum_w * n / (n - 1);
      }
      const double per_look = lam(j) > 0 ? std::clamp((v - s2) / lam(j), 0.0, 1.0) : 0.0;
      out.shared[j] = 1.0 - per_look;
      root_g(j) = std::sqrt(out.shared[j] + per_look / eff);
    }
    // G^1/2 = I + U diag(sqrt(g) - 1) U' (U's columns orthonormal).
    const Mat gh = Mat::Identity(kShapeDims, kShapeDims) +
                   u * (root_g.array() - 1.0).matrix().asDiagonal() * u.transpose();
    const Eigen::LDLT<Mat> s(cid + gh * spread * gh + noise);
    Vec next = cid * s.solve(ybar);
    i_cov = cid - cid * s.solve(cid);
    if (held_neutral_prior > 0) {
      // The other hypothesis about what the clip holds: nothing (a = 0, the
      // face at rest whenever it is not moving: every direction per look).
      const Vec g0 = (1.0 / eff) * Vec::Ones(k_dirs);
      const Mat sigma0 = spread + u * ((g0.array() - 1.0) * lam.array()).matrix().asDiagonal() * u.transpose();
      const Eigen::LDLT<Mat> s0(cid + sigma0 + noise);
      const auto log_lik = [&](const Eigen::LDLT<Mat>& f) {
        return -0.5 * ybar.dot(f.solve(ybar)) - 0.5 * f.vectorD().array().abs().log().sum();
      };
      const double l0 = std::log(held_neutral_prior) + log_lik(s0);
      const double l1 = std::log1p(-held_neutral_prior) + log_lik(s);
      const double r0 = 1.0 / (1.0 + std::exp(std::clamp(l1 - l0, -700.0, 700.0)));
      const Vec mean0 = cid * s0.solve(ybar);
      const Mat cov0 = cid - cid * s0.solve(cid);
      const Vec diff = mean0 - next;
      i_cov = r0 * cov0 + (1 - r0) * i_cov + r0 * (1 - r0) * diff * diff.transpose();
      next = r0 * mean0 + (1 - r0) * next;
      out.held_neutral = r0;
    }
    const double move = std::sqrt((next - i_mean).squaredNorm() / kLandmarkCount);
    i_mean = next;
    out.iterations = it;
    out.effective_looks = eff;
    out.mean_weight = sum_w / n;
    if (move <= o.tolerance) break;
  }
  out.neutral_hf = Unflatten(mu + i_mean);
  out.uncertainty =
      PosteriorComponents(i_cov, kNeutralUncertaintyKept, kNeutralUncertaintyMaxComponents);
  return out;
}

double StrangerNeutralModel::ExpressionEnergy(const Landmarks68& shape,
                                              const Landmarks68& neutral) const {
  return ExpressionEnergies({shape}, neutral)[0];
}

std::vector<double> StrangerNeutralModel::ExpressionEnergies(const std::vector<Landmarks68>& shapes,
                                                             const Landmarks68& neutral) const {
  const Vec n = Flatten(neutral);
  const double s2 = noise_sd * noise_sd;
  std::vector<double> out;
  out.reserve(shapes.size());
  for (const Landmarks68& s : shapes) {
    const Vec e = Flatten(s) - n;
    double sum = 0;
    for (const ShapeComponent& k : expression.components) {
      const double c = Eigen::Map<const Vec>(k.direction.data(), kShapeDims).dot(e);
      sum += c * c / (k.variance + s2);
    }
    // Without components: the isotropic floor alone.
    out.push_back(expression.components.empty()
                      ? e.squaredNorm() / (expression.variance_floor + s2) / kShapeDims
                      : sum / static_cast<double>(expression.components.size()));
  }
  return out;
}

Expected<StrangerNeutralModel> TrainStrangerNeutral(const std::vector<ShapeSample>& samples,
                                                    const StrangerTrainOptions& o) {
  if (!(o.variance_kept > 0 && o.variance_kept <= 1) || o.max_identity_components < 1 ||
      o.max_expression_components < 1 || !(o.min_noise_sd > 0) ||
      !(o.neutral_category_weight >= 0) || !(o.mixture_strength >= 0 && o.mixture_strength <= 1)) {
    return Error{"stranger neutral training options out of range"};
  }
  // Per person: the neutral shapes.
  std::map<std::string, std::vector<Vec>> neutrals;
  std::map<std::string, std::string> set_of;
  for (const ShapeSample& s : samples) {
    for (const Point2& p : s.landmarks_hf) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
        return Error{s.set + "/" + s.name + ": landmark coordinates must be finite"};
      }
    }
    if (s.neutral) neutrals[s.set + "\x1f" + s.subject].push_back(Flatten(s.landmarks_hf));
  }
  if (neutrals.size() < 10) {
    return Error{fmt::format("stranger neutral: {} persons with a neutral shape; at least 10 needed",
                             neutrals.size())};
  }
  std::map<std::string, Vec> person_neutral;
  double noise_ss = 0;
  int noise_n = 0;
  for (const auto& [key, shapes] : neutrals) {
    Vec m = Vec::Zero(kShapeDims);
    for (const Vec& v : shapes) m += v;
    m /= static_cast<double>(shapes.size());
    person_neutral[key] = m;
    if (shapes.size() > 1) {
      for (const Vec& v : shapes) noise_ss += (v - m).squaredNorm();
      noise_n += static_cast<int>((shapes.size() - 1) * kShapeDims);
    }
  }
  const double k = static_cast<double>(person_neutral.size());
  Vec mu = Vec::Zero(kShapeDims);
  for (const auto& [key, v] : person_neutral) mu += v / k;
  Mat cid = Mat::Zero(kShapeDims, kShapeDims);
  for (const auto& [key, v] : person_neutral) cid += (v - mu) * (v - mu).transpose() / (k - 1);
  // Expression: second moment of (expressive - own neutral), every category
  // weighted equally, neutral counted as a category of zero displacement.
  std::map<std::string, std::vector<Vec>> by_category;
  std::map<std::string, std::pair<int, int>> per_set;  // neutral persons, expressive shapes
  for (const auto& [key, v] : person_neutral) ++per_set[key.substr(0, key.find('\x1f'))].first;
  for (const ShapeSample& s : samples) {
    if (s.neutral) continue;
    auto it = person_neutral.find(s.set + "\x1f" + s.subject);
    if (it == person_neutral.end()) continue;
    if (s.category.empty()) return Error{s.set + "/" + s.name + ": expressive shape without a category"};
    by_category[s.category].push_back(Flatten(s.landmarks_hf) - it->second);
    ++per_set[s.set].second;
  }
  size_t expressive = 0;
  for (const auto& [c, v] : by_category) expressive += v.size();
  if (expressive < 10) {
    return Error{fmt::format(
        "stranger neutral: {} expressive shapes of persons with a neutral; at least 10 needed",
        expressive)};
  }
  const double total_weight = static_cast<double>(by_category.size()) + o.neutral_category_weight;
  Mat cex = Mat::Zero(kShapeDims, kShapeDims);
  for (const auto& [c, deltas] : by_category) {
    const double w = 1.0 / (total_weight * static_cast<double>(deltas.size()));
    for (const Vec& d : deltas) cex += w * d * d.transpose();
  }
  StrangerNeutralModel m;
  m.noise_sd = std::max(o.min_noise_sd, noise_n > 0 ? std::sqrt(noise_ss / noise_n) : 0.0);
  const double floor = 1e-6;
  m.identity = Compress(cid, o.variance_kept, o.max_identity_components, floor);
  m.expression = Compress(cex, o.variance_kept, o.max_expression_components, floor);
  if (o.category_mixture) {
    // Per category its mean displacement; within: the spread about it,
    // every expressive category weighted equally.
    Mat cw = Mat::Zero(kShapeDims, kShapeDims);
    for (const auto& [c, deltas] : by_category) {
      Vec mean = Vec::Zero(kShapeDims);
      for (const Vec& d : deltas) mean += d / static_cast<double>(deltas.size());
      const double w = 1.0 / (static_cast<double>(by_category.size()) * static_cast<double>(deltas.size()));
      for (const Vec& d : deltas) cw += w * (d - mean) * (d - mean).transpose();
      m.categories.push_back({c, 1.0, std::vector<double>(mean.data(), mean.data() + kShapeDims)});
    }
    if (o.neutral_category_weight > 0) {
      m.categories.push_back({"NEU", o.neutral_category_weight, std::vector<double>(kShapeDims, 0.0)});
    }
    m.within = Compress(cw, o.variance_kept, o.max_expression_components, floor);
    m.mixture_strength = o.mixture_strength;
  }
  m.mirror_average = o.mirror_average;
  m.mean_hf = Unflatten(mu);
  for (const auto& [set, counts] : per_set) {
    m.sources.push_back(fmt::format("{}: {} persons with a neutral, {} expressive shapes", set,
                                    counts.first, counts.second));
  }
  std::string cats;
  for (const auto& [c, v] : by_category) cats += fmt::format("{}{} {}", cats.empty() ? "" : ", ", c, v.size());
  m.description = fmt::format(
      "Stranger neutral shape model (padface neutral train): identity from {} persons' neutral "
      "faces ({} components), expression from {} expressive-minus-neutral shapes ({}; {} "
      "components), landmark noise {:.4f}",
      person_neutral.size(), m.identity.components.size(), expressive, cats,
      m.expression.components.size(), m.noise_sd);
  // Through the file format and back, so that a trained model and a loaded
  // one predict the same (the stored numbers are rounded).
  return ParseStrangerNeutralModel(ToJson(m), "trained model");
}

std::string ToJson(const StrangerNeutralModel& m) {
  nlohmann::ordered_json j;
  j["schema"] = kSchema;
  j["version"] = kSchemaVersion;
  j["description"] = m.description;
  j["frame"] =
      "head frame: origin midway between the eye centres (corner midpoints), x toward the "
      "subject's left, y up, unit = eye-centre distance; iBUG-68 0-based order; a shape "
      "vector is x0 y0 x1 y1 ... x67 y67";
  j["sources"] = m.sources;
  nlohmann::ordered_json mean = nlohmann::ordered_json::array();
  for (const Point2& p : m.mean_hf) mean.push_back({Round(p.x, 1e-6), Round(p.y, 1e-6)});
  j["mean"] = mean;
  j["noise_sd"] = Round(m.noise_sd, 1e-7);
  const auto rounded = [](const std::vector<double>& v, double q) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (double x : v) a.push_back(Round(x, q));
    return a;
  };
  const auto cov = [&](const ShapeCovariance& c) {
    nlohmann::ordered_json out;
    out["variance_floor"] = Round(c.variance_floor, 1e-9);
    nlohmann::ordered_json comps = nlohmann::ordered_json::array();
    for (const ShapeComponent& k : c.components) {
      nlohmann::ordered_json comp;
      comp["variance"] = Round(k.variance, 1e-9);
      comp["direction"] = rounded(k.direction, 1e-6);
      comps.push_back(comp);
    }
    out["components"] = comps;
    return out;
  };
  j["identity"] = cov(m.identity);
  j["expression"] = cov(m.expression);
  if (!m.categories.empty()) {
    nlohmann::ordered_json cats = nlohmann::ordered_json::array();
    for (const ExpressionCategory& c : m.categories) {
      nlohmann::ordered_json o;
      o["name"] = c.name;
      o["weight"] = Round(c.weight, 1e-9);
      o["mean"] = rounded(c.mean, 1e-6);
      cats.push_back(o);
    }
    j["categories"] = cats;
    j["within"] = cov(m.within);
    j["mixture_strength"] = Round(m.mixture_strength, 1e-9);
  }
  if (m.mirror_average) j["mirror_average"] = true;
  return j.dump(1) + "\n";
}

Expected<StrangerNeutralModel> ParseStrangerNeutralModel(const std::string& text,
                                                         const std::string& origin) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    return Error{origin + ": not valid JSON: " + e.what()};
  }
  const auto number = [&](const nlohmann::json& v, const std::string& field,
                          bool positive) -> Expected<double> {
    if (!v.is_number()) return Error{origin + ": " + field + ": expected a number"};
    const double d = v.get<double>();
    if (!std::isfinite(d) || (positive && !(d > 0))) {
      return Error{origin + ": " + field + (positive ? ": must be finite and > 0" : ": must be finite")};
    }
    return d;
  };
  if (!j.is_object()) return Error{origin + ": expected a JSON object"};
  if (j.value("schema", "") != kSchema) {
    return Error{origin + ": schema: expected \"" + std::string(kSchema) + "\""};
  }
  if (!j.contains("version") || !j["version"].is_number_integer() ||
      j["version"].get<int>() != kSchemaVersion) {
    return Error{origin + ": version: expected " + std::to_string(kSchemaVersion)};
  }
  StrangerNeutralModel m;
  if (j.contains("description") && j["description"].is_string()) m.description = j["description"];
  if (j.contains("sources")) {
    if (!j["sources"].is_array()) return Error{origin + ": sources: expected an array of strings"};
    for (const auto& s : j["sources"]) {
      if (!s.is_string()) return Error{origin + ": sources: expected an array of strings"};
      m.sources.push_back(s.get<std::string>());
    }
  }
  if (!j.contains("mean") || !j["mean"].is_array() || j["mean"].size() != kLandmarkCount) {
    return Error{origin + ": mean: expected 68 [x, y] pairs"};
  }
  for (int i = 0; i < kLandmarkCount; ++i) {
    const auto& q = j["mean"][i];
    const std::string f = "mean[" + std::to_string(i) + "]";
    if (!q.is_array() || q.size() != 2) return Error{origin + ": " + f + ": expected [x, y]"};
    auto x = number(q[0], f, false);
    if (!x) return x.error();
    auto y = number(q[1], f, false);
    if (!y) return y.error();
    m.mean_hf[i] = {*x, *y};
  }
  if (!j.contains("noise_sd")) return Error{origin + ": noise_sd: missing"};
  auto noise = number(j["noise_sd"], "noise_sd", true);
  if (!noise) return noise.error();
  m.noise_sd = *noise;
  const bool has_categories = j.contains("categories");
  if (has_categories) {
    if (!j["categories"].is_array() || j["categories"].empty()) {
      return Error{origin + ": categories: expected a non-empty array"};
    }
    for (size_t k = 0; k < j["categories"].size(); ++k) {
      const auto& c = j["categories"][k];
      const std::string f = fmt::format("categories[{}]", k);
      if (!c.is_object() || !c.contains("name") || !c["name"].is_string() || !c.contains("weight") ||
          !c.contains("mean") || !c["mean"].is_array() || c["mean"].size() != kShapeDims) {
        return Error{origin + ": " + f + ": expected {name, weight, mean: " +
                     std::to_string(kShapeDims) + " numbers}"};
      }
      ExpressionCategory ec;
      ec.name = c["name"].get<std::string>();
      auto w = number(c["weight"], f + ".weight", true);
      if (!w) return w.error();
      ec.weight = *w;
      for (const auto& v : c["mean"]) {
        auto x = number(v, f + ".mean", false);
        if (!x) return x.error();
        ec.mean.push_back(*x);
      }
      m.categories.push_back(std::move(ec));
    }
    if (j.contains("mixture_strength")) {
      auto lam = number(j["mixture_strength"], "mixture_strength", false);
      if (!lam) return lam.error();
      if (!(*lam >= 0.0 && *lam <= 1.0)) {
        return Error{origin + ": mixture_strength: must be in [0, 1], got " + fmt::format("{:g}", *lam)};
      }
      m.mixture_strength = *lam;
    }
  }
  if (j.contains("mirror_average")) {
    if (!j["mirror_average"].is_boolean()) return Error{origin + ": mirror_average: expected true or false"};
    m.mirror_average = j["mirror_average"].get<bool>();
  }
  std::vector<const char*> covs = {"identity", "expression"};
  if (has_categories) covs.push_back("within");
  for (const char* name : covs) {
    if (!j.contains(name) || !j[name].is_object()) return Error{origin + ": " + name + ": expected an object"};
    const auto& c = j[name];
    ShapeCovariance& out = std::string(name) == "identity"     ? m.identity
                           : std::string(name) == "expression" ? m.expression
                                                               : m.within;
    if (!c.contains("variance_floor")) return Error{origin + ": " + name + ".variance_floor: missing"};
    auto fl = number(c["variance_floor"], std::string(name) + ".variance_floor", true);
    if (!fl) return fl.error();
    out.variance_floor = *fl;
    if (!c.contains("components") || !c["components"].is_array()) {
      return Error{origin + ": " + name + ".components: expected an array"};
    }
    for (size_t k = 0; k < c["components"].size(); ++k) {
      const auto& comp = c["components"][k];
      const std::string f = fmt::format("{}.components[{}]", name, k);
      if (!comp.is_object() || !comp.contains("variance") || !comp.contains("direction")) {
        return Error{origin + ": " + f + ": expected {variance, direction}"};
      }
      auto var = number(comp["variance"], f + ".variance", true);
      if (!var) return var.error();
      const auto& dir = comp["direction"];
      if (!dir.is_array() || dir.size() != kShapeDims) {
        return Error{origin + ": " + f + ".direction: expected " + std::to_string(kShapeDims) + " numbers"};
      }
      ShapeComponent sc;
      sc.variance = *var;
      double norm2 = 0;
      for (size_t i = 0; i < dir.size(); ++i) {
        auto v = number(dir[i], f + ".direction", false);
        if (!v) return v.error();
        sc.direction.push_back(*v);
        norm2 += *v * *v;
      }
      if (std::abs(std::sqrt(norm2) - 1.0) > 1e-3) {
        return Error{origin + ": " + f + ".direction: must have unit length (has " +
                     fmt::format("{:.4f}", std::sqrt(norm2)) + ")"};
      }
      out.components.push_back(std::move(sc));
    }
  }
  return m;
}

Expected<StrangerNeutralModel> LoadStrangerNeutralModel(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return text.error();
  return ParseStrangerNeutralModel(*text, path);
}

const StrangerNeutralModel& DefaultStrangerNeutralModel() {
  static const StrangerNeutralModel kModel = [] {
    auto m = ParseStrangerNeutralModel(embedded::kStrangerNeutralJson,
                                       "models/stranger_neutral.json (built in)");
    PADFACE_CHECK(m.ok(), "the built-in stranger neutral model must parse");
    return *m;
  }();
  return kModel;
}

std::string FormatShapeSamplesCsv(const std::vector<ShapeSample>& samples) {
  std::ostringstream out;
  out << "set,subject,image,neutral,category";
  for (int i = 0; i < kLandmarkCount; ++i) out << ",x" << i << ",y" << i;
  out << "\n";
  for (const ShapeSample& s : samples) {
    out << CsvField(s.set) << "," << CsvField(s.subject) << "," << CsvField(s.name) << ","
        << (s.neutral ? 1 : 0) << "," << CsvField(s.category);
    for (const Point2& p : s.landmarks_hf) out << fmt::format(",{:.6f},{:.6f}", p.x, p.y);
    out << "\n";
  }
  return out.str();
}

Expected<std::vector<ShapeSample>> ParseShapeSamplesCsv(const std::string& text,
                                                        const std::string& origin) {
  auto t = CsvTable::Parse(text, origin);
  if (!t) return t.error();
  std::vector<size_t> cols;
  for (const std::string c : {"set", "subject", "image", "neutral", "category"}) {
    auto k = t->Column(c);
    if (!k) return Error{origin + ": missing column " + c};
    cols.push_back(*k);
  }
  std::vector<size_t> xy;
  for (int i = 0; i < kLandmarkCount; ++i) {
    for (const char* axis : {"x", "y"}) {
      auto k = t->Column(axis + std::to_string(i));
      if (!k) return Error{origin + ": missing column " + std::string(axis) + std::to_string(i)};
      xy.push_back(*k);
    }
  }
  std::vector<ShapeSample> out;
  for (size_t r = 0; r < t->rows(); ++r) {
    const std::string where = origin + ":" + std::to_string(t->LineOf(r));
    ShapeSample s;
    s.set = t->At(r, cols[0]);
    s.subject = t->At(r, cols[1]);
    s.name = t->At(r, cols[2]);
    const std::string& n = t->At(r, cols[3]);
    if (n != "0" && n != "1") return Error{where + ": neutral: expected 0 or 1"};
    s.neutral = n == "1";
    s.category = t->At(r, cols[4]);
    if (s.set.empty() || s.subject.empty()) return Error{where + ": set and subject must not be empty"};
    for (int i = 0; i < kShapeDims; ++i) {
      auto v = ParseDouble(t->At(r, xy[i]));
      if (!v || !std::isfinite(*v)) {
        return Error{where + ": " + (i % 2 ? "y" : "x") + std::to_string(i / 2) +
                     ": expected a finite number"};
      }
      (i % 2 ? s.landmarks_hf[i / 2].y : s.landmarks_hf[i / 2].x) = *v;
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace padface::tracking
