#include "padface/tracking/neutral.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <nlohmann/json.hpp>

#include "padface/core/io.h"
#include "padface/core/text.h"
#include "padface_tracking_embedded.h"
#include "median.h"

namespace padface::tracking {
namespace {

using internal::MedianInPlace;
using internal::MedianShape;

constexpr int kPriorSchemaVersion = 1;
// A profile's landmark further than this from the eye midpoint, in eye
// distances (the head frame's unit), is not a face's: a real face's 68
// landmarks lie within about 2 (a JAFFE profile: -1.67 to +1.04).
constexpr double kMaxHeadFrameCoordinate = 5.0;

}  // namespace

const std::vector<int>& RigidLandmarks() {
  static const std::vector<int> kRigid = {0,  1,  15, 16, 27, 28, 29, 30, 31,
                                          32, 33, 34, 35, 36, 39, 42, 45};
  return kRigid;
}

Landmarks68 AlignRigid(const Landmarks68& from, const Landmarks68& to) {
  // In the head frame the eye centres are fixed by construction (origin and
  // unit); what the rigid points add is the face's vertical proportion:
  // y' = a y about the eye line, fitted (least squares) on the nose (27-35).
  double syy = 0, syt = 0;
  for (int i = 27; i <= 35; ++i) {
    syy += from[i].y * from[i].y;
    syt += from[i].y * to[i].y;
  }
  const double a = syy > 1e-12 ? syt / syy : 1.0;
  Landmarks68 out = from;
  for (Point2& p : out) p.y *= a;
  return out;
}

const char* NeutralModeName(NeutralMode m) {
  switch (m) {
    case NeutralMode::kGiven: return "given";
    case NeutralMode::kCalibrating: return "calibrating";
    case NeutralMode::kStranger: return "stranger";
    case NeutralMode::kEstimated: return "estimated";
  }
  return "?";
}

Expected<NeutralFacePrior> ParseNeutralFacePrior(const std::string& text, const std::string& origin) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    return Error{origin + ": not valid JSON: " + e.what()};
  }
  try {
    if (j.value("schema", "") != "padface.neutral_face") {
      return Error{origin + ": schema: expected \"padface.neutral_face\""};
    }
    if (j.value("version", 0) != kPriorSchemaVersion) {
      return Error{origin + ": version: expected " + std::to_string(kPriorSchemaVersion)};
    }
    NeutralFacePrior p;
    p.description = j.value("description", "");
    const auto read = [&](const char* key, auto* out) -> Status {
      const auto& a = j.at(key);
      if (!a.is_array() || a.size() != kLandmarkCount) {
        return Error{origin + ": " + key + ": expected 68 [x, y] pairs"};
      }
      for (int i = 0; i < kLandmarkCount; ++i) {
        const auto& q = a[i];
        if (!q.is_array() || q.size() != 2 || !q[0].is_number() || !q[1].is_number()) {
          return Error{origin + ": " + key + "[" + std::to_string(i) + "]: expected [x, y]"};
        }
        (*out)[i] = {q[0].get<double>(), q[1].get<double>()};
      }
      return Status::Ok();
    };
    if (Status s = read("mean", &p.mean_hf); !s) return s.error();
    if (Status s = read("sd_identity", &p.sd_identity); !s) return s.error();
    if (Status s = read("sd_expression", &p.sd_expression); !s) return s.error();
    for (int i = 0; i < kLandmarkCount; ++i) {
      for (const auto* a : {&p.sd_identity, &p.sd_expression}) {
        if (!((*a)[i].x > 0) || !((*a)[i].y > 0)) {
          return Error{origin + ": landmark " + std::to_string(i) + ": standard deviations must be > 0"};
        }
      }
    }
    return p;
  } catch (const std::exception& e) {
    return Error{origin + ": " + e.what()};
  }
}

Expected<NeutralFacePrior> LoadNeutralFacePrior(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return text.error();
  return ParseNeutralFacePrior(*text, path);
}

