// PEP measurement from landmarks (see pep_measure.h for the method).
#include "padface/tracking/pep_measure.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "median.h"
#include "pep_measure_stages.h"

namespace padface::tracking {
namespace {

struct FdpDef {
  std::string_view code;
  std::array<int, 6> idx;
  int n;
};

// Reference section 2 (0-based iBUG indices).
const std::array<FdpDef, 41>& FdpDefs() {
  static const std::array<FdpDef, 41> kDefs = {{
      {"2.1", {8}, 1},          {"2.2", {62}, 1},         {"2.3", {66}, 1},
      {"2.4", {64}, 1},         {"2.5", {60}, 1},         {"2.6", {63}, 1},
      {"2.7", {61}, 1},         {"2.8", {65}, 1},         {"2.9", {67}, 1},
      {"3.1", {43, 44}, 2},     {"3.2", {37, 38}, 2},     {"3.3", {46, 47}, 2},
      {"3.4", {40, 41}, 2},     {"3.5", {42, 43, 44, 45, 46, 47}, 6},
      {"3.6", {36, 37, 38, 39, 40, 41}, 6},
      {"3.7", {45}, 1},         {"3.8", {39}, 1},         {"3.11", {42}, 1},
      {"3.12", {36}, 1},        {"4.1", {22}, 1},         {"4.2", {21}, 1},
      {"4.3", {24}, 1},         {"4.4", {19}, 1},         {"4.5", {26}, 1},
      {"4.6", {17}, 1},         {"8.1", {51}, 1},         {"8.2", {57}, 1},
      {"8.3", {54}, 1},         {"8.4", {48}, 1},         {"8.5", {53}, 1},
      {"8.6", {49}, 1},         {"8.7", {55, 56}, 2},     {"8.8", {58, 59}, 2},
      {"8.9", {50}, 1},         {"8.10", {52}, 1},        {"9.1", {35}, 1},
      {"9.2", {31}, 1},         {"9.3", {30}, 1},         {"9.4", {32}, 1},
      {"9.5", {34}, 1},         {"9.15", {33}, 1},
  }};
  return kDefs;
}

const FdpDef* FindFdp(std::string_view code) {
  for (const FdpDef& d : FdpDefs()) {
    if (d.code == code) return &d;
  }
  return nullptr;
}

Point2 MeanOf(const Landmarks68& l, const FdpDef& d) {
  Point2 p;
  for (int i = 0; i < d.n; ++i) {
    p.x += l[d.idx[i]].x;
    p.y += l[d.idx[i]].y;
  }
  p.x /= d.n;
  p.y /= d.n;
  return p;
}

Point2 Mid(Point2 a, Point2 b) { return {(a.x + b.x) / 2, (a.y + b.y) / 2}; }

// One low-level FAP observable in 2D: its FDP and the in-plane direction.
struct ObservedFap {
  int fap;
  const FdpDef* fdp;
  int axis;      // 0: x, 1: y (head frame)
  double sign;   // +1 / -1 along that axis for a positive FAP
  double noise;  // relative landmark noise (1 = a typical inner-face point)
};

// The translation FAPs of groups 2 (jaw, inner lip), 3 (eyelids), 4 (brows)
// and 8 (outer lip) that move in the image plane at an FDP with a dlib
// counterpart; direction and FDP come from the FAP table of padface_core.
const std::vector<ObservedFap>& ObservedFaps() {
  static const std::vector<ObservedFap> kObs = [] {
    std::vector<ObservedFap> v;
    for (int n = 1; n <= kFapCount; ++n) {
      const FapInfo& f = FapTable(n);
      if (f.motion != FapMotion::kTranslation) continue;
      if (f.group != 2 && f.group != 3 && f.group != 4 && f.group != 8) continue;
      if (f.direction[2] != 0 || (f.direction[0] != 0) == (f.direction[1] != 0)) continue;
      const FdpDef* d = FindFdp(f.fdp);
      if (!d) continue;
      const int axis = f.direction[0] != 0 ? 0 : 1;
      // The jaw contour (chin) is the least precise point of the model.
      const double noise = f.fdp == "2.1" ? 2.0 : 1.0;
      v.push_back({n, d, axis, static_cast<double>(f.direction[axis]), noise});
    }
    return v;
  }();
  return kObs;
}

// PEPs solved by least squares over the observed FAPs (all but gaze and 3.3).
bool SolvedByTemplates(PepId id) {
  switch (id) {
    case PepId::k2_2L: case PepId::k2_2R: case PepId::k2_3L: case PepId::k2_3R:
    case PepId::k3_3:
      return false;
    default:
      return true;
  }
}

// Template matrix entry: the FAP `fap` produced by PEP = 1.
double TemplateCoefficient(const PepFapTemplate& t, int fap) {
  if (fap == t.key_fap) return t.fmax;
  for (const FapAlpha& a : t.alphas) {
    if (a.fap == fap) return a.alpha * t.fmax;
  }
  return 0.0;
}

double Clamp(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }

// Mean height of the lower nose (31-35) below the eye line, head frame.
double NoseBaseDepth(const Landmarks68& hf) {
  double y = 0;
  for (int i = 31; i <= 35; ++i) y += hf[i].y;
  return -y / 5.0;
}

enum class Side { kLeft, kRight, kCentre };
Side SideOf(PepId id) {
  const std::string_view c = Info(id).code;
  if (c.back() == 'L') return Side::kLeft;
  if (c.back() == 'R') return Side::kRight;
  return Side::kCentre;
}

// Gaze of one eye: eyeball yaw (+ to the subject's left) and pitch (+ down),
// radians, from the pupil's offset from the corner midpoint.
struct EyeGaze {
  double yaw = 0, pitch = 0;
};
Point2 PupilOffset(const Landmarks68& hf, Point2 pupil, bool left, double* eye_width) {
  const Point2 a = hf[left ? 42 : 36];
  const Point2 b = hf[left ? 45 : 39];
  *eye_width = std::hypot(b.x - a.x, b.y - a.y);
  const Point2 m = Mid(a, b);
  return {pupil.x - m.x, pupil.y - m.y};
}

double LidOpening(const Landmarks68& hf, bool left) {
  const Point2 up = left ? Mid(hf[43], hf[44]) : Mid(hf[37], hf[38]);
  const Point2 lo = left ? Mid(hf[46], hf[47]) : Mid(hf[40], hf[41]);
  return up.y - lo.y;
}

using internal::Median;
using internal::MedianShape;

}  // namespace

HeadFrameTransform HeadFrameOf(const Landmarks68& l) {
  const Point2 r = Mid(l[36], l[39]);
  const Point2 lf = Mid(l[42], l[45]);
  const double dx = lf.x - r.x, dy = lf.y - r.y;
  const double d = std::hypot(dx, dy);
  PADFACE_CHECK(std::isfinite(d) && d > 1e-9, "eye centres coincide: degenerate landmarks");
  HeadFrameTransform t;
  t.origin_px = Mid(r, lf);
  t.roll_rad = std::atan2(dy, dx);
  t.scale_px = d;
  return t;
}

Point2 ToHeadFrame(const HeadFrameTransform& t, Point2 p) {
  const double c = std::cos(t.roll_rad), s = std::sin(t.roll_rad);
  const double dx = p.x - t.origin_px.x, dy = p.y - t.origin_px.y;
  // Rotate by -roll (image frame), then flip y to point up.
  const double u = c * dx + s * dy;
  const double v = -s * dx + c * dy;
  return {u / t.scale_px, -v / t.scale_px};
}

Point2 FromHeadFrame(const HeadFrameTransform& t, Point2 p) {
  const double c = std::cos(t.roll_rad), s = std::sin(t.roll_rad);
  const double u = p.x * t.scale_px, v = -p.y * t.scale_px;
  return {t.origin_px.x + c * u - s * v, t.origin_px.y + s * u + c * v};
}

Landmarks68 ToHeadFrame(const HeadFrameTransform& t, const Landmarks68& l) {
  Landmarks68 out;
  for (int i = 0; i < kLandmarkCount; ++i) out[i] = ToHeadFrame(t, l[i]);
  return out;
}

std::optional<Point2> FdpPoint(const Landmarks68& landmarks, std::string_view code) {
  const FdpDef* d = FindFdp(code);
  if (!d) return std::nullopt;
  return MeanOf(landmarks, *d);
}

const std::vector<std::string_view>& FdpCodes() {
  static const std::vector<std::string_view> kCodes = [] {
    std::vector<std::string_view> v;
    for (const FdpDef& d : FdpDefs()) v.push_back(d.code);
    return v;
  }();
  return kCodes;
}

const std::vector<int>& ObservedFapNumbers() {
  static const std::vector<int> kNumbers = [] {
    std::vector<int> v;
    for (const ObservedFap& f : ObservedFaps()) v.push_back(f.fap);
    std::sort(v.begin(), v.end());
    return v;
  }();
  return kNumbers;
}

Expected<Fapu> FapuOfNeutral(const Landmarks68& hf, const std::optional<PupilPair>& pupils) {
  const double irisd0 = 0.5 * (LidOpening(hf, true) + LidOpening(hf, false));
  const Point2 rc = Mid(hf[36], hf[39]), lc = Mid(hf[42], hf[45]);
  double es0 = std::hypot(lc.x - rc.x, lc.y - rc.y);
  double eye_y = 0.5 * (rc.y + lc.y);
  if (pupils) {
    es0 = std::hypot(pupils->left.x - pupils->right.x, pupils->left.y - pupils->right.y);
    eye_y = 0.5 * (pupils->left.y + pupils->right.y);
  }
  const double ens0 = eye_y - hf[33].y;
  const double mns0 = hf[33].y - hf[62].y;
  const double mw0 = hf[54].x - hf[48].x;
  auto fapu = Fapu::FromReferenceDistances(irisd0, es0, ens0, mns0, mw0);
  if (!fapu) {
    return Error{"neutral face is degenerate (IRISD0 " + std::to_string(irisd0) + ", ES0 " +
                 std::to_string(es0) + ", ENS0 " + std::to_string(ens0) + ", MNS0 " +
                 std::to_string(mns0) + ", MW0 " + std::to_string(mw0) +
                 " in eye distances; eyes closed or landmarks wrong?): " + fapu.error().message};
  }
  return fapu;
}

Expected<NeutralFace> MakeNeutralFace(const std::vector<Landmarks68>& shapes,
                                      const std::vector<PupilPair>& pupils, double confidence) {
  if (shapes.empty()) return Error{"no neutral face shapes given"};
  NeutralFace n;
  n.landmarks_hf = MedianShape(shapes);
  std::vector<PupilPair> good;
  for (const PupilPair& p : pupils) {
    if (p.left_confidence > 0.2 && p.right_confidence > 0.2) good.push_back(p);
  }
  if (!good.empty()) {
    std::vector<double> a(good.size()), b(good.size()), c(good.size()), d(good.size()),
        cr(good.size()), cl(good.size());
    for (size_t k = 0; k < good.size(); ++k) {
      a[k] = good[k].right.x; b[k] = good[k].right.y;
      c[k] = good[k].left.x; d[k] = good[k].left.y;
      cr[k] = good[k].right_confidence; cl[k] = good[k].left_confidence;
    }
    n.pupils_hf = PupilPair{{Median(a), Median(b)}, {Median(c), Median(d)}, Median(cr), Median(cl)};
  }
  auto fapu = FapuOfNeutral(n.landmarks_hf, n.pupils_hf);
  if (!fapu) return fapu.error();
  n.fapu = *fapu;
  n.confidence = Clamp(confidence, 0.0, 1.0);
  return n;
}

Expected<NeutralFace> NeutralFaceFromPixels(const Landmarks68& landmarks_px,
                                            const std::optional<PupilPair>& pupils_px) {
  const HeadFrameTransform t = HeadFrameOf(landmarks_px);
  std::vector<PupilPair> pupils;
  if (pupils_px) {
    PupilPair p = *pupils_px;
    p.right = ToHeadFrame(t, p.right);
    p.left = ToHeadFrame(t, p.left);
    pupils.push_back(p);
  }
  return MakeNeutralFace({ToHeadFrame(t, landmarks_px)}, pupils, 1.0);
}

namespace internal {

std::optional<Landmarks68> PoseCorrectedLandmarks(const Landmarks68& c, const NeutralFace& neutral,
                                                  const HeadPose& pose) {
  const Landmarks68& n = neutral.landmarks_hf;
  const double yaw = ViewYaw(pose) - neutral.yaw_rad;
  const double pitch = ViewPitch(pose) - neutral.pitch_rad;
  const double cy = std::cos(yaw), sy = std::sin(yaw), cp = std::cos(pitch), sp = std::sin(pitch);
  // R = Ry(yaw) Rx(pitch), first two rows (orthographic projection).
  const double r00 = cy, r01 = sy * sp, r02 = sy * cp;
  const double r10 = 0, r11 = cp, r12 = -sp;
  const auto& tpl = HeadTemplateMm();
  const double mm = 60.0;  // template eye-centre distance = 1 head-frame unit
  // Camera distance in head-frame units (perspective); orthographic when
  // unknown.
  const double dist = pose.translation_mm[2] > 0 ? pose.translation_mm[2] / mm : 1e9;
  // Neutral point (seen frontally, in perspective) -> posed view, image-
  // like coordinates (y down) for HeadFrameOf.
  const auto project = [&](double x, double y, double z) {
    const double f0 = dist / (dist - z);  // the neutral's own perspective
    x /= f0;
    y /= f0;
    const double X = r00 * x + r01 * y + r02 * z;
    const double Y = r10 * x + r11 * y + r12 * z;
    const double Z = -sy * x + cy * sp * y + cy * cp * z;
    const double f = dist / (dist - Z);
    return Point2{X * f, -Y * f};
  };
  Landmarks68 posed_img;
  for (int i = 0; i < kLandmarkCount; ++i) {
    posed_img[i] = project(n[i].x, n[i].y, tpl[i][2] / mm);
  }
  const HeadFrameTransform tp = HeadFrameOf(posed_img);
  Landmarks68 out = c;
  for (int i = 0; i < kLandmarkCount; ++i) {
    const double z = tpl[i][2] / mm, e = 1e-3;
    const Point2 p0 = ToHeadFrame(tp, posed_img[i]);
    const Point2 px = ToHeadFrame(tp, project(n[i].x + e, n[i].y, z));
    const Point2 py = ToHeadFrame(tp, project(n[i].x, n[i].y + e, z));
    const double a = (px.x - p0.x) / e, b = (py.x - p0.x) / e;
    const double cc = (px.y - p0.y) / e, d = (py.y - p0.y) / e;
    const double det = a * d - b * cc;
    if (!(std::abs(det) > 1e-6)) return std::nullopt;
    const double dx = c[i].x - p0.x, dy = c[i].y - p0.y;
    out[i] = {n[i].x + (d * dx - b * dy) / det, n[i].y + (-cc * dx + a * dy) / det};
  }
  return out;
}

double ForeshorteningScale(const Landmarks68& c, const Landmarks68& neutral_hf) {
  const double cur = NoseBaseDepth(c), ref = NoseBaseDepth(neutral_hf);
  return cur > 1e-6 && ref > 1e-6 ? Clamp(ref / cur, 0.6, 1.6) : 1.0;
}

double CapInnerLipGap(const LipsApart& lips, const NeutralFace& neutral, Landmarks68* c) {
  const double w = std::isfinite(lips.closed_confidence) ? Clamp(lips.closed_confidence, 0, 1) : 0;
  const double apart = std::isfinite(lips.apart_hf) ? std::max(0.0, lips.apart_hf) : 0;
  if (w <= 0) return 0;
  const Landmarks68& n = neutral.landmarks_hf;
  double raised_centre = 0;
  constexpr std::array<std::array<int, 2>, 3> kPairs = {{{62, 66}, {61, 67}, {63, 65}}};
  for (const auto& [up, lo] : kPairs) {
    const double gap = (*c)[up].y - (*c)[lo].y;  // y up: upper minus lower
    const double cap = std::max(0.0, n[up].y - n[lo].y) + apart;
    const double raise = w * std::max(0.0, gap - cap);
    (*c)[lo].y += raise;
    if (lo == 66) raised_centre = raise;
  }
  return raised_centre;
}

void ObserveFaps(const Landmarks68& c, const NeutralFace& neutral, Faps* observed) {
  for (const ObservedFap& f : ObservedFaps()) {
    const Point2 pc = MeanOf(c, *f.fdp), pn = MeanOf(neutral.landmarks_hf, *f.fdp);
    const double d = f.axis == 0 ? pc.x - pn.x : pc.y - pn.y;
    (*observed)[f.fap] = f.sign * d / neutral.fapu.Unit(FapTable(f.fap).unit);
  }
}

void SolveTemplatePeps(const Faps& observed, const Fapu& u, const PepFapTemplates& templates,
                       double ridge, Peps* raw) {
  const auto& obs = ObservedFaps();
  std::vector<PepId> solved;
  for (int i = 0; i < kPepCount; ++i) {
    if (SolvedByTemplates(PepAt(i))) solved.push_back(PepAt(i));
  }
  Eigen::MatrixXd A(obs.size(), solved.size());
  Eigen::VectorXd b(obs.size());
  for (size_t r = 0; r < obs.size(); ++r) {
    const double unit = u.Unit(FapTable(obs[r].fap).unit);
    const double w = unit / obs[r].noise;
    b(r) = observed[obs[r].fap] * w;
    for (size_t k = 0; k < solved.size(); ++k) {
      A(r, k) = TemplateCoefficient(templates.by_pep[Index(solved[k])], obs[r].fap) * w;
    }
  }
  Eigen::MatrixXd N = A.transpose() * A;
  const double lambda = ridge * std::max(N.trace() / N.rows(), 1e-12);
  N.diagonal().array() += lambda;
  const Eigen::VectorXd p = N.ldlt().solve(A.transpose() * b);
  for (size_t k = 0; k < solved.size(); ++k) (*raw)[solved[k]] = p(k);
}

std::array<double, 2> MeasureGaze(const PupilPair& pp, const HeadFrameTransform& t, double vscale,
                                  const Landmarks68& c_view, const Landmarks68& c,
                                  const NeutralFace& neutral, const PepFapTemplates& templates,
                                  const PepMeasureOptions& o, Faps* observed, Peps* raw) {
  const Landmarks68& n = neutral.landmarks_hf;
  const Fapu& u = neutral.fapu;
  std::array<double, 2> gaze_conf = {0, 0};  // right, left
  for (int side = 0; side < 2; ++side) {
    const bool left = side == 1;
    Point2 pupil = ToHeadFrame(t, left ? pp.left : pp.right);
    pupil.y *= vscale;
    double w_cur = 0, w_neu = 0;
    const Point2 off = PupilOffset(c_view, pupil, left, &w_cur);
    Point2 off_n{0, 0};
    double neutral_factor = 0.7;  // neutral pupil position assumed centred
    if (neutral.pupils_hf) {
      off_n = PupilOffset(n, left ? neutral.pupils_hf->left : neutral.pupils_hf->right, left,
                          &w_neu);
      neutral_factor = 1.0;
    }
    const double radius = o.eyeball_radius_eye_widths * w_cur;
    if (radius <= 1e-9) continue;
    const double yaw = std::asin(Clamp((off.x - off_n.x) / radius, -1, 1));
    const double pitch = std::asin(Clamp(-(off.y - off_n.y) / radius, -1, 1));
    const int fap_yaw = left ? 23 : 24, fap_pitch = left ? 25 : 26;
    (*observed)[fap_yaw] = yaw / u.au;
    (*observed)[fap_pitch] = pitch / u.au;
    const PepId gy = left ? PepId::k2_2L : PepId::k2_2R;
    const PepId gp = left ? PepId::k2_3L : PepId::k2_3R;
    (*raw)[gy] = (*observed)[fap_yaw] / templates.by_pep[Index(gy)].fmax;
    (*raw)[gp] = (*observed)[fap_pitch] / templates.by_pep[Index(gp)].fmax;
    // A closing eye hides the pupil.
    const double open = LidOpening(n, left) > 1e-9
                            ? Clamp(LidOpening(c, left) / LidOpening(n, left), 0, 1)
                            : 0.0;
    const double pc = left ? pp.left_confidence : pp.right_confidence;
    gaze_conf[side] = Clamp(pc, 0, 1) * open * open * neutral_factor;
  }
  return gaze_conf;
}

void MeasurePout(const Landmarks68& c, const NeutralFace& neutral,
                 const PepFapTemplates& templates, const PepMeasureOptions& o, Faps* observed,
                 Peps* raw) {
  const auto vermilion = [](const Landmarks68& l) {
    return (l[51].y - l[62].y) + (l[66].y - l[57].y);
  };
  const PepFapTemplate& tp = templates.by_pep[Index(PepId::k3_3)];
  const double alpha17 = TemplateCoefficient(tp, 17) / tp.fmax;
  const double dv_mns = (vermilion(c) - vermilion(neutral.landmarks_hf)) / neutral.fapu.mns;
  const double f16 = dv_mns / (o.pout_vermilion_gain * (1.0 + alpha17));
  (*observed)[16] = f16;
  (*observed)[17] = alpha17 * f16;
  (*raw)[PepId::k3_3] = f16 / tp.fmax;
}

PepObservation ObservationOf(Peps* raw, const std::array<double, 2>& gaze_conf,
                             const PepMeasureExtras& extras, const NeutralFace& neutral,
                             const PepFapTemplates& templates, const PepMeasureOptions& o) {
  double pose_all = 1.0, yaw_n = 0.0;
  if (extras.pose) {
    const double y = ViewYaw(*extras.pose) / o.max_yaw_rad;
    const double pt = ViewPitch(*extras.pose) / o.max_pitch_rad;
    pose_all = std::max(0.0, 1 - y * y) * std::max(0.0, 1 - pt * pt);
    yaw_n = y;
  }
  // The pairs' correlation only where it is used (0 otherwise).
  // The full covariance (neutral_noise_full_covariance) supersedes the pairs.
  const bool full = o.neutral_noise_full_covariance && o.neutral_noise_reference_sd > 0;
  const bool pairs = o.neutral_noise_pair_correlation && !full;
  Peps pair_corr{};
  if (pairs && neutral.pep_sd && neutral.pep_pair_correlation) pair_corr = *neutral.pep_pair_correlation;
  // Made only where the option asks for it (every frame and hypothesis
  // passes here).
  std::shared_ptr<PepNoiseCorrelation> correlation =
      full ? std::make_shared<PepNoiseCorrelation>() : nullptr;
  bool have_correlation = false;
  if (full && neutral.pep_sd && neutral.pep_correlation) {
    correlation->correlation = *neutral.pep_correlation;
    have_correlation = true;
  }
  const bool compute_correlation = full && !have_correlation && !neutral.uncertainty_hf.empty();
  const Peps neutral_sd =
      o.neutral_noise_reference_sd <= 0 ? Peps{}
      : (neutral.pep_sd && !compute_correlation)
          ? *neutral.pep_sd
          : NeutralPepSd(neutral, neutral.uncertainty_hf, templates, o,
                         pairs ? &pair_corr : nullptr,
                         compute_correlation ? &correlation->correlation : nullptr);
  have_correlation = have_correlation || compute_correlation;
  // The neutral's own uncertainty, carried per PEP below, replaces its
  // blanket confidence.
  const bool carried = o.carried_uncertainty_replaces_confidence &&
                       o.neutral_noise_reference_sd > 0 &&
                       (neutral.pep_sd.has_value() || !neutral.uncertainty_hf.empty());
  const double base = Clamp(extras.landmark_confidence, 0, 1) *
                      (carried ? 1.0 : Clamp(neutral.confidence, 0, 1));
  PepObservation observation;
  for (int i = 0; i < kPepCount; ++i) {
    const PepId id = PepAt(i);
    double obsv = 1.0;
    switch (id) {
      case PepId::k2_2L: obsv = o.gaze_observability * gaze_conf[1]; break;
      case PepId::k2_2R: obsv = o.gaze_observability * gaze_conf[0]; break;
      case PepId::k2_3L: obsv = 0.75 * o.gaze_observability * gaze_conf[1]; break;
      case PepId::k2_3R: obsv = 0.75 * o.gaze_observability * gaze_conf[0]; break;
      case PepId::k3_3: obsv = o.pout_observability; break;
      case PepId::k4_2: obsv = o.jaw_shift_observability; break;
      default: break;
    }
    // The side turned away from the camera (yaw > 0 turns the left side
    // away) is seen at a grazing angle.
    double side = 1.0;
    if (SideOf(id) == Side::kLeft) side = Clamp(1 - std::max(0.0, yaw_n), 0, 1);
    if (SideOf(id) == Side::kRight) side = Clamp(1 - std::max(0.0, -yaw_n), 0, 1);
    const double value = (*raw)[id];
    double conf = base * obsv * pose_all * side;
    if (!std::isfinite(value)) {
      (*raw)[id] = 0;
      conf = 0;
    }
    if (std::abs(value) > 1.5) conf *= 0.5;
    const double sdn = neutral_sd[id];
    if (o.neutral_noise_reference_sd > 0 && sdn > 0 && std::isfinite(sdn)) {
      // The PEP's own model spread when known (the inverse-variance weight of
      // model residual + neutral uncertainty), else the single reference.
      const double r = o.neutral_noise_reference_per_pep ? (*o.neutral_noise_reference_per_pep)[id]
                                                         : o.neutral_noise_reference_sd;
      const double r2 = r * r;
      const double rho = std::isfinite(pair_corr[id]) ? Clamp(pair_corr[id], -1, 1) : 0.0;
      conf *= r2 / (r2 + (1.0 + rho) * sdn * sdn);
      if (have_correlation) correlation->share[id] = sdn * sdn / (r2 + sdn * sdn);
    }
    observation.value[id] = Clamp((*raw)[id], -1, 1);
    observation.confidence[id] = Clamp(conf, 0, 1);
  }
  if (have_correlation) observation.correlated_noise = std::move(correlation);
  return observation;
}

}  // namespace internal

PepMeasurement MeasurePeps(const Landmarks68& landmarks_px, const NeutralFace& neutral,
                           const PepFapTemplates& templates, const PepMeasureExtras& extras,
                           const PepMeasureOptions& o) {
  using namespace internal;
  PepMeasurement m;
  const HeadFrameTransform t = HeadFrameOf(landmarks_px);
  Landmarks68 c = ToHeadFrame(t, landmarks_px);
  Landmarks68 c_view = c;  // not pose-corrected: the frame of the pupils

  // 1. Pose correction (or foreshortening without a pose).
  double vscale = 1.0;
  if (o.correct_pose && extras.pose) {
    if (auto corrected = PoseCorrectedLandmarks(c, neutral, *extras.pose)) {
      c = *corrected;
      m.pose_corrected = true;
    }
  } else if (o.correct_foreshortening) {
    vscale = ForeshorteningScale(c, neutral.landmarks_hf);
  }
  for (Point2& p : c) p.y *= vscale;
  for (Point2& p : c_view) p.y *= vscale;
  m.vertical_scale = vscale;
  // 1c. The inner-lip gap capped where the image says the mouth is closed.
  if (o.lips_from_image && extras.lips_apart) {
    m.inner_lip_raised = CapInnerLipGap(*extras.lips_apart, neutral, &c);
  }
  m.landmarks_hf = c;

  // 2. Observed FAPs; 3. the template-solved PEPs from them.
  ObserveFaps(c, neutral, &m.observed_faps);
  SolveTemplatePeps(m.observed_faps, neutral.fapu, templates, o.ridge, &m.raw);
  // 4. Gaze from pupils.
  std::array<double, 2> gaze_conf = {0, 0};  // right, left
  if (extras.pupils_px)
    gaze_conf = MeasureGaze(*extras.pupils_px, t, vscale, c_view, c, neutral, templates, o,
                            &m.observed_faps, &m.raw);
  // 5. Lip pout proxy from the visible lip height.
  MeasurePout(c, neutral, templates, o, &m.observed_faps, &m.raw);
  // 6. Values and confidences.
  m.observation = ObservationOf(&m.raw, gaze_conf, extras, neutral, templates, o);
  return m;
}

Peps ModelResidualSd(const PadPepModel& model) {
  Peps sd{};
  for (int i = 0; i < kPepCount; ++i) sd[PepAt(i)] = model.by_pep[i].residual_sd;
  return sd;
}

PepMeasureOptions WithModelResidualReference(PepMeasureOptions o, const PadPepModel& model,
                                             bool per_pep) {
  if (per_pep) {
    o.neutral_noise_reference_per_pep = ModelResidualSd(model);
  } else {
    o.neutral_noise_reference_per_pep.reset();
  }
  return o;
}

Peps NeutralPepSd(const NeutralFace& neutral, const std::vector<ShapeComponent>& uncertainty_hf,
                  const PepFapTemplates& templates, const PepMeasureOptions& options,
                  Peps* pair_correlation,
                  std::array<double, kPepCount * kPepCount>* correlation) {
  Peps var{};
  Peps cov{};  // with the mirror partner
  std::array<double, kPepCount * kPepCount> full{};  // every pair's covariance
  if (pair_correlation) *pair_correlation = Peps{};
  if (correlation) {
    correlation->fill(0.0);
    for (int k = 0; k < kPepCount; ++k) (*correlation)[k * kPepCount + k] = 1.0;
  }
  if (uncertainty_hf.empty()) return var;
  // The neutral face as a frontal image (any similarity frame will do).
  const HeadFrameTransform t{{500.0, 500.0}, 0.0, 100.0};
  Landmarks68 px;
  for (int i = 0; i < kLandmarkCount; ++i) px[i] = FromHeadFrame(t, neutral.landmarks_hf[i]);
  PepMeasureOptions o = options;
  o.neutral_noise_reference_sd = 0;
  // The neutral without its uncertainty (copied once: its components are
  // 40 x 136 numbers, and each shifted face is a copy of this).
  NeutralFace base = neutral;
  base.pep_sd = Peps{};
  base.uncertainty_hf = {};
  base.yaw_rad = base.pitch_rad = 0;
  const auto shifted = [&](const ShapeComponent& c, double sign) -> std::optional<NeutralFace> {
    NeutralFace n = base;
    const double s = sign * std::sqrt(c.variance);
    for (int i = 0; i < kLandmarkCount; ++i) {
      n.landmarks_hf[i].x += s * c.direction[2 * i];
      n.landmarks_hf[i].y += s * c.direction[2 * i + 1];
    }
    auto fapu = FapuOfNeutral(n.landmarks_hf, n.pupils_hf);
    if (!fapu) return std::nullopt;
    n.fapu = *fapu;
    return n;
  };
  for (const ShapeComponent& c : uncertainty_hf) {
    if (static_cast<int>(c.direction.size()) != 2 * kLandmarkCount || !(c.variance > 0)) continue;
    const auto plus = shifted(c, 1.0), minus = shifted(c, -1.0);
    if (!plus || !minus) continue;
    const Peps a = MeasurePeps(px, *plus, templates, {}, o).raw;
    const Peps b = MeasurePeps(px, *minus, templates, {}, o).raw;
    if (correlation) {
      std::array<double, kPepCount> g{};
      for (int k = 0; k < kPepCount; ++k) {
        const double d = 0.5 * (a[PepAt(k)] - b[PepAt(k)]);
        g[k] = std::isfinite(d) ? d : 0.0;
      }
      for (int i = 0; i < kPepCount; ++i)
        for (int j = 0; j < kPepCount; ++j) full[i * kPepCount + j] += g[i] * g[j];
    }
    for (int k = 0; k < kPepCount; ++k) {
      const PepId id = PepAt(k);
      const double d = 0.5 * (a[id] - b[id]);
      if (std::isfinite(d)) var[id] += d * d;
      const PepId q = Info(id).mirror;  // itself when central
      if (pair_correlation != nullptr && q != id) {
        const double dq = 0.5 * (a[q] - b[q]);
        if (std::isfinite(d) && std::isfinite(dq)) cov[id] += d * dq;
      }
    }
  }
  if (pair_correlation) {
    for (int k = 0; k < kPepCount; ++k) {
      const PepId id = PepAt(k), q = Info(id).mirror;
      const double den = std::sqrt(var[id]) * (q != id ? std::sqrt(var[q]) : 0.0);
      (*pair_correlation)[id] = den > 0 ? Clamp(cov[id] / den, -1, 1) : 0.0;
    }
  }
  if (correlation) {
    for (int i = 0; i < kPepCount; ++i) {
      for (int j = 0; j < kPepCount; ++j) {
        if (i == j) continue;
        const double den = std::sqrt(full[i * kPepCount + i] * full[j * kPepCount + j]);
        (*correlation)[i * kPepCount + j] = den > 0 ? Clamp(full[i * kPepCount + j] / den, -1, 1) : 0.0;
      }
    }
  }
  for (int k = 0; k < kPepCount; ++k) {
    const PepId id = PepAt(k);
    var[id] = std::sqrt(var[id]);
  }
  return var;
}

Landmarks68 DisplaceLandmarks(const Landmarks68& neutral_px, const NeutralFace& neutral,
                              const Faps& faps) {
  const HeadFrameTransform t = HeadFrameOf(neutral_px);
  Landmarks68 hf = ToHeadFrame(t, neutral_px);
  std::array<Point2, kLandmarkCount> d{};
  for (const ObservedFap& f : ObservedFaps()) {
    const double v = faps[f.fap] * neutral.fapu.Unit(FapTable(f.fap).unit) * f.sign;
    for (int i = 0; i < f.fdp->n; ++i) {
      (f.axis == 0 ? d[f.fdp->idx[i]].x : d[f.fdp->idx[i]].y) += v;
    }
  }
  const auto avg = [&](int a, int b) {
    return Point2{(d[a].x + d[b].x) / 2, (d[a].y + d[b].y) / 2};
  };
  d[18] = avg(17, 19);
  d[20] = avg(19, 21);
  d[23] = avg(22, 24);
  d[25] = avg(24, 26);
  d[50] = avg(49, 51);
  d[52] = avg(51, 53);
  const double fall[] = {0.25, 0.5, 0.8};
  for (int k = 0; k < 3; ++k) {
    d[5 + k] = {d[8].x * fall[k], d[8].y * fall[k]};
    d[11 - k] = {d[8].x * fall[k], d[8].y * fall[k]};
  }
  Landmarks68 out;
  for (int i = 0; i < kLandmarkCount; ++i) {
    out[i] = FromHeadFrame(t, Point2{hf[i].x + d[i].x, hf[i].y + d[i].y});
  }
  return out;
}

}  // namespace padface::tracking
