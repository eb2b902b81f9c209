#include "padface/runtime/faithful_retarget.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "padface/synth/forward.h"

namespace padface::runtime {
using tracking::MeasurePeps;
using tracking::NeutralFaceFromPixels;
using tracking::ObservedFapNumbers;
using tracking::PepMeasureOptions;
using synth::Avatar;
using synth::AvatarFapsOfMeasured;
using synth::Camera;
using synth::ProjectLandmarks;
namespace {
// Central-difference step of the Jacobian, in each FAP's own unit (a few
// tenths of a millimetre on the avatar: small against the expressions, large
// against float noise).
constexpr double kJacobianStep = 60.0;
// Step halvings tried before a correction step is given up.
constexpr int kHalvings = 3;

PepMeasureOptions AvatarReadOptions() {
  PepMeasureOptions o;
  o.correct_foreshortening = false;  // the avatar is drawn frontal, no pose to undo
  o.neutral_noise_reference_sd = 0.0;
  return o;
}
}  // namespace

Expected<FaithfulRetargeter> FaithfulRetargeter::Create(const Avatar& avatar,
                                                        const PepFapTemplates& templates,
                                                        const FaithfulRetargetOptions& options) {
  if (!(std::isfinite(options.gain) && options.gain > 0.0 && options.gain <= 4.0))
    return Error{"faithful raw path: gain must be in (0, 4], got " + std::to_string(options.gain)};
  if (options.iterations < 0 || options.iterations > 20)
    return Error{"faithful raw path: iterations must be in [0, 20], got " +
                 std::to_string(options.iterations)};
  if (options.relinearize < 0 || options.relinearize > 10)
    return Error{"faithful raw path: relinearize must be in [0, 10], got " +
                 std::to_string(options.relinearize)};
  if (!(std::isfinite(options.ridge) && options.ridge >= 0.0))
    return Error{"faithful raw path: ridge must be >= 0"};
  FaithfulRetargeter r;
  r.avatar_ = &avatar;
  r.templates_ = templates;
  r.options_ = options;
  r.numbers_ = ObservedFapNumbers();
  Faps rest;
  for (const FapValue& v : templates.avatar.rest) rest[v.fap] += v.value;
  auto neutral = NeutralFaceFromPixels(ProjectLandmarks(avatar, rest, Camera(r.camera_)));
  if (!neutral) return Error{"faithful raw path: the avatar's resting face: " + neutral.error().message};
  r.neutral_ = std::move(*neutral);
  const int n = static_cast<int>(r.numbers_.size());
  r.weight_.resize(n);
  for (int i = 0; i < n; ++i) r.weight_(i) = r.neutral_.fapu.Unit(FapTable(r.numbers_[i]).unit);
  r.jacobian_ = r.JacobianAt(rest);
  return r;
}

Eigen::MatrixXd FaithfulRetargeter::JacobianAt(const Faps& at) const {
  const int n = static_cast<int>(numbers_.size());
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < n; ++k) {
    Faps plus = at, minus = at;
    plus[numbers_[k]] += kJacobianStep;
    minus[numbers_[k]] -= kJacobianStep;
    if (numbers_[k] == 3) minus[3] = std::max(0.0, minus[3]);  // the jaw cannot rise
    const double h = plus[numbers_[k]] - minus[numbers_[k]];
    const Faps a = Read(plus), b = Read(minus);
    for (int i = 0; i < n; ++i) j(i, k) = (a[numbers_[i]] - b[numbers_[i]]) / h;
  }
  return j;
}

Faps FaithfulRetargeter::Read(const Faps& faps) const {
  const Landmarks68 px = ProjectLandmarks(*avatar_, faps, Camera(camera_));
  return MeasurePeps(px, neutral_, templates_, {}, AvatarReadOptions()).observed_faps;
}

FaithfulFaps FaithfulRetargeter::Retarget(const Faps& observed, const Peps& peps) const {
  const int n = static_cast<int>(numbers_.size());
  Faps rest;
  for (const FapValue& v : templates_.avatar.rest) rest[v.fap] += v.value;
  // What landmarks cannot see comes from the measured PEPs (cheeks, nose,
  // pout, gaze); at the observed numbers the resting face, the solve adds
  // the rest.
  Faps f = AvatarFapsOfMeasured(templates_, peps);
  for (int num : numbers_) f[num] = rest[num];

  Eigen::VectorXd target(n);
  for (int i = 0; i < n; ++i) {
    const double v = observed[numbers_[i]];
    target(i) = std::isfinite(v) ? options_.gain * v : 0.0;
  }
  const Eigen::VectorXd w2 = weight_.array().square();
  const auto residual = [&](const Faps& at) {
    const Faps read = Read(at);
    Eigen::VectorXd r(n);
    for (int i = 0; i < n; ++i) r(i) = target(i) - read[numbers_[i]];
    return r;
  };
  Eigen::VectorXd r = residual(f);
  const auto cost = [&](const Eigen::VectorXd& x) { return x.cwiseProduct(weight_).squaredNorm(); };
  // Gauss-Newton steps on the residual read off the avatar with a fixed
  // Jacobian (the chord method); a step that makes the misfit worse is
  // halved (the lips' contact and the lids are not linear), up to
  // kHalvings times, then that Jacobian is given up.
  const auto descend = [&](const Eigen::MatrixXd& jac) {
    Eigen::MatrixXd normal = jac.transpose() * w2.asDiagonal() * jac;
    normal.diagonal().array() += options_.ridge * std::max(normal.trace() / n, 1e-12);
    const auto solver = normal.ldlt();
    for (int step = 0; step <= options_.iterations; ++step) {
      const Eigen::VectorXd d = solver.solve(jac.transpose() * w2.asDiagonal() * r);
      bool improved = false;
      double t = 1.0;
      for (int h = 0; h <= kHalvings && !improved; ++h, t *= 0.5) {
        Faps next = f;
        for (int k = 0; k < n; ++k) next[numbers_[k]] += t * d(k);
        next[3] = std::max(0.0, next[3]);
        const Eigen::VectorXd rn = residual(next);
        if (cost(rn) < cost(r)) {
          f = next;
          r = rn;
          improved = true;
        }
      }
      if (!improved) return;
    }
  };
  // First with the resting face's Jacobian, then `relinearize` rounds with
  // the Jacobian taken again at the solution so far: the lips' contact makes
  // the resting face's Jacobian wrong for an open mouth.
  descend(jacobian_);
  for (int round = 0; round < options_.relinearize; ++round) descend(JacobianAt(f));
  FaithfulFaps out;
  out.faps = f;
  out.residual_hf = std::sqrt(r.cwiseProduct(weight_).squaredNorm() / n);
  out.target_hf = std::sqrt(target.cwiseProduct(weight_).squaredNorm() / n);
  return out;
}

}  // namespace padface::runtime