std::string ToJson(const NeutralFacePrior& p) {
  nlohmann::ordered_json j;
  j["schema"] = "padface.neutral_face";
  j["version"] = kPriorSchemaVersion;
  j["description"] = p.description;
  j["frame"] =
      "head frame: origin midway between the eye centres (corner midpoints), x toward the "
      "subject's left, y up, unit = eye-centre distance; iBUG-68 0-based order";
  const auto arr = [](const auto& a) {
    nlohmann::ordered_json out = nlohmann::ordered_json::array();
    for (const Point2& q : a) {
      out.push_back({std::round(q.x * 1e5) / 1e5, std::round(q.y * 1e5) / 1e5});
    }
    return out;
  };
  j["mean"] = arr(p.mean_hf);
  j["sd_identity"] = arr(p.sd_identity);
  j["sd_expression"] = arr(p.sd_expression);
  return j.dump(1) + "\n";
}

const NeutralFacePrior& DefaultNeutralFacePrior() {
  static const NeutralFacePrior kPrior = [] {
    auto p = ParseNeutralFacePrior(embedded::kNeutralFaceJson, "models/neutral_face.json (built in)");
    PADFACE_CHECK(p.ok(), "the built-in neutral face prior must parse");
    return *p;
  }();
  return kPrior;
}

std::string NeutralProfileJson(const NeutralFace& face, const std::string& source) {
  nlohmann::ordered_json j;
  j["schema"] = "padface.neutral_profile";
  j["version"] = 1;
  j["source"] = source;
  j["frame"] =
      "head frame: origin midway between the eye centres, x toward the subject's left, y up, "
      "unit = eye-centre distance; iBUG-68 0-based order";
  nlohmann::ordered_json lm = nlohmann::ordered_json::array();
  for (const Point2& q : face.landmarks_hf)
    lm.push_back({std::round(q.x * 1e6) / 1e6, std::round(q.y * 1e6) / 1e6});
  j["landmarks"] = lm;
  if (face.pupils_hf) {
    const PupilPair& p = *face.pupils_hf;
    j["pupils"] = {{"right", {p.right.x, p.right.y}},
                   {"left", {p.left.x, p.left.y}},
                   {"right_confidence", p.right_confidence},
                   {"left_confidence", p.left_confidence}};
  }
  j["yaw_deg"] = face.yaw_rad * 180.0 / M_PI;
  j["pitch_deg"] = face.pitch_rad * 180.0 / M_PI;
  j["confidence"] = face.confidence;
  return j.dump(1) + "\n";
}

