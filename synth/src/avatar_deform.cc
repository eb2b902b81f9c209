// Avatar::Deform: the per-frame FAP deformation (weights come precomputed).
#include <cmath>
#include <limits>
#include <vector>

#include "padface/synth/avatar.h"

namespace padface::synth {

namespace {

using Eigen::AngleAxisf;
using Eigen::Vector3f;

Vector3f Dir(const FapInfo& f) {
  return Vector3f(static_cast<float>(f.direction[0]), static_cast<float>(f.direction[1]),
                  static_cast<float>(f.direction[2]));
}

double Val(const Faps& faps, int n) {
  const double v = faps[n];
  return std::isfinite(v) ? v : 0.0;
}

// Handled outside the skin field.
bool SpecialFap(int n) {
  return n <= 2 || n == 3 || n == 14 || n == 15 || (n >= 19 && n <= 30) ||
         (n >= 43 && n <= 50) || n >= 65;
}

// Resolves interpenetration of a pair of contours (upper above lower). For
// column c the upper vertex is at yu (neutral yu0), the lower at yl (yl0).
// Returns the corrections (du, dl) to add: the lip (or lid) that pushes
// stays, the other yields; when both push, the overlap is split in
// proportion to the pushes.
void Contact(float yu, float yu0, float yl, float yl0, float* du, float* dl) {
  *du = 0.f;
  *dl = 0.f;
  const float overlap = yl - yu;
  if (overlap <= 0.f) return;
  const float pu = std::max(0.f, yu0 - yu);  // upper pushed down
  const float pl = std::max(0.f, yl - yl0);  // lower pushed up
  const float sum = pu + pl;
  if (sum <= 1e-12f) {
    *du = 0.5f * overlap;
    *dl = -0.5f * overlap;
    return;
  }
  *du = overlap * pl / sum;
  *dl = -overlap * pu / sum;
}

// The mouth cavity's transform (head frame, before the head rotation) for
// the lips at `p`: identity while the parted lips lie within its silhouette
// seen from the front (the ellipse of half-axes axes.x, axes.y about
// centre), else the narrowest ellipse (least sx^2 sy: its sides, not its
// top and bottom, are what come near the skin) that takes them in with
// kCavityMargin to spare (the silhouette of a rim 33 mm behind the lips
// shrinks a few percent in the perspective of the 16 degree camera): raised
// to the middle of the parted lips' height when that is above the rest
// centre, scaled in y to their height at least, and in x as far as they then
// need; its depth scaled by 1 / (sx sy) about its centre, which is never
// moved in z, so that the widened front stays behind the teeth and lips.
// A pair of the inner lip contour counts once its lips are kCavityOpenFrom
// apart, a corner of the mouth (the end of the contour) with its end pair.
// Without it a wide smile (the corners stretched out and up, F6 / F7 / F12 /
// F13 / F53 / F54 / F59 / F60) parted the lips outside the rigid cavity,
// where there is nothing behind them: the background showed at the mouth's
// corners; a uniform widening about the rest centre took them in but pushed
// the cavity's lower sides out through the jaw's skin, and a widening
// without the depth scaled by 1 / (sx sy) brought its front before the side
// teeth (test AvatarDeform.MouthCavityCovers...).
constexpr float kCavityOpenFrom = 0.2f;  // mm
constexpr float kCavityMargin = 1.08f;
Eigen::Affine3f CavityFit(const std::vector<Vector3f>& p, const std::vector<std::array<int, 2>>& pairs,
                          int corner_first, int corner_last, const Vector3f& c, const Vector3f& axes) {
  std::vector<Eigen::Vector2f> open;
  for (size_t k = 0; k < pairs.size(); ++k) {
    const Vector3f& u = p[pairs[k][0]];
    const Vector3f& l = p[pairs[k][1]];
    if (u.y() - l.y() <= kCavityOpenFrom) continue;
    open.emplace_back(u.x(), u.y());
    open.emplace_back(l.x(), l.y());
    if (k == 0 && corner_first >= 0) open.emplace_back(p[corner_first].x(), p[corner_first].y());
    if (k + 1 == pairs.size() && corner_last >= 0) open.emplace_back(p[corner_last].x(), p[corner_last].y());
  }
  if (open.empty()) return Eigen::Affine3f::Identity();
  // Within the rest silhouette: the cavity as built.
  float need = 0.f;
  float ymin = open[0].y(), ymax = open[0].y();
  for (const auto& q : open) {
    const float dx = (q.x() - c.x()) / axes.x(), dy = (q.y() - c.y()) / axes.y();
    need = std::max(need, std::sqrt(dx * dx + dy * dy));
    ymin = std::min(ymin, q.y());
    ymax = std::max(ymax, q.y());
  }
  if (kCavityMargin * need <= 1.f) return Eigen::Affine3f::Identity();
  const float cy = std::max(c.y(), 0.5f * (ymin + ymax));
  const float sy0 = std::max(1.f, kCavityMargin * std::max(ymax - cy, cy - ymin) / axes.y());
  float best_cost = std::numeric_limits<float>::infinity(), best_sx = 1.f, best_sy = sy0;
  for (int step = 0; step <= 20; ++step) {
    const float sy = sy0 * (1.f + 0.05f * static_cast<float>(step));
    float sx = 1.f;
    bool ok = true;
    for (const auto& q : open) {
      const float dy = kCavityMargin * (q.y() - cy) / (sy * axes.y());
      const float room = 1.f - dy * dy;
      if (room <= 0.01f) { ok = false; break; }
      sx = std::max(sx, kCavityMargin * std::abs(q.x() - c.x()) / (axes.x() * std::sqrt(room)));
    }
    if (ok && sx * sx * sy < best_cost) {
      best_cost = sx * sx * sy;
      best_sx = sx;
      best_sy = sy;
    }
  }
  const Vector3f centre(c.x(), cy, c.z());
  return Eigen::Translation3f(centre) * Eigen::Scaling(best_sx, best_sy, 1.f / (best_sx * best_sy)) *
         Eigen::Translation3f(-c);
}

}  // namespace

std::optional<int> Avatar::FdpVertex(std::string_view name) const {
  for (const auto& [n, v] : fdp_vertices_)
    if (n == name && v >= 0) return v;
  return std::nullopt;
}

std::vector<std::string> Avatar::FdpNames() const {
  std::vector<std::string> out;
  for (const auto& fv : fdp_vertices_) out.push_back(fv.first);
  return out;
}

std::optional<Vector3f> Avatar::FdpPosition(const AvatarFrame& frame, std::string_view name) const {
  if (name == "3.5" || name == "3.6") {
    const PartId id = name == "3.5" ? PartId::kEyeL : PartId::kEyeR;
    return frame.part_transforms[static_cast<int>(id)] * Vector3f(0, 0, eyeball_radius_);
  }
  if (name == "7.1") return head_pivot_;
  const auto v = FdpVertex(name);
  if (!v) return std::nullopt;
  return frame.head_positions[*v];
}

std::array<Vector3f, kLandmarkCount> Avatar::Landmarks3d(const AvatarFrame& frame) const {
  std::array<Vector3f, kLandmarkCount> out;
  for (int k = 0; k < kLandmarkCount; ++k) {
    const LandmarkAnchor& a = landmarks_[k];
    out[k] = a.weight[0] * frame.head_positions[a.vertex[0]] +
             a.weight[1] * frame.head_positions[a.vertex[1]];
  }
  return out;
}

std::array<float, kWrinkleCount> WrinkleDepths(const Faps& faps, const Fapu& fapu) {
  // Each wrinkle's depth from the displacements (mm) of the FAPs that fold
  // that skin; 1 = fully formed. A faint nasolabial fold is always there.
  auto mm = [&](int n) { return Val(faps, n) * fapu.Unit(FapTable(n).unit); };
  auto up = [](double v) { return std::max(0.0, v); };
  auto clamp01 = [](double v) { return static_cast<float>(std::min(1.0, std::max(0.0, v))); };
  std::array<float, kWrinkleCount> w{};
  const double raise = (up(mm(31)) + up(mm(32)) + up(mm(33)) + up(mm(34)) + up(mm(35)) + up(mm(36))) / 6;
  const double squeeze = (up(mm(37)) + up(mm(38))) / 2;
  const double inner_down = (up(-mm(31)) + up(-mm(32))) / 2;
  const double lip_raise = (up(-mm(8)) + up(-mm(9)) + up(-mm(55)) + up(-mm(56))) / 4;
  w[static_cast<int>(Wrinkle::kForehead)] = clamp01((raise - 0.8) / 4.5);
  // The inner brows a little down alone (as with a smile's lowered brows)
  // does not fold the glabella; squeezing them does.
  w[static_cast<int>(Wrinkle::kGlabella)] = clamp01((squeeze + 0.7 * inner_down - 2.2) / 3.5);
  w[static_cast<int>(Wrinkle::kNose)] =
      clamp01((up(mm(61)) + up(mm(62))) / 2 / 1.5 + up(lip_raise - 1.0) / 3.0 + up(squeeze - 4.0) / 4.0);
  const double brow_down =
      (up(-mm(31)) + up(-mm(32)) + up(-mm(33)) + up(-mm(34)) + up(-mm(35)) + up(-mm(36))) / 6;
  w[static_cast<int>(Wrinkle::kBrowShadow)] = clamp01((brow_down - 0.5) / 5.0 + (squeeze - 1.0) / 6.0);
  // Lips pressed together: the upper lip's middle down (F4, F51) and the
  // lower one's up (F5, F52), as anger's AU23/24 draws them; fades as the
  // jaw opens (pressed lips cannot part), as the press FAPs do.
  const double press = (up(mm(4)) + up(mm(5)) + up(mm(51)) + up(mm(52))) / 4;
  // The same fade as the press FAPs' (whole up to F3 250 MNS, gone at 550;
  // models/README.md).
  const double jaw = Val(faps, 3);
  w[static_cast<int>(Wrinkle::kLipPress)] =
      clamp01((press - 0.3) / 1.0) * clamp01(1.0 - (jaw - 250.0) / 300.0);
  for (int side = 0; side < 2; ++side) {
    const int cheek = side == 0 ? 41 : 42, corner = side == 0 ? 59 : 60, lid = side == 0 ? 21 : 22;
    w[static_cast<int>(side == 0 ? Wrinkle::kCrowsFeetL : Wrinkle::kCrowsFeetR)] =
        clamp01((up(mm(cheek)) - 1.2) / 3.0 + up(mm(lid) - 1.2) / 4.0);
    w[static_cast<int>(side == 0 ? Wrinkle::kNasolabialL : Wrinkle::kNasolabialR)] =
        clamp01(0.22 + up(mm(corner)) / 8.0 + up(mm(cheek)) / 4.0 + lip_raise / 4.0);
  }
  return w;
}

AvatarFrame Avatar::NeutralFrame() const {
  AvatarFrame f;
  const MeshPart& head = part(PartId::kHead);
  f.head_positions = head.positions;
  f.head_normals = head.normals;
  for (auto& t : f.part_transforms) t = Eigen::Affine3f::Identity();
  f.part_transforms[static_cast<int>(PartId::kEyeL)] = Eigen::Translation3f(eye_centre_[0]);
  f.part_transforms[static_cast<int>(PartId::kEyeR)] = Eigen::Translation3f(eye_centre_[1]);
  return f;
}

void Avatar::Deform(const Faps& faps, AvatarFrame* frame) const {
  const MeshPart& head = part(PartId::kHead);
  const size_t nv = head.positions.size();
  PADFACE_CHECK(frame != nullptr && frame->head_positions.size() == nv &&
                    frame->head_normals.size() == nv,
                "AvatarFrame must come from this avatar's NeutralFrame()");
  std::vector<Vector3f>& p = frame->head_positions;
  const std::vector<Vector3f>& p0 = head.positions;

  // 1. Skin field: node displacements from the translation FAPs of their FDP.
  std::vector<Vector3f> D(nodes_.size(), Vector3f::Zero());  // small (~50)
  for (int n = 3; n <= kFapCount; ++n) {
    if (SpecialFap(n)) continue;
    const double v = Val(faps, n);
    if (v == 0.0) continue;
    const FapInfo& info = FapTable(n);
    if (info.motion != FapMotion::kTranslation) continue;
    if (fap_node_[n] >= 0)
      D[fap_node_[n]] += static_cast<float>(v * fapu_.Unit(info.unit)) * Dir(info);
  }
  for (size_t v = 0; v < nv; ++v) {
    Vector3f q = p0[v];
    for (std::uint32_t k = skin_offsets_[v]; k < skin_offsets_[v + 1]; ++k) {
      const SkinWeight& w = skin_weights_[k];
      q += w.weight * D[w.node];
    }
    p[v] = q;
  }

  // 2. Lids (F19-F22): the margin FDP moves exactly in x, y.
  const int lid_fap[2][2] = {{21, 19}, {22, 20}};  // [eye][upper]
  for (const LidWeight& lw : lid_weights_) {
    const int n = lid_fap[lw.eye][lw.upper];
    const double v = Val(faps, n);
    if (v == 0.0) continue;
    const FapInfo& info = FapTable(n);
    p[lw.vertex] += static_cast<float>(v * fapu_.irisd * lw.weight) * Dir(info);
  }

  // 3. Jaw (F3 rotation with condyle glide, F14 thrust, F15 shift).
  const Vector3f chin0 = p0[*FdpVertex("2.1")];
  auto jaw_transform = [&](double drop_mm, bool glide_on = true) {
    if (drop_mm == 0.0 && Val(faps, 14) == 0.0 && Val(faps, 15) == 0.0)
      return Eigen::Affine3f(Eigen::Affine3f::Identity());
    const float dy = chin0.y() - jaw_pivot_.y(), dz = chin0.z() - jaw_pivot_.z();
    const float r = std::hypot(dy, dz);
    const float beta = std::atan2(dz, dy);
    // Beyond what a rotation can give (the chin straight below the condyle),
    // the rest of the drop is a translation, so 2.1 stays exact.
    const float raw = static_cast<float>((dy - drop_mm) / r);
    const float arg = std::max(-1.f, std::min(1.f, raw));
    const float extra = (raw < -1.f ? (-1.f - raw) : (raw > 1.f ? (1.f - raw) : 0.f)) * r;
    const float ang = std::acos(arg) - beta;
    const Eigen::Matrix3f rot = AngleAxisf(ang, Vector3f::UnitX()).toRotationMatrix();
    const Vector3f rotated = jaw_pivot_ + rot * (chin0 - jaw_pivot_);
    const float glide = glide_on ? chin0.z() - rotated.z() : 0.f;
    Eigen::Affine3f t = Eigen::Translation3f(jaw_pivot_ + Vector3f(0, -extra, glide)) * rot *
                        Eigen::Translation3f(-jaw_pivot_);
    const Vector3f shift =
        static_cast<float>(Val(faps, 14) * fapu_.mns) * Dir(FapTable(14)) +
        static_cast<float>(Val(faps, 15) * fapu_.mw) * Dir(FapTable(15));
    return Eigen::Affine3f(Eigen::Translation3f(shift) * t);
  };
  const double f3 = Val(faps, 3);
  const Eigen::Affine3f jaw = jaw_transform(f3 * fapu_.mns);
  if (f3 != 0.0 || Val(faps, 14) != 0.0 || Val(faps, 15) != 0.0) {
    for (size_t v = 0; v < nv; ++v) {
      const float w = jaw_weight_[v];
      if (w <= 0.f) continue;
      p[v] += w * (jaw * p[v] - p[v]);
    }
  }

  // 4. Contacts: lids, then lips.
  for (int eye = 0; eye < 2; ++eye) {
    const auto& pairs = lid_pairs_[eye];
    const size_t n = pairs.size();
    std::vector<float> du(n), dl(n);
    bool any = false;
    for (size_t c = 0; c < n; ++c) {
      const int u = pairs[c][0], l = pairs[c][1];
      Contact(p[u].y(), p0[u].y(), p[l].y(), p0[l].y(), &du[c], &dl[c]);
      any = any || du[c] != 0.f || dl[c] != 0.f;
    }
    if (!any) continue;
    for (const LidWeight& lw : lid_weights_) {
      if (lw.eye != eye || lw.column >= n) continue;
      const float m = lw.upper ? du[lw.column] : dl[lw.column];
      if (m != 0.f) p[lw.vertex].y() += m * lw.falloff;  // falloff 1 on the margin
    }
  }
  {
    const size_t n = lip_pairs_.size();
    std::vector<float> du(n), dl(n);
    bool any = false;
    for (size_t c = 0; c < n; ++c) {
      const int u = lip_pairs_[c][0], l = lip_pairs_[c][1];
      Contact(p[u].y(), p0[u].y(), p[l].y(), p0[l].y(), &du[c], &dl[c]);
      any = any || du[c] != 0.f || dl[c] != 0.f;
    }
    if (any) {
      for (const LipFalloff& lf : lip_falloff_) {
        const float m = lf.upper ? du[lf.column] : dl[lf.column];
        if (m != 0.f) p[lf.vertex].y() += m * lf.weight;
      }
    }
  }

  // 5. Eyeballs: gaze, thrust, and lids kept outside the eyeball.
  Vector3f eye_c[2];
  for (int eye = 0; eye < 2; ++eye) {
    const int yaw_fap = eye == 0 ? 23 : 24, pitch_fap = eye == 0 ? 25 : 26;
    const int thrust_fap = eye == 0 ? 27 : 28;
    const float yaw = static_cast<float>(Val(faps, yaw_fap) * fapu_.au);
    const float pitch = static_cast<float>(Val(faps, pitch_fap) * fapu_.au);
    eye_c[eye] = eye_centre_[eye] +
                 static_cast<float>(Val(faps, thrust_fap) * fapu_.es) * Dir(FapTable(thrust_fap));
    const Eigen::Matrix3f rot = (AngleAxisf(yaw, Dir(FapTable(yaw_fap))) *
                                 AngleAxisf(pitch, Dir(FapTable(pitch_fap))))
                                    .toRotationMatrix();
    Eigen::Affine3f et = Eigen::Affine3f(Eigen::Translation3f(eye_c[eye]));
    if (yaw != 0.f || pitch != 0.f) et.linear() = rot;
    frame->part_transforms[static_cast<int>(eye == 0 ? PartId::kEyeL : PartId::kEyeR)] = et;
    const float rmin = eyeball_radius_ + lid_clearance_;
    for (std::uint32_t v : eye_region_[eye]) {
      const Vector3f d = p[v] - eye_c[eye];
      const float rxy2 = d.x() * d.x() + d.y() * d.y();
      if (d.squaredNorm() < rmin * rmin && rxy2 < rmin * rmin && d.z() > -2.f) {
        p[v].z() = eye_c[eye].z() + std::sqrt(rmin * rmin - rxy2);
      }
    }
  }
  const double dil_l = Val(faps, 29), dil_r = Val(faps, 30);
  frame->pupil_scale_l = static_cast<float>(std::max(0.3, 1.0 + dil_l / 1024.0));
  frame->pupil_scale_r = static_cast<float>(std::max(0.3, 1.0 + dil_r / 1024.0));
  frame->wrinkles = WrinkleDepths(faps, fapu_);

  // 6. Rigid mouth parts: upper teeth and cavity with the skull; lower teeth
  // and tongue with the jaw, opened at least as far as the lower lip drops
  // (so an open mouth shows a natural bite).
  {
    const int u = *FdpVertex("2.3");
    const double lip_drop = std::max(0.0, static_cast<double>(p0[u].y() - p[u].y()));
    const double drop = std::max({f3 * fapu_.mns, 0.8 * lip_drop, 0.0});
    const Eigen::Affine3f lower = jaw_transform(drop, /*glide_on=*/false);
    frame->part_transforms[static_cast<int>(PartId::kLowerTeeth)] = lower;
    frame->part_transforms[static_cast<int>(PartId::kTongue)] = lower;
    frame->part_transforms[static_cast<int>(PartId::kUpperTeeth)] = Eigen::Affine3f::Identity();
    // The cavity widened where the lips part outside it (CavityFit); the
    // contour's pairs run from the right corner (2.5) to the left (2.4).
    frame->part_transforms[static_cast<int>(PartId::kMouth)] =
        CavityFit(p, lip_pairs_, FdpVertex("2.5").value_or(-1), FdpVertex("2.4").value_or(-1),
                  cavity_centre_, cavity_axes_);
  }

  // 7. Head rotation (F48 pitch, F49 yaw, F50 roll) about 7.1; the neck blends.
  const float pitch = static_cast<float>(Val(faps, 48) * fapu_.au);
  const float yaw = static_cast<float>(Val(faps, 49) * fapu_.au);
  const float roll = static_cast<float>(Val(faps, 50) * fapu_.au);
  if (pitch != 0.f || yaw != 0.f || roll != 0.f) {
    const Eigen::Matrix3f rot = (AngleAxisf(yaw, Dir(FapTable(49))) *
                                 AngleAxisf(pitch, Dir(FapTable(48))) *
                                 AngleAxisf(roll, Dir(FapTable(50))))
                                    .toRotationMatrix();
    const Eigen::Affine3f h =
        Eigen::Translation3f(head_pivot_) * rot * Eigen::Translation3f(-head_pivot_);
    for (size_t v = 0; v < nv; ++v) {
      const float w = head_weight_[v];
      if (w <= 0.f) continue;
      p[v] += w * (h * p[v] - p[v]);
    }
    for (int k = 1; k < kPartCount; ++k) frame->part_transforms[k] = h * frame->part_transforms[k];
  }

  // 8. Normals (area weighted).
  std::vector<Vector3f>& nrm = frame->head_normals;
  std::fill(nrm.begin(), nrm.end(), Vector3f::Zero());
  const auto& idx = head.indices;
  for (size_t t = 0; t + 2 < idx.size(); t += 3) {
    const Vector3f& a = p[idx[t]];
    const Vector3f fn = (p[idx[t + 1]] - a).cross(p[idx[t + 2]] - a);
    nrm[idx[t]] += fn;
    nrm[idx[t + 1]] += fn;
    nrm[idx[t + 2]] += fn;
  }
  for (auto& v : nrm) {
    const float l = v.norm();
    v = l > 1e-12f ? Vector3f(v / l) : Vector3f(0, 0, 1);
  }
}

}  // namespace padface::synth