Expected<NeutralFace> ParseNeutralProfile(const std::string& text, const std::string& origin) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    return Error{origin + ": not valid JSON: " + e.what()};
  }
  const auto finite = [&](const nlohmann::json& v, const std::string& field) -> Expected<double> {
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      return Error{origin + ": " + field + ": expected a finite number"};
    return v.get<double>();
  };
  // A head-frame point: finite, and inside the face.
  const auto point = [&](const nlohmann::json& jx, const nlohmann::json& jy,
                         const std::string& field) -> Expected<Point2> {
    auto x = finite(jx, field);
    if (!x) return x.error();
    auto y = finite(jy, field);
    if (!y) return y.error();
    if (std::abs(*x) > kMaxHeadFrameCoordinate || std::abs(*y) > kMaxHeadFrameCoordinate)
      return Error{origin + ": " + field + ": [" + FormatNumber(*x) + ", " + FormatNumber(*y) +
                   "] is outside the face (each coordinate within +-" +
                   FormatNumber(kMaxHeadFrameCoordinate) +
                   " eye distances of the eye midpoint, head frame)"};
    return Point2{*x, *y};
  };
  if (!j.is_object() || j.value("schema", "") != "padface.neutral_profile")
    return Error{origin + ": schema: expected \"padface.neutral_profile\""};
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1)
    return Error{origin + ": version: expected 1"};
  if (!j.contains("landmarks") || !j["landmarks"].is_array() || j["landmarks"].size() != kLandmarkCount)
    return Error{origin + ": landmarks: expected 68 [x, y] pairs"};
  Landmarks68 lm;
  for (int i = 0; i < kLandmarkCount; ++i) {
    const auto& q = j["landmarks"][i];
    const std::string f = "landmarks[" + std::to_string(i) + "]";
    if (!q.is_array() || q.size() != 2) return Error{origin + ": " + f + ": expected [x, y]"};
    auto pt = point(q[0], q[1], f);
    if (!pt) return pt.error();
    lm[i] = *pt;
  }
  std::vector<PupilPair> pupils;
  if (j.contains("pupils")) {
    const auto& p = j["pupils"];
    PupilPair pp;
    for (const char* side : {"right", "left"}) {
      if (!p.is_object() || !p.contains(side) || !p[side].is_array() || p[side].size() != 2)
        return Error{origin + ": pupils." + side + ": expected [x, y]"};
      auto pt = point(p[side][0], p[side][1], std::string("pupils.") + side);
      if (!pt) return pt.error();
      (std::string(side) == "right" ? pp.right : pp.left) = *pt;
      const std::string ck = std::string(side) + "_confidence";
      auto c = finite(p.value(ck, nlohmann::json(1.0)), "pupils." + ck);
      if (!c) return c.error();
      if (*c < 0 || *c > 1) return Error{origin + ": pupils." + ck + ": must lie in [0, 1]"};
      (std::string(side) == "right" ? pp.right_confidence : pp.left_confidence) = *c;
    }
    pupils.push_back(pp);
  }
  double conf = 1.0, yaw = 0, pitch = 0;
  for (auto [key, out, lo, hi] : {std::tuple{"confidence", &conf, 0.0, 1.0},
                                  std::tuple{"yaw_deg", &yaw, -90.0, 90.0},
                                  std::tuple{"pitch_deg", &pitch, -90.0, 90.0}}) {
    if (!j.contains(key)) continue;
    auto v = finite(j[key], key);
    if (!v) return v.error();
    if (*v < lo || *v > hi)
      return Error{origin + ": " + key + ": must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"};
    *out = *v;
  }
  auto face = MakeNeutralFace({lm}, pupils, conf);
  if (!face) return Error{origin + ": landmarks: " + face.error().message};
  face->yaw_rad = yaw * M_PI / 180.0;
  face->pitch_rad = pitch * M_PI / 180.0;
  return face;
}

Expected<NeutralFace> LoadNeutralProfile(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return text.error();
  return ParseNeutralProfile(*text, path);
}

NeutralEstimator NeutralEstimator::Given(NeutralFace face) {
  NeutralEstimator e;
  e.mode_ = e.initial_mode_ = NeutralMode::kGiven;
  e.current_ = e.initial_ = std::move(face);
  return e;
}

NeutralEstimator NeutralEstimator::Estimated(NeutralFace face) {
  NeutralEstimator e = Given(std::move(face));
  e.mode_ = e.initial_mode_ = NeutralMode::kEstimated;
  return e;
}

NeutralEstimator NeutralEstimator::Stranger(NeutralFacePrior prior, const StrangerNeutralOptions& o) {
  PADFACE_CHECK(o.sample_interval_s > 0 && o.max_samples >= 4 && o.expression_time_constant_s > 0,
                "stranger neutral options out of range");
  NeutralEstimator e;
  e.mode_ = e.initial_mode_ = NeutralMode::kStranger;
  e.prior_ = std::move(prior);
  e.o_ = o;
  e.interval_s_ = o.sample_interval_s;
  return e;
}

NeutralEstimator NeutralEstimator::Learned(std::shared_ptr<const StrangerNeutralModel> model,
                                           const StrangerNeutralOptions& o) {
  PADFACE_CHECK(model != nullptr, "NeutralEstimator::Learned needs a model");
  return Learned(std::make_shared<const StrangerNeutralSolver>(std::move(model)), o);
}

NeutralEstimator NeutralEstimator::Learned(std::shared_ptr<const StrangerNeutralSolver> solver,
                                           const StrangerNeutralOptions& o) {
  PADFACE_CHECK(solver != nullptr, "NeutralEstimator::Learned needs a model");
  PADFACE_CHECK(o.calm_fraction > 0 && o.calm_fraction <= 1 && o.learned_time_constant_s > 0 &&
                    o.calm_energy > 0 && o.clip_student_nu > 0,
                "stranger neutral options out of range");
  NeutralEstimator e = Stranger(NeutralFacePrior{}, o);
  e.prior_.reset();
  e.solver_ = std::move(solver);
  return e;
}

NeutralEstimator NeutralEstimator::DefaultStranger(const StrangerNeutralOptions& o) {
  static const std::shared_ptr<const StrangerNeutralSolver> kSolver =
      std::make_shared<const StrangerNeutralSolver>(
          std::make_shared<const StrangerNeutralModel>(DefaultStrangerNeutralModel()));
  return Learned(kSolver, o);
}

void NeutralEstimator::Reset() {
  mode_ = initial_mode_;
  current_ = initial_;
  samples_.clear();
  pupil_samples_.clear();
  yaw_samples_.clear();
  pitch_samples_.clear();
  calib_.clear();
  calib_pupils_.clear();
  interval_s_ = o_.sample_interval_s;
  calm_seconds_ = 0;
  next_sample_t_ = -1e300;
  has_t_ = false;
  first_t_ = last_t_ = 0;
}

void NeutralEstimator::BeginCalibration(double) {
  if (mode_ != NeutralMode::kCalibrating) mode_before_calib_ = mode_;
  mode_ = NeutralMode::kCalibrating;
  calib_.clear();
  calib_pupils_.clear();
  calib_yaw_.clear();
  calib_pitch_.clear();
}

Status NeutralEstimator::EndCalibration(double) {
  if (mode_ != NeutralMode::kCalibrating) return Error{"EndCalibration without BeginCalibration"};
  if (calib_.size() < 3) {
    mode_ = mode_before_calib_;
    return Error{"calibration window held " + std::to_string(calib_.size()) +
                 " usable frames; at least 3 frontal, tracked frames are needed"};
  }
  auto face = MakeNeutralFace(calib_, calib_pupils_, 0.95);
  if (!face) {
    mode_ = mode_before_calib_;
    return face.error();
  }
  if (!calib_yaw_.empty()) {
    face->yaw_rad = MedianInPlace(calib_yaw_);
    face->pitch_rad = MedianInPlace(calib_pitch_);
  }
  current_ = *face;
  mode_ = NeutralMode::kGiven;
  return Status::Ok();
}

void NeutralEstimator::Observe(double t, const Landmarks68& hf, const std::optional<PupilPair>& pupils,
                               const std::optional<HeadPose>& pose, double confidence, bool still) {
  if (mode_ == NeutralMode::kGiven || mode_ == NeutralMode::kEstimated) return;
  if (confidence < o_.min_confidence) return;
  if (pose && (std::abs(ViewYaw(*pose)) > o_.max_abs_yaw_rad ||
               std::abs(ViewPitch(*pose)) > o_.max_abs_pitch_rad)) {
    return;
  }
  if (mode_ == NeutralMode::kCalibrating) {
    calib_.push_back(hf);
    if (pupils) calib_pupils_.push_back(*pupils);
    if (pose) {
      calib_yaw_.push_back(ViewYaw(*pose));
      calib_pitch_.push_back(ViewPitch(*pose));
    }
    return;
  }
  if (!has_t_) {
    has_t_ = true;
    first_t_ = t;
  }
  last_t_ = t;
  if (t < next_sample_t_) return;
  next_sample_t_ = t + interval_s_;
  samples_.push_back(hf);
  if (pupils) pupil_samples_.push_back(*pupils);
  if (pose) {
    yaw_samples_.push_back(ViewYaw(*pose));
    pitch_samples_.push_back(ViewPitch(*pose));
  }
  if (static_cast<int>(samples_.size()) >= o_.max_samples) {
    // Decimate: keep every other sample, halve the sampling rate.
    std::vector<Landmarks68> keep;
    for (size_t i = 0; i < samples_.size(); i += 2) keep.push_back(samples_[i]);
    samples_ = std::move(keep);
    std::vector<PupilPair> keep_p;
    for (size_t i = 0; i < pupil_samples_.size(); i += 2) keep_p.push_back(pupil_samples_[i]);
    pupil_samples_ = std::move(keep_p);
    for (auto* v : {&yaw_samples_, &pitch_samples_}) {
      std::vector<double> k;
      for (size_t i = 0; i < v->size(); i += 2) k.push_back((*v)[i]);
      *v = std::move(k);
    }
    interval_s_ *= 2;
  }
  // Rebuilding costs a median over all samples: every sample at first, then
  // every 5th (the neutral changes slowly by then).
  if (samples_.size() < 20 || samples_.size() % 5 == 0) {
    if (solver_) {
      RebuildLearned(still);
    } else {
      RebuildStranger();
    }
  }
}


void NeutralEstimator::RebuildLearned(bool still) {
  if (samples_.empty()) return;
  Landmarks68 shape;
  double n_eff = 1.0;
  calm_seconds_ = 0;
  // The mirror average for stills only.
  const auto predict = [&](const Landmarks68& x, double n) {
    return still ? solver_->PredictNeutral(x, n) : solver_->PredictOne(x, n);
  };
  if (samples_.size() == 1) {
    shape = predict(samples_[0], 1.0);
    n_eff = 1.0;
  } else {
    // A first neutral from the median of every sample, as from one frame;
    // then the calm samples relative to it: the calm_fraction of least
    // expression energy, and the seconds of calm face they stand for (each
    // sample's share of the observed time, weighted exp(-energy /
    // calm_energy): an expression held for long does not count as calm).
    const Landmarks68 first = predict(MedianShape(samples_), 1.0);
    const std::vector<double> energy = solver_->model().ExpressionEnergies(samples_, first);
    std::vector<size_t> order(samples_.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    const size_t keep = std::max<size_t>(
        1, static_cast<size_t>(std::lround(o_.calm_fraction * static_cast<double>(order.size()))));
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return energy[a] < energy[b]; });
    const double per_sample_s =
        std::max(0.0, last_t_ - first_t_) / static_cast<double>(samples_.size());
    std::vector<Landmarks68> calm;
    for (size_t k = 0; k < keep; ++k) {
      calm.push_back(samples_[order[k]]);
      calm_seconds_ += per_sample_s * std::exp(-energy[order[k]] / o_.calm_energy);
    }
    n_eff = 1.0 + calm_seconds_ / o_.learned_time_constant_s;
    shape = predict(MedianShape(calm), n_eff);
  }
  SetStrangerNeutral(shape);
  if (current_ && o_.neutral_uncertainty) {
    // The posterior depends on n_eff only: recomputed when it has moved.
    if (!(std::abs(n_eff - uncertainty_n_eff_) <= 0.02 * n_eff)) {
      uncertainty_ = solver_->NeutralUncertainty(n_eff);
      uncertainty_n_eff_ = n_eff;
    }
    current_->uncertainty_hf = uncertainty_;
  }
}

void NeutralEstimator::RebuildStranger() {
  if (samples_.empty() || !prior_) return;
  const double observed_s = std::max(0.0, last_t_ - first_t_);
  const double n_eff = 1.0 + observed_s / o_.expression_time_constant_s;
  const Landmarks68 median = MedianShape(samples_);
  Landmarks68 shape;
  const Landmarks68 fitted = AlignRigid(prior_->mean_hf, median);
  for (int i = 0; i < kLandmarkCount; ++i) {
    const double mx = median[i].x, my = median[i].y;
    const Point2 mu = fitted[i];
    const double sid_x = o_.identity_sd_scale * prior_->sd_identity[i].x;
    const double sid_y = o_.identity_sd_scale * prior_->sd_identity[i].y;
    const double sex = prior_->sd_expression[i].x, sey = prior_->sd_expression[i].y;
    const double gx = sid_x * sid_x / (sid_x * sid_x + sex * sex / n_eff);
    const double gy = sid_y * sid_y / (sid_y * sid_y + sey * sey / n_eff);
    shape[i] = {mu.x + gx * (mx - mu.x), mu.y + gy * (my - mu.y)};
  }
  SetStrangerNeutral(shape);
}

std::optional<NeutralFace> NeutralEstimator::StrangerFace(const Landmarks68& shape) const {
  auto face = MakeNeutralFace({shape}, pupil_samples_, o_.neutral_confidence);
  if (!face) return std::nullopt;
  // The priors are frontal; the person's samples carry their usual pose, for
  // the coordinates taken from them (rigid ones mostly).
  if (!yaw_samples_.empty()) {
    std::vector<double> y = yaw_samples_, p = pitch_samples_;
    face->yaw_rad = MedianInPlace(y);
    face->pitch_rad = MedianInPlace(p);
  }
  return *face;
}

void NeutralEstimator::SetStrangerNeutral(const Landmarks68& shape) {
  if (auto face = StrangerFace(shape)) current_ = std::move(face);
}

NeutralEstimator::CausalState NeutralEstimator::ClipEndState() const {
  CausalState s;
  s.samples = samples();
  if (mode_ != NeutralMode::kStranger || !solver_) return s;
  s.own_energies.reserve(samples_.size());
  for (const Landmarks68& x : samples_)
    s.own_energies.push_back(solver_->model().ExpressionEnergy(x, solver_->PredictOne(x, 1.0)));
  return s;
}

std::optional<NeutralFace> NeutralEstimator::CalmFramesNeutral(
    double max_own_energy, double* n_eff_out, const std::vector<double>* own_energies) const {
  if (!solver_ || samples_.empty()) return std::nullopt;
  if (own_energies && own_energies->size() != samples_.size()) own_energies = nullptr;
  std::vector<Landmarks68> calm;
  for (size_t i = 0; i < samples_.size(); ++i) {
    const Landmarks68& x = samples_[i];
    const double e = own_energies ? (*own_energies)[i]
                                  : solver_->model().ExpressionEnergy(x, solver_->PredictOne(x, 1.0));
    if (e <= max_own_energy) calm.push_back(x);
  }
  if (calm.empty()) return std::nullopt;
  const double per_sample_s =
      std::max(0.0, last_t_ - first_t_) / static_cast<double>(samples_.size());
  const double n_eff =
      1.0 + per_sample_s * static_cast<double>(calm.size()) / o_.learned_time_constant_s;
  auto face = StrangerFace(solver_->PredictOne(MedianShape(calm), n_eff));
  if (face && o_.neutral_uncertainty) face->uncertainty_hf = solver_->NeutralUncertainty(n_eff);
  if (n_eff_out) *n_eff_out = n_eff;
  return face;
}

std::optional<NeutralFace> NeutralEstimator::ClipPosteriorNeutral(ClipNeutralPosterior* detail) const {
  if (!solver_ || samples_.empty()) return std::nullopt;
  ClipNeutralOptions co;
  co.looks = 1.0 + std::max(0.0, last_t_ - first_t_) / o_.learned_time_constant_s;
  co.student_nu = o_.clip_student_nu;
  ClipNeutralPosterior post = solver_->ClipPosterior(samples_, co);
  auto face = StrangerFace(post.neutral_hf);
  if (face && o_.neutral_uncertainty) face->uncertainty_hf = post.uncertainty;
  if (detail) *detail = std::move(post);
  return face;
}

}  // namespace padface::tracking
