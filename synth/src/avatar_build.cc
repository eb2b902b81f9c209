// Avatar::Build: the procedural head, its FDPs and landmarks, and the
// precomputed FAP weights. See avatar.h for the frame and the semantics.
//
// Construction in one paragraph: the head skin is one grid in layout
// coordinates (theta = longitude around the vertical axis, 0 at the front,
// > 0 toward the face's left; phi = latitude), each grid vertex placed by a
// radial function from a centre inside the skull: a superquadric skull, a
// neck cylinder joined by a smooth maximum, and facial features added as
// smooth bumps (brow ridge, eye sockets, nose, cheeks, lips, chin, hair,
// ears). Three grid-row segments are slit (their vertices duplicated: the
// original belongs to the upper side, the copy to the lower side): the mouth
// (closed in the neutral face) and the two eyes (opened into an almond by a
// warp of the layout, the lids hugging the eyeball). Eyeballs, teeth, tongue
// and mouth cavity are separate rigid meshes.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "avatar_builder.h"
#include "padface/synth/avatar.h"

namespace padface::synth {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;
using Eigen::Vector4f;
using internal::Clamp01;
using internal::DensitySamples;
using internal::Gauss2;
using internal::HeadSurface;
using internal::kPi;
using internal::Smooth;

// Wendland C2 kernel, 1 at q = 0, 0 for q >= 1.
double Wendland(double q) {
  if (q >= 1.0) return 0.0;
  const double a = 1.0 - q;
  return a * a * a * a * (4.0 * q + 1.0);
}
Vector4f Srgb(int r, int g, int b, float spec) {
  return Vector4f(r / 255.f, g / 255.f, b / 255.f, spec);
}
Vector4f Mix(const Vector4f& a, const Vector4f& b, double t) {
  return a + (b - a) * static_cast<float>(Clamp01(t));
}



// Where the expression wrinkles of the shader lie on the neutral head: aux
// of a head vertex = (region, mask, line coordinate) (see avatar.h
// WrinkleRegion). Regions are kept apart by a zero mask at their borders, so
// that interpolating across a border never shows the wrong region.
Vector3f WrinkleRegion(const Vector3f& p, const Vector3f& n) {
  if (p.z() < 25.f || n.z() < 0.05f) return Vector3f::Zero();
  const double x = p.x(), y = p.y(), ax = std::abs(x);
  const double side_l = x > 0 ? 0 : 1;  // 0: the face's left (+x)
  // Forehead: horizontal lines, arched with the brows.
  if (y > 27 && y < 66 && ax < 46) {
    const double m = Smooth(46, 34, ax) * Smooth(27, 34, y) * Smooth(66, 56, y);
    return Vector3f(1.f, static_cast<float>(m), static_cast<float>(y - 0.0035 * x * x));
  }
  // Glabella (frown lines): vertical, between the inner brow ends. The
  // coordinate is the signed x (the shader takes |x| for the lines and the
  // sign for the side its normal bends toward, so the two sides mirror).
  if (y > 6 && y < 26 && ax < 11) {
    const double m = Smooth(11, 7.5, ax) * Smooth(6, 11, y) * Smooth(26, 21, y);
    return Vector3f(2.f, static_cast<float>(m), static_cast<float>(x));
  }
  // Nose wrinkle: short horizontal lines on the sides of the upper nose.
  if (y > -22 && y < 2 && ax > 1.5 && ax < 15) {
    const double m = Smooth(1.5, 4.0, ax) * Smooth(15, 11, ax) * Smooth(-22, -17, y) * Smooth(2, -3, y);
    return Vector3f(3.f, static_cast<float>(m), static_cast<float>(y + 0.25 * ax));
  }
  // Eye socket under the brow (above the upper lid), both sides: the
  // coordinate is the height above the eye line.
  if (y > 1.5 && y < 24 && ax > 11 && ax < 45) {
    const double m = Smooth(11, 15, ax) * Smooth(45, 40, ax) * Smooth(1.5, 5, y) * Smooth(24, 18, y);
    return Vector3f(8.f, static_cast<float>(m), static_cast<float>(y));
  }
  // Crow's feet: a fan of lines beyond the outer eye corner (44, 0).
  const double cx = ax - 44.0, cy = y + 1.0;
  const double r = std::hypot(cx, cy);
  if (cx > 0 && r < 15) {
    const double m = Smooth(1.5, 4.5, r) * Smooth(15, 11, r) * Smooth(0.5, 3.0, cx);
    return Vector3f(static_cast<float>(4 + side_l), static_cast<float>(m),
                    static_cast<float>(std::atan2(cy, cx)));
  }
  // Nasolabial fold: from beside the ala (17, -38) to beyond the mouth
  // corner (31, -72); the coordinate is the signed distance to that line
  // (> 0 toward the cheek).
  {
    const Vector2d a(17.0, -37.0), b(31.0, -74.0);
    const Vector2d q(ax, y), ab = b - a;
    const double t = (q - a).dot(ab) / ab.squaredNorm();
    const Vector2d foot = a + std::clamp(t, 0.0, 1.0) * ab;
    const Vector2d nrm(-ab.y(), ab.x());
    const double d = (q - foot).dot(nrm.normalized());
    if (t > -0.1 && t < 1.1 && std::abs(d) < 9) {
      const double m = Smooth(-0.1, 0.08, t) * Smooth(1.1, 0.85, t) * Smooth(9, 6, std::abs(d));
      return Vector3f(static_cast<float>(6 + side_l), static_cast<float>(m), static_cast<float>(d));
    }
  }
  return Vector3f::Zero();
}

// Brows: a quadratic curve inner (14, 14) - top (31, 21.5) - outer (52, 14.5),
// close over the eye as on a relaxed real face (higher brows read as a
// brow raise, i.e. surprise, at rest); t = 0 inner, 1 outer.
Vector2d BrowPoint(double t) {
  const Vector2d a(14, 14.5), b(30, 24.5), c(53, 13.5);  // control points
  return Vector2d((1 - t) * (1 - t) * a + 2 * (1 - t) * t * b + t * t * c);
}
double BrowThickness(double t) { return 9.0 - 4.5 * t; }

void ComputeNormals(const std::vector<Vector3f>& p, const std::vector<std::uint32_t>& idx,
                    std::vector<Vector3f>* n) {
  n->assign(p.size(), Vector3f::Zero());
  for (size_t t = 0; t + 2 < idx.size(); t += 3) {
    const Vector3f& a = p[idx[t]];
    const Vector3f fn = (p[idx[t + 1]] - a).cross(p[idx[t + 2]] - a);
    (*n)[idx[t]] += fn;
    (*n)[idx[t + 1]] += fn;
    (*n)[idx[t + 2]] += fn;
  }
  for (auto& v : *n) {
    const float l = v.norm();
    v = l > 1e-12f ? Vector3f(v / l) : Vector3f(0, 0, 1);
  }
}

MeshPart Ellipsoid(const Vector3d& c, const Vector3d& semi, int rings, int segs, Vector4f color,
                   bool aux_unit) {
  MeshPart m;
  // Pole along +z (front) so that aux (unit position) has the gaze on +z.
  for (int i = 0; i <= rings; ++i) {
    const double a = kPi * i / rings;  // 0 at the front pole
    for (int j = 0; j <= segs; ++j) {
      const double b = 2 * kPi * j / segs;
      const Vector3d u(std::sin(a) * std::cos(b), std::sin(a) * std::sin(b), std::cos(a));
      m.positions.push_back((c + u.cwiseProduct(semi)).cast<float>());
      m.aux.push_back(aux_unit ? Vector3f(u.cast<float>()) : Vector3f(Vector3f::Zero()));
      m.colors.push_back(color);
    }
  }
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segs; ++j) {
      const std::uint32_t a = i * (segs + 1) + j, b = a + 1, cc = a + segs + 1, d = cc + 1;
      // Outward winding: (a, cc, b), (b, cc, d) with the pole at +z.
      m.indices.insert(m.indices.end(), {a, b, cc, b, d, cc});
    }
  }
  ComputeNormals(m.positions, m.indices, &m.normals);
  // Fix orientation: normals must point away from the centre.
  const Vector3f cf = c.cast<float>();
  double s = 0;
  for (size_t v = 0; v < m.positions.size(); ++v) s += (m.positions[v] - cf).dot(m.normals[v]);
  if (s < 0) {
    for (size_t t = 0; t < m.indices.size(); t += 3) std::swap(m.indices[t + 1], m.indices[t + 2]);
    for (auto& nn : m.normals) nn = -nn;
  }
  return m;
}

// A band of teeth along a horizontal arch (x = A sin a, z = z0 + B (cos a - 1)).
MeshPart TeethArch(double y_top, double y_bot, double z0, double A, double B, double thick,
                   bool upper) {
  MeshPart m;
  const int n = 48;
  const double amax = 1.22;
  for (int i = 0; i <= n; ++i) {
    const double u = -1.0 + 2.0 * i / n;
    const double a = u * amax;
    const Vector3d outer(A * std::sin(a), 0, z0 + B * (std::cos(a) - 1));
    const Vector3d nrm = Vector3d(A * std::sin(a) / (A * A), 0, (std::cos(a)) / B).normalized();
    const Vector3d inner = outer - thick * nrm;
    // Teeth get shorter toward the back.
    const double shrink = 1.0 - 0.35 * std::abs(u);
    const double yt = upper ? y_top : y_bot + (y_top - y_bot) * shrink;
    const double yb = upper ? y_top - (y_top - y_bot) * shrink : y_bot;
    const Vector3d pts[4] = {Vector3d(outer.x(), yt, outer.z()), Vector3d(outer.x(), yb, outer.z()),
                             Vector3d(inner.x(), yb, inner.z()), Vector3d(inner.x(), yt, inner.z())};
    const float hf[4] = {1.f, 0.f, 0.f, 1.f};
    for (int k = 0; k < 4; ++k) {
      m.positions.push_back(pts[k].cast<float>());
      m.aux.push_back(Vector3f(static_cast<float>(u), upper ? 1.f - hf[k] : hf[k], 0.f));
      m.colors.push_back(Srgb(240, 236, 222, 0.6f));
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 4; ++k) {
      const std::uint32_t a = i * 4 + k, b = i * 4 + (k + 1) % 4, c = a + 4, d = b + 4;
      m.indices.insert(m.indices.end(), {a, c, b, b, c, d});
    }
  }
  ComputeNormals(m.positions, m.indices, &m.normals);
  // Outer face must face +z at the front.
  if (m.normals[0].z() < 0) {
    for (size_t t = 0; t < m.indices.size(); t += 3) std::swap(m.indices[t + 1], m.indices[t + 2]);
    for (auto& nn : m.normals) nn = -nn;
  }
  return m;
}

}  // namespace

Status AvatarBuilder::Validate(const AvatarOptions& options) {
  if (options.columns < 96 || options.columns % 2 != 0 || options.columns > 2048)
    return Error{"AvatarOptions.columns must be even and in [96, 2048], got " +
                 std::to_string(options.columns)};
  if (options.rows < 80 || options.rows > 2048)
    return Error{"AvatarOptions.rows must be in [80, 2048], got " + std::to_string(options.rows)};
  if (!(options.eyeball_radius_mm >= 9 && options.eyeball_radius_mm <= 16))
    return Error{"AvatarOptions.eyeball_radius_mm must be in [9, 16]"};
  if (!(options.iris_radius_mm >= 3 && options.iris_radius_mm < options.eyeball_radius_mm * 0.6))
    return Error{"AvatarOptions.iris_radius_mm must be in [3, 0.6 x eyeball radius)"};
  if (!(options.eye_separation_mm >= 50 && options.eye_separation_mm <= 80))
    return Error{"AvatarOptions.eye_separation_mm must be in [50, 80]"};
  if (!(options.mouth_width_mm >= 36 && options.mouth_width_mm <= 64))
    return Error{"AvatarOptions.mouth_width_mm must be in [36, 64]"};
  return Status::Ok();
}

AvatarBuilder::AvatarBuilder(const AvatarOptions& options)
    : options_(options), surface_(design_) {
  design_.eye_x = options.eye_separation_mm / 2;
  design_.eyeball_r = options.eyeball_radius_mm;
  design_.iris_r = options.iris_radius_mm;
  design_.mouth_half_width = options.mouth_width_mm / 2 - 2.0;
}

Expected<Avatar> AvatarBuilder::Build(const AvatarOptions& options) {
  if (Status s = Validate(options); !s) return s.error();
  AvatarBuilder b(options);
  b.LayoutGrid();
  b.BuildHeadMesh();
  b.PlaceFdps();
  b.PlaceLandmarks();
  b.PaintHead();
  b.BuildRigidParts();
  if (Status s = b.MeasureFapu(); !s) return s.error();
  b.BuildSkinField();
  b.BuildLidFields();
  b.BuildLipFalloff();
  b.BuildJawAndHeadBlends();
  return std::move(b.av_);
}

Expected<Avatar> Avatar::Build(const AvatarOptions& options) {
  return AvatarBuilder::Build(options);
}

int AvatarBuilder::SlitOf(int i, int j) const {
  const Grid& g = grid_;
  auto in_open = [](int j, int a, int b) { return j > a && j < b; };
  if (i == g.mouth_row && in_open(j, g.mouth_right, g.mouth_left)) return 0;
  if (i == g.eye_row && in_open(j, g.eye_inner, g.eye_outer)) return 1;
  if (i == g.eye_row && in_open(j, g.MirrorColumn(g.eye_outer), g.MirrorColumn(g.eye_inner))) return 2;
  return -1;
}

Vector3d AvatarBuilder::BaseAt(double th, double ph) const {
  const Vector3d dir = HeadSurface::Dir(th, ph);
  return design_.centre + surface_.BaseRadius(dir) * dir;
}

int AvatarBuilder::NearestFront(double x, double y) const {
  const MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  const auto& P = head.positions;
  int best = 0;
  double bd = 1e18;
  for (int v = 0; v < pole_; ++v) {
    if (P[v].z() < 25 || head.normals[v].z() < 0.15f) continue;
    const double dd = std::pow(P[v].x() - x, 2) + std::pow(P[v].y() - y, 2);
    if (dd < bd) { bd = dd; best = v; }
  }
  return best;
}

int AvatarBuilder::ColumnOfX(int row, double x) const {
  const auto& P = av_.parts_[static_cast<int>(PartId::kHead)].positions;
  const int C = grid_.columns;
  int best = grid_.half;
  double bd = 1e9;
  for (int j = grid_.half; j < C; ++j) {
    if (P[row * C + j].z() < 0) continue;
    const double dd = std::abs(P[row * C + j].x() - x);
    if (dd < bd) { bd = dd; best = j; }
  }
  return best;
}

int AvatarBuilder::BorderRow(int col, bool upper) const {
  const int i_m = grid_.mouth_row;
  int best = i_m;
  for (int k = 1; k < 20; ++k) {
    const int i = upper ? i_m + k : i_m - k;
    if (lip_amount_[i * grid_.columns + col] >= 0.5) best = i; else break;
  }
  return best;
}

int AvatarBuilder::Fdp(const std::string& n) const {
  for (auto& [name, v] : av_.fdp_vertices_)
    if (name == n) return v;
  PADFACE_CHECK(false, "unknown FDP in builder");
  return 0;
}

void AvatarBuilder::AddFdpPair(const std::string& left, int v) {
  // Left FDP name -> right FDP name, by the MPEG-4 numbering.
  static const std::map<std::string, std::string> kRight = {
      {"2.4", "2.5"}, {"2.6", "2.7"}, {"2.8", "2.9"}, {"3.1", "3.2"}, {"3.3", "3.4"},
      {"3.7", "3.12"}, {"3.11", "3.8"}, {"4.1", "4.2"}, {"4.3", "4.4"}, {"4.5", "4.6"},
      {"5.1", "5.2"}, {"5.3", "5.4"}, {"8.3", "8.4"}, {"8.5", "8.6"}, {"8.7", "8.8"},
      {"9.1", "9.2"}};
  AddFdp(left, v);
  AddFdp(kRight.at(left), av_.mirror_[v]);
}

double AvatarBuilder::Upperness(int v, int slit) const {
  const std::vector<double>& theta = grid_.theta;
  const std::vector<double>& phi = grid_.phi;
    const GridVertex& g = gv_[v];
    if (v == pole_) return 1.0;
    if (g.slit == slit) return g.side > 0 ? 1.0 : 0.0;
    double dphi, e;
    if (slit == 0) {
      dphi = (phi[g.row] - surface_.phi_mouth) * surface_.k_mouth;
      e = (std::abs(theta[g.col]) - surface_.theta_mouth) * 95.0;
    } else {
      const double th = slit == 1 ? theta[g.col] : -theta[g.col];
      dphi = (phi[g.row] - surface_.phi_eye) * surface_.k_eye;
      const double s = surface_.EyeS(th);
      e = (std::abs(s) - 1.0) * design_.eye_half_width;
      if (th < 0) e = 50.0;  // the other side of the head
    }
    if (e > 0 && std::abs(dphi) < 1e-9) return 0.5;
    return Clamp01(0.5 + std::atan2(dphi, e) / kPi);
}

// Stage 1: the grid's columns (denser over the face and the ears) and rows
// (denser over the eyes and the lips), and the mouth and eye slits, picked on
// the skull surface so that the features do not move the layout.
void AvatarBuilder::LayoutGrid() {

  const int C = options_.columns, half = C / 2, R = options_.rows;
  grid_.columns = C;
  grid_.half = half;
  grid_.rows = R;
  const std::vector<double> th_pos = DensitySamples(0.0, kPi, half, [](double t) {
    return 1.0 + 3.0 * std::exp(-std::pow(t / 0.95, 2)) + 1.6 * std::exp(-std::pow((t - 1.55) / 0.3, 2));  // face, ears
  });
  std::vector<double>& theta = grid_.theta;
  theta.resize(C);
  for (int j = 0; j < C; ++j) {
    const int k = j - half;
    theta[j] = k >= 0 ? th_pos[k] : -th_pos[-k];
  }
  const double phi_bot = -84.0 * kPi / 180, phi_top = 87.0 * kPi / 180;
  grid_.phi = DensitySamples(phi_bot, phi_top, R - 1, [](double p) {
    const double deg = p * 180 / kPi;
    return 1.0 + 3.8 * Smooth(-66, -56, deg) * Smooth(26, 16, deg) +
           1.2 * std::exp(-std::pow((deg + 36) / 6.0, 2));  // extra rows at the lips
  });
  const std::vector<double>& phi = grid_.phi;

  // Pick slit rows / columns from the skull surface (features do not move
  // the layout). Mouth row: skull y nearest the design mouth line at theta 0.
  auto nearest_row = [&](double th, double y) {
    int best = 0;
    double bd = 1e9;
    for (int i = 0; i < R; ++i) {
      const Vector3d p = BaseAt(th, phi[i]);
      if (p.z() < 0) continue;
      if (std::abs(p.y() - y) < bd) { bd = std::abs(p.y() - y); best = i; }
    }
    return best;
  };
  auto nearest_col = [&](int row, double x) {  // among front columns with theta >= 0
    int best = half;
    double bd = 1e9;
    for (int j = half; j < C; ++j) {
      const Vector3d p = BaseAt(theta[j], phi[row]);
      if (p.z() < 0) continue;
      if (std::abs(p.x() - x) < bd) { bd = std::abs(p.x() - x); best = j; }
    }
    return best;
  };
  const int i_m = nearest_row(0.0, design_.y_mouth);
  const int jm_b = nearest_col(i_m, design_.mouth_half_width);  // left inner corner (2.4)
  const int jm_a = grid_.MirrorColumn(jm_b);                      // right inner corner (2.5)
  surface_.phi_mouth = phi[i_m];
  surface_.theta_mouth = theta[jm_b];
  surface_.k_mouth = (BaseAt(0, phi[i_m + 1]).y() - BaseAt(0, phi[i_m - 1]).y()) /
              (phi[i_m + 1] - phi[i_m - 1]);
  // Eyes: the column nearest the eye centre, then the row of y = 0 there.
  int je_c = half;
  {
    double bd = 1e9;
    for (int j = half; j < C; ++j) {
      const Vector3d p = BaseAt(theta[j], 0.0);
      if (p.z() < 0) continue;
      if (std::abs(p.x() - design_.eye_x) < bd) { bd = std::abs(p.x() - design_.eye_x); je_c = j; }
    }
  }
  const int i_e = nearest_row(theta[je_c], 0.0);
  const int je_in = nearest_col(i_e, design_.eye_x - design_.eye_half_width);
  const int je_out = nearest_col(i_e, design_.eye_x + design_.eye_half_width);
  surface_.phi_eye = phi[i_e];
  surface_.theta_eye_c = theta[je_c];
  surface_.theta_eye_in = theta[je_in];
  surface_.theta_eye_out = theta[je_out];
  surface_.k_eye = (BaseAt(theta[je_c], phi[i_e + 1]).y() - BaseAt(theta[je_c], phi[i_e - 1]).y()) /
            (phi[i_e + 1] - phi[i_e - 1]);
  {
    // Eyeball centre: behind the skull surface at the eye, so that the
    // eyeball's front sits a little behind the brow and cheek.
    const Vector3d b = BaseAt(theta[je_c], phi[i_e]);
    surface_.eye_centre_l = Vector3d(design_.eye_x, 0.0, b.z() - design_.eyeball_r - 1.0);
  }
  grid_.mouth_row = i_m;
  grid_.mouth_right = jm_a;
  grid_.mouth_left = jm_b;
  grid_.eye_row = i_e;
  grid_.eye_centre = je_c;
  grid_.eye_inner = je_in;
  grid_.eye_outer = je_out;
}

// Stage 2: the skin vertices (the slit cells twice), their surface positions
// and lip coordinates, the triangles, the normals and the mirror map.
void AvatarBuilder::BuildHeadMesh() {
  const int C = grid_.columns, R = grid_.rows;
  const std::vector<double>& theta = grid_.theta;
  const std::vector<double>& phi = grid_.phi;
  const int i_m = grid_.mouth_row;
  const int i_e = grid_.eye_row;
  gv_.reserve(R * C + 200);
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j) gv_.push_back({i, j, 1, -1});
  pole_ = static_cast<int>(gv_.size());
  gv_.push_back({R, 0, 1, -1});
  for (int i : {i_m, i_e}) {
    for (int j = 0; j < C; ++j) {
      const int s = SlitOf(i, j);
      if (s < 0) continue;
      gv_[i * C + j].slit = s;
      lower_copy_[{i, j}] = static_cast<int>(gv_.size());
      gv_.push_back({i, j, -1, s});
    }
  }
  const int nv = static_cast<int>(gv_.size());

  MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  head.positions.resize(nv);
  head.colors.resize(nv);
  head.aux.assign(nv, Vector3f::Zero());
  lip_amount_.assign(nv, 0.0);
  lip_t_.assign(nv, 9.0);
  lip_u_.assign(nv, 9.0);
  lip_upper_.assign(nv, 0);
  base_.resize(nv);
  for (int v = 0; v < nv; ++v) {
    const GridVertex& g = gv_[v];
    HeadSurface::Eval e;
    if (v == pole_) {
      e.p = design_.centre + surface_.BaseRadius(Vector3d(0, 1, 0)) * Vector3d(0, 1, 0) +
            Vector3d(0, 6.0 * surface_.HairAmount(0, 200, 0), 0);
      e.base = e.p;
    } else {
      e = surface_.At(theta[g.col], phi[g.row], g.side, g.slit == 0, g.slit == 1 || g.slit == 2);
    }
    head.positions[v] = e.p.cast<float>();
    base_[v] = e.base;
    lip_amount_[v] = e.lip;
    lip_t_[v] = e.lip_t;
    lip_u_[v] = e.mouth_u;
    lip_upper_[v] = e.lip_upper;
  }
  // Triangles.
  auto vid = [&](int i, int j, bool lower_side) {
    j = (j + C) % C;
    if (lower_side) {
      auto it = lower_copy_.find({i, j});
      if (it != lower_copy_.end()) return it->second;
    }
    return i * C + j;
  };
  for (int i = 0; i + 1 < R; ++i) {
    for (int j = 0; j < C; ++j) {
      const std::uint32_t a = vid(i, j, false), b = vid(i, j + 1, false);
      const std::uint32_t c = vid(i + 1, j + 1, true), dd = vid(i + 1, j, true);
      head.indices.insert(head.indices.end(), {a, b, c, a, c, dd});
    }
  }
  for (int j = 0; j < C; ++j) {
    head.indices.insert(head.indices.end(), {static_cast<std::uint32_t>(vid(R - 1, j, false)),
                                             static_cast<std::uint32_t>(vid(R - 1, j + 1, false)),
                                             static_cast<std::uint32_t>(pole_)});
  }
  ComputeNormals(head.positions, head.indices, &head.normals);

  // Mirror map.
  av_.mirror_.resize(nv);
  for (int v = 0; v < nv; ++v) {
    const GridVertex& g = gv_[v];
    if (v == pole_) { av_.mirror_[v] = v; continue; }
    const int mj = grid_.MirrorColumn(g.col);
    av_.mirror_[v] = g.side > 0 ? g.row * C + mj : LowerCopy(g.row, mj);
  }
}

// Stage 3: the MPEG-4 FDPs on the skin (mouth, chin, eyes, brows, cheeks, nose).
void AvatarBuilder::PlaceFdps() {
  const int C = grid_.columns, half = grid_.half, R = grid_.rows;
  const int i_m = grid_.mouth_row, jm_b = grid_.mouth_left;
  const int i_e = grid_.eye_row, je_c = grid_.eye_centre, je_in = grid_.eye_inner, je_out = grid_.eye_outer;
  MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  const auto& P = head.positions;
  // Mouth.
  const int jm_c = half;
  const int jm_q = ColumnOfX(i_m, 12.0);  // quarter column (2.6/2.8)
  AddFdp("2.2", i_m * C + jm_c);
  AddFdp("2.3", LowerCopy(i_m, jm_c));
  AddFdpPair("2.4", i_m * C + jm_b);
  AddFdpPair("2.6", i_m * C + jm_q);
  AddFdpPair("2.8", LowerCopy(i_m, jm_q));
  AddFdp("8.1", BorderRow(jm_c, true) * C + jm_c);
  AddFdp("8.2", BorderRow(jm_c, false) * C + jm_c);
  AddFdpPair("8.5", BorderRow(jm_q, true) * C + jm_q);
  AddFdpPair("8.7", BorderRow(jm_q, false) * C + jm_q);
  const int jm_o = ColumnOfX(i_m, design_.mouth_half_width + 2.0);
  AddFdpPair("8.3", i_m * C + jm_o);
  // Chin: 2.1 is the bottom of the frontal chin outline (walking down the
  // midline from the mouth, the first vertex whose normal turns away from
  // the viewer); 2.10 is the chin boss.
  {
    int chin = 0;
    for (int i = i_m - 1; i > 0; --i) {
      const int v = i * C + jm_c;
      chin = v;
      if (head.normals[v].z() < 0.45f && head.normals[v].y() < 0 && head.positions[v].y() < design_.y_mouth - 28) break;
    }
    AddFdp("2.1", chin);
    int boss = 0;
    double bd = 1e9;
    for (int i = 0; i < R; ++i) {
      const int v = i * C + jm_c;
      if (P[v].z() > 40 && std::abs(P[v].y() - (design_.y_mouth - 26)) < bd) {
        bd = std::abs(P[v].y() - (design_.y_mouth - 26));
        boss = v;
      }
    }
    AddFdp("2.10", boss);
  }
  // Eyes (left eye: theta > 0).
  AddFdpPair("3.1", i_e * C + je_c);
  AddFdpPair("3.3", LowerCopy(i_e, je_c));
  AddFdpPair("3.7", i_e * C + je_out);
  AddFdpPair("3.11", i_e * C + je_in);
  {
    const Vector2d p1 = BrowPoint(0.0), p3 = BrowPoint(0.45), p5 = BrowPoint(1.0);
    AddFdpPair("4.1", NearestFront(p1.x() + 1.0, p1.y()));
    AddFdpPair("4.3", NearestFront(p3.x(), p3.y()));
    AddFdpPair("4.5", NearestFront(p5.x() - 1.0, p5.y()));
  }
  AddFdpPair("5.1", NearestFront(40, -36));
  AddFdpPair("5.3", NearestFront(47, -14));
  // Nose.
  {
    int tip = 0;
    double zmax = -1e9;
    for (int i = 0; i < R; ++i) {
      const int v = i * C + jm_c;
      if (P[v].y() < -20 && P[v].y() > design_.y_nose_base && P[v].z() > zmax) { zmax = P[v].z(); tip = v; }
    }
    AddFdp("9.3", tip);
    int sn = 0;
    double bd = 1e9;
    for (int i = 0; i < R; ++i) {
      const int v = i * C + jm_c;
      if (P[v].z() > 40 && std::abs(P[v].y() - design_.y_nose_base) < bd) {
        bd = std::abs(P[v].y() - design_.y_nose_base);
        sn = v;
      }
    }
    AddFdp("9.15", sn);
    AddFdpPair("9.1", NearestFront(16.5, design_.y_nose_base + 4.0));
  }
}

// Stage 4: the iBUG-68 landmark anchors.
void AvatarBuilder::PlaceLandmarks() {
  const int C = grid_.columns;
  const int i_m = grid_.mouth_row;
  const int i_e = grid_.eye_row;
  MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  const auto& P = head.positions;
  auto single = [](int v) { LandmarkAnchor a; a.vertex = {v, v}; return a; };
  auto& L = av_.landmarks_;
  {
    // Jaw contour 0-16: the frontal outline of the face below the eye line,
    // sampled in polar bins around (0, cy), points at equal arc length from
    // the eye-line level (0 / 16) to the chin bottom (8 = FDP 2.1).
    const double cy = -30.0;
    const double ychin = P[Fdp("2.1")].y();
    const int bins = 116;  // 1 degree each, from 156 (up-left) to 272 degrees
    std::vector<int> far_v(bins, -1);
    std::vector<double> far_r(bins, -1);
    for (int v = 0; v < pole_; ++v) {
      if (P[v].z() < 18 || P[v].y() < ychin - 0.5 || P[v].y() > 6 || P[v].x() > 0.5) continue;
      double ang = std::atan2(P[v].y() - cy, P[v].x()) * 180 / kPi;
      if (ang < 0) ang += 360;
      const int b = static_cast<int>(std::floor(ang - 156.0));
      if (b < 0 || b >= bins) continue;
      const double r = std::hypot(P[v].x(), P[v].y() - cy);
      if (r > far_r[b]) { far_r[b] = r; far_v[b] = v; }
    }
    std::vector<int> outline;
    for (int b = 0; b < bins; ++b)
      if (far_v[b] >= 0) outline.push_back(far_v[b]);
    outline.push_back(Fdp("2.1"));
    std::vector<double> arc(outline.size(), 0.0);
    for (size_t i = 1; i < outline.size(); ++i)
      arc[i] = arc[i - 1] + std::hypot(P[outline[i]].x() - P[outline[i - 1]].x(),
                                       P[outline[i]].y() - P[outline[i - 1]].y());
    for (int k = 0; k <= 8; ++k) {
      const double target = arc.back() * k / 8.0;
      size_t i = 0;
      while (i + 1 < arc.size() && arc[i] < target) ++i;
      const int v = k == 8 ? Fdp("2.1") : outline[i];
      L[k] = single(v);
      L[16 - k] = single(av_.mirror_[v]);
    }
    // Brows: right 17 (outer) .. 21 (inner); left 22 (inner) .. 26 (outer).
    const double ts[5] = {0.0, 0.22, 0.45, 0.72, 1.0};
    for (int k = 0; k < 5; ++k) {
      const Vector2d p = BrowPoint(ts[k]);
      int v = NearestFront(p.x() + (k == 0 ? 1.0 : (k == 4 ? -1.0 : 0.0)), p.y());
      if (k == 0) v = Fdp("4.1");
      if (k == 2) v = Fdp("4.3");
      if (k == 4) v = Fdp("4.5");
      L[22 + k] = single(v);
      L[21 - k] = single(av_.mirror_[v]);
    }
    // Nose bridge 27-30, lower nose 31-35.
    L[27] = single(NearestFront(0, 4));
    L[28] = single(NearestFront(0, -7));
    L[29] = single(NearestFront(0, -18));
    L[30] = single(Fdp("9.3"));
    L[35] = single(Fdp("9.1"));
    L[31] = single(Fdp("9.2"));
    L[33] = single(Fdp("9.15"));
    L[34] = single(NearestFront(7.5, design_.y_nose_base + 1.0));
    L[32] = single(av_.mirror_[L[34].vertex[0]]);
    // Eyes: left 42 inner, 43-44 upper, 45 outer, 46-47 lower.
    const int jl1 = ColumnOfX(i_e, design_.eye_x - design_.eye_half_width / 3);
    const int jl2 = ColumnOfX(i_e, design_.eye_x + design_.eye_half_width / 3);
    L[42] = single(Fdp("3.11"));
    L[43] = single(i_e * C + jl1);
    L[44] = single(i_e * C + jl2);
    L[45] = single(Fdp("3.7"));
    L[46] = single(LowerCopy(i_e, jl2));
    L[47] = single(LowerCopy(i_e, jl1));
    // Right eye: 36 outer, 37-38 upper, 39 inner, 40-41 lower (mirrors).
    L[36] = single(av_.mirror_[L[45].vertex[0]]);
    L[37] = single(av_.mirror_[L[44].vertex[0]]);
    L[38] = single(av_.mirror_[L[43].vertex[0]]);
    L[39] = single(av_.mirror_[L[42].vertex[0]]);
    L[40] = single(av_.mirror_[L[47].vertex[0]]);
    L[41] = single(av_.mirror_[L[46].vertex[0]]);
    // Outer lip: 48 right corner .. 54 left corner, 55-59 lower left..right.
    const int j16 = ColumnOfX(i_m, 16.5), j6 = ColumnOfX(i_m, 6.5), j8 = ColumnOfX(i_m, 8.0);
    L[54] = single(Fdp("8.3"));
    L[53] = single(BorderRow(j16, true) * C + j16);
    L[52] = single(BorderRow(j6, true) * C + j6);
    L[51] = single(Fdp("8.1"));
    L[50] = single(av_.mirror_[L[52].vertex[0]]);
    L[49] = single(av_.mirror_[L[53].vertex[0]]);
    L[48] = single(Fdp("8.4"));
    L[55] = single(BorderRow(j16, false) * C + j16);
    L[56] = single(BorderRow(j8, false) * C + j8);
    L[57] = single(Fdp("8.2"));
    L[58] = single(av_.mirror_[L[56].vertex[0]]);
    L[59] = single(av_.mirror_[L[55].vertex[0]]);
    // Inner lip 60-67.
    L[60] = single(Fdp("2.5"));
    L[61] = single(Fdp("2.7"));
    L[62] = single(Fdp("2.2"));
    L[63] = single(Fdp("2.6"));
    L[64] = single(Fdp("2.4"));
    L[65] = single(Fdp("2.8"));
    L[66] = single(Fdp("2.3"));
    L[67] = single(Fdp("2.9"));
  }
}

// Stage 5: the head's colours and the wrinkle regions of the shader.
void AvatarBuilder::PaintHead() {
  const int C = grid_.columns, R = grid_.rows;
  const int i_m = grid_.mouth_row, jm_a = grid_.mouth_right, jm_b = grid_.mouth_left;
  const int i_e = grid_.eye_row;
  MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  const auto& P = head.positions;
  const int nv = static_cast<int>(gv_.size());
  {
    // Skin a mid tone (not washed out under the key light), lips clearly
    // darker than the skin in grey, dark brows and lashes: the features must
    // read in a small grey image, as on real faces.
    const Vector4f skin = Srgb(206, 150, 122, 0.22f);
    // Lips: real lips are only a little darker than the skin in grey and
    // less saturated than a painted block (the fifth round's flat
    // 168,72,76 pulled dlib's lower inner lip 6 px below the seam).
    const Vector4f upper_lip = Srgb(158, 84, 82, 0.3f);
    const Vector4f lower_lip = Srgb(178, 100, 96, 0.45f);
    const Vector4f lip_highlight = Srgb(196, 122, 116, 0.5f);
    const Vector4f seam_c = Srgb(62, 26, 26, 0.1f);
    const Vector4f corner_c = Srgb(110, 62, 54, 0.1f);
    const Vector4f brow = Srgb(46, 32, 26, 0.08f);
    const Vector4f hair = Srgb(56, 38, 28, 0.12f);
    const Vector4f lash = Srgb(20, 15, 14, 0.3f);
    const Vector4f shadow = Srgb(150, 100, 84, 0.15f);
    const double y_chin = P[Fdp("2.1")].y();
    const Vector4f nostril = Srgb(92, 52, 44, 0.05f);
    const Vector4f blush = Srgb(236, 160, 146, 0.22f);
    for (int v = 0; v < nv; ++v) {
      const Vector3d& b = base_[v];
      const Vector3f& p = P[v];
      const double ax = std::abs(p.x());
      Vector4f c = skin;
      c = Mix(c, blush, 0.55 * Gauss2(ax, p.y(), 42, -30, 10, 8) * (p.z() > 0));
      c = Mix(c, Srgb(226, 170, 150, 0.2f), 0.5 * Gauss2(ax, p.y(), design_.eye_x, 6, 11, 5) * (p.z() > 0));
      // Soft occlusion where real faces are darker: the eye sockets, the
      // sides of the nose, under the lower lip and the mouth corners.
      if (p.z() > 0) {
        c = Mix(c, shadow, 0.45 * Gauss2(ax, p.y(), design_.eye_x - 3.0, 6.0, 15, 6) +
                               0.30 * Gauss2(ax, p.y(), 12.0, -18.0, 4.5, 14) +
                               0.35 * Gauss2(ax, p.y(), 0.0, design_.y_mouth - 15.0, 16, 3.5) +
                               0.25 * Gauss2(ax, p.y(), design_.mouth_half_width + 4.0, design_.y_mouth, 4.0, 5.0));
      }
      // The neck in the chin's shadow (no shadow maps: painted in), which
      // also sets the jaw line off as on a lit real face.
      // Soft and graded (a hard step read as a collar band): darkest just
      // under the jaw, easing off down the neck.
      c = Mix(c, Srgb(150, 100, 84, 0.15f), 0.42 * Smooth(y_chin + 2.0, y_chin - 22.0, p.y()) *
                                                (1.0 - 0.35 * Smooth(y_chin - 30.0, y_chin - 80.0, p.y())));
      // Lips (sixth round): the colour is graded into the skin across the
      // vermilion border (no flat block; the border itself, lip amount 0.5,
      // is where the 8.x FDPs are), the upper lip darker than the lower one
      // (it faces down, away from the key light, as on a lit real face),
      // the lower lip lighter in its fullest part (a soft highlight), the
      // seam a thin dark line that runs out to the outer corners, which
      // lie in shadow.
      if (p.z() > 0 && lip_t_[v] < 2.0) {
        const double t = lip_t_[v], au = std::abs(lip_u_[v]);
        const double across = Smooth(1.16, 0.78, t);       // graded border
        const double along = Smooth(1.12, 0.86, au);       // toward the corners
        const Vector4f lip_c = lip_upper_[v] ? upper_lip : lower_lip;
        c = Mix(c, lip_c, across * along);
        if (!lip_upper_[v])
          c = Mix(c, lip_highlight,
                  0.7 * std::exp(-std::pow((t - 0.42) / 0.2, 2)) * Smooth(0.75, 0.2, au));
        // The seam: dark within ~0.8 mm of the line, out past the inner
        // corners to the outer ones (u ~1.08).
        const double seam = std::pow(Clamp01(1.0 - t / 0.14), 1.5) * Smooth(1.16, 1.0, au);
        c = Mix(c, seam_c, 0.85 * seam);
      }
      // The commissures: a small shadow at each outer corner.
      if (p.z() > 0)
        c = Mix(c, corner_c, 0.55 * Gauss2(ax, p.y(), design_.mouth_half_width + 2.0, design_.y_mouth, 2.6, 2.0));
      // Upper-lid crease: a soft darker arc above the upper lid.
      if (p.z() > 40 && p.y() > 3.0) {
        const double rho = std::hypot((ax - design_.eye_x) / 14.5, (p.y() - 0.5) / 10.0);
        c = Mix(c, Srgb(178, 120, 104, 0.2f), 0.55 * std::exp(-std::pow((rho - 1.0) / 0.07, 2)) *
                                                   Smooth(3.0, 7.0, p.y()));
      }
      // Brows.
      if (p.z() > 20) {
        double best = 1e9, bt = 0;
        for (int s = 0; s <= 60; ++s) {
          const double t = s / 60.0;
          const Vector2d q = BrowPoint(t);
          const double dd = std::hypot(ax - q.x(), p.y() - q.y());
          if (dd < best) { best = dd; bt = t; }
        }
        const double hw = BrowThickness(bt) / 2;
        const double end_fade = Smooth(-0.02, 0.06, bt) * Smooth(1.02, 0.9, bt);
        c = Mix(c, brow, Smooth(hw + 0.7, hw - 0.7, best) * (0.35 + 0.65 * end_fade));
      }
      // Hair.
      c = Mix(c, hair, surface_.HairAmount(b.x(), b.y(), b.z()));
      // Nostrils: dark under the alae.
      c = Mix(c, nostril, 0.9 * Gauss2(ax, p.y(), 7.0, design_.y_nose_base + 2.2, 3.0, 1.6) *
                              (head.normals[v].y() < 0.3f));
      head.colors[v] = c;
      head.aux[v] = WrinkleRegion(p, head.normals[v]);
      // The lips' own region (Wrinkle::kLipPress): the vermilion's mask, the
      // coordinate its t (0 at the seam, 1 at the border).
      if (p.z() > 0 && lip_t_[v] < 1.3 && std::abs(lip_u_[v]) < 1.16)
        head.aux[v] = Vector3f(9.f, static_cast<float>(Smooth(1.25, 0.9, lip_t_[v]) *
                                                       Smooth(1.16, 0.95, std::abs(lip_u_[v]))),
                               static_cast<float>(lip_t_[v]));
    }
    // Lash line on the lid margins and the row above the upper margin.
    for (int j = 0; j < C; ++j) {
      const int s = SlitOf(i_e, j);
      if (s < 1) continue;
      head.colors[i_e * C + j] = lash;
      head.colors[LowerCopy(i_e, j)] = Mix(head.colors[LowerCopy(i_e, j)], lash, 0.7);
      head.colors[(i_e + 1) * C + j] = Mix(head.colors[(i_e + 1) * C + j], lash, 0.9);
      // A second, lighter row: the upper lashes read as a line at 640x480.
      if (i_e + 2 < R) {
        auto& c2 = head.colors[(i_e + 2) * C + j];
        c2 = Mix(c2, lash, 0.55);
      }
    }
    // The seam rows themselves (the lips' inner edges, seen when the mouth
    // opens): the inner, wet side of the lips, darker.
    for (int j = jm_a + 1; j < jm_b; ++j) {
      const Vector4f inner_c = Srgb(96, 40, 42, 0.4f);
      head.colors[i_m * C + j] = Mix(head.colors[i_m * C + j], inner_c, 0.7);
      auto& lc = head.colors[LowerCopy(i_m, j)];
      lc = Mix(lc, inner_c, 0.7);
    }
  }
}

// Stage 6: eyeballs, teeth, tongue and mouth cavity.
void AvatarBuilder::BuildRigidParts() {
  MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  const auto& P = head.positions;
  av_.eyeball_radius_ = static_cast<float>(design_.eyeball_r);
  av_.iris_radius_ = static_cast<float>(design_.iris_r);
  av_.eye_centre_[0] = surface_.eye_centre_l.cast<float>();
  av_.eye_centre_[1] = Vector3f(-surface_.eye_centre_l.x(), surface_.eye_centre_l.y(), surface_.eye_centre_l.z());
  for (int side = 0; side < 2; ++side) {
    // Eyeballs are built at the origin; their part transform places them.
    av_.parts_[static_cast<int>(side == 0 ? PartId::kEyeL : PartId::kEyeR)] =
        Ellipsoid(Vector3d::Zero(), Vector3d::Constant(design_.eyeball_r), 40, 48,
                  Srgb(245, 245, 245, 0.8f), true);
  }
  const double z_lip = P[Fdp("2.2")].z();
  const double ym = P[Fdp("2.2")].y();
  // The upper incisors' edges 1.8 mm below the seam and 8 mm behind the lip
  // front (fifth round: 0.6 mm and 9.5 mm, hidden behind the upper lip in
  // the open surprise mouth): a parted real mouth shows the upper teeth's
  // edges.
  const double z_teeth = z_lip - 8.0;
  av_.parts_[static_cast<int>(PartId::kUpperTeeth)] =
      TeethArch(ym + 9.5, ym - 1.8, z_teeth, 23.0, 15.0, 3.5, true);
  av_.parts_[static_cast<int>(PartId::kLowerTeeth)] =
      TeethArch(ym - 1.0, ym - 10.5, z_teeth - 2.0, 21.0, 14.0, 3.5, false);
  av_.parts_[static_cast<int>(PartId::kTongue)] =
      Ellipsoid(Vector3d(0, ym - 10.0, z_lip - 31), Vector3d(16, 5.0, 16), 16, 24,
                Srgb(190, 92, 96, 0.5f), false);
  {
    const Vector3d centre(0, ym - 3, z_lip - 33), axes(27, 15, 22.5);
    av_.cavity_centre_ = centre.cast<float>();
    av_.cavity_axes_ = axes.cast<float>();
    MeshPart m = Ellipsoid(centre, axes, 20, 28, Srgb(70, 22, 26, 0.05f), false);
    av_.parts_[static_cast<int>(PartId::kMouth)] = std::move(m);
  }
}

// Stage 7: the avatar's FAPU from its neutral FDPs.
Status AvatarBuilder::MeasureFapu() {
  MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  const auto& P = head.positions;
  {
    const Vector3f pupil_l = av_.eye_centre_[0] + Vector3f(0, 0, av_.eyeball_radius_);
    const Vector3f pupil_r = av_.eye_centre_[1] + Vector3f(0, 0, av_.eyeball_radius_);
    const double irisd0 = 0.5 * ((P[Fdp("3.1")].y() - P[Fdp("3.3")].y()) + (P[Fdp("3.2")].y() - P[Fdp("3.4")].y()));
    const double es0 = pupil_l.x() - pupil_r.x();
    const double ens0 = pupil_l.y() - P[Fdp("9.15")].y();
    const double mns0 = P[Fdp("9.15")].y() - P[Fdp("2.2")].y();
    const double mw0 = P[Fdp("8.3")].x() - P[Fdp("8.4")].x();
    auto f = Fapu::FromReferenceDistances(irisd0, es0, ens0, mns0, mw0);
    if (!f) return Error{"avatar FAPU: " + f.error().message};
    av_.fapu_ = *f;
  }
  return Status::Ok();
}

// Stage 8: the skin field nodes and weights (normalised, masked, compact IDW).
void AvatarBuilder::BuildSkinField() {
  const int C = grid_.columns;
  const int i_e = grid_.eye_row;
  MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  const auto& P = head.positions;
  const int nv = static_cast<int>(gv_.size());
  // Side classes for masks: 0 none, 1 mouth upper, 2 mouth lower, 3/4 left
  // eye upper/lower, 5/6 right eye upper/lower.
  struct NodeSpec { std::string name; int vertex; double radius; int cls; };
  std::vector<NodeSpec> ns;
  auto add = [&](const std::string& n, double r, int cls) { ns.push_back({n, Fdp(n), r, cls}); };
  for (auto n : {"2.2", "2.6", "2.7", "8.1", "8.5", "8.6"}) add(n, 22, 1);
  for (auto n : {"2.3", "2.8", "2.9", "8.2", "8.7", "8.8"}) add(n, 24, 2);
  for (auto n : {"2.4", "2.5", "8.3", "8.4"}) add(n, 20, 0);
  add("2.10", 26, 2);
  add("2.1", 24, 0);
  add("9.15", 12, 1);
  add("9.3", 16, 0);
  add("9.1", 12, 0);
  add("9.2", 12, 0);
  for (auto n : {"5.1", "5.2"}) add(n, 34, 0);
  for (auto n : {"5.3", "5.4"}) add(n, 26, 0);
  for (auto n : {"4.1", "4.2", "4.3", "4.4", "4.5", "4.6"}) add(n, 34, 0);
  // Lid margins pinned (the lid field moves them): centre, +-half, corners.
  for (int side = 0; side < 2; ++side) {
    const std::string up = side == 0 ? "3.1" : "3.2", lo = side == 0 ? "3.3" : "3.4";
    add(up, 7, 3 + 2 * side);
    add(lo, 7, 4 + 2 * side);
    for (double sx : {-0.55, 0.55}) {
      const double x = design_.eye_x + sx * design_.eye_half_width;
      int j = ColumnOfX(i_e, x);
      if (side == 1) j = grid_.MirrorColumn(j);
      ns.push_back({"_" + up + (sx < 0 ? "i" : "o"), i_e * C + j, 7, 3 + 2 * side});
      ns.push_back({"_" + lo + (sx < 0 ? "i" : "o"), LowerCopy(i_e, j), 7, 4 + 2 * side});
    }
  }
  for (auto n : {"3.7", "3.11", "3.8", "3.12"}) add(n, 7, 0);
  for (const NodeSpec& s : ns) av_.nodes_.push_back({s.name, s.vertex});

  auto compat = [&](int v, int cls) {
    switch (cls) {
      case 1: return Upperness(v, 0);
      case 2: return 1.0 - Upperness(v, 0);
      case 3: return Upperness(v, 1);
      case 4: return 1.0 - Upperness(v, 1);
      case 5: return Upperness(v, 2);
      case 6: return 1.0 - Upperness(v, 2);
      default: return 1.0;
    }
  };
  av_.skin_offsets_.assign(nv + 1, 0);
  std::vector<double> w(ns.size()), kk(ns.size());
  for (int v = 0; v < nv; ++v) {
    av_.skin_offsets_[v] = static_cast<std::uint32_t>(av_.skin_weights_.size());
    const Vector3f& p = P[v];
    int exact = -1;
    double sum = 0, env = 1.0;
    for (size_t n = 0; n < ns.size(); ++n) {
      w[n] = 0;
      const Vector3f& q = P[ns[n].vertex];
      const double dist = (p - q).norm();
      if (dist >= ns[n].radius) continue;
      const double c = compat(v, ns[n].cls);
      if (c <= 0) continue;
      if (ns[n].vertex == v) { exact = static_cast<int>(n); break; }
      const double k = Wendland(dist / ns[n].radius) * c;
      env *= (1.0 - k);
      w[n] = k / (dist * dist + 1e-9);
      sum += w[n];
    }
    if (exact >= 0) {
      av_.skin_weights_.push_back({static_cast<std::uint32_t>(exact), 1.f});
      continue;
    }
    if (sum <= 0) continue;
    const double envelope = 1.0 - env;
    for (size_t n = 0; n < ns.size(); ++n) {
      const double wn = w[n] / sum * envelope;
      if (wn > 1e-5) av_.skin_weights_.push_back({static_cast<std::uint32_t>(n), static_cast<float>(wn)});
    }
  }
  av_.skin_offsets_[nv] = static_cast<std::uint32_t>(av_.skin_weights_.size());
}

// Stage 9: the lid fields (F19-F22) and the eye regions.
void AvatarBuilder::BuildLidFields() {
  const int C = grid_.columns;
  const std::vector<double>& theta = grid_.theta;
  const std::vector<double>& phi = grid_.phi;
  const int i_e = grid_.eye_row, je_c = grid_.eye_centre, je_in = grid_.eye_inner, je_out = grid_.eye_outer;
  MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  const auto& P = head.positions;
  for (int side = 0; side < 2; ++side) {
    std::vector<int> cols;
    for (int j = je_in + 1; j < je_out; ++j) cols.push_back(side == 0 ? j : grid_.MirrorColumn(j));
    std::sort(cols.begin(), cols.end());  // right corner (x < 0) first
    for (size_t c = 0; c < cols.size(); ++c)
      av_.lid_pairs_[side].push_back({i_e * C + cols[c], LowerCopy(i_e, cols[c])});
    const double th_c = theta[je_c];
    const double pc = HeadSurface::EyeProfile(surface_.EyeS(th_c));
    for (size_t c = 0; c < cols.size(); ++c) {
      const int j = cols[c];
      const double s = surface_.EyeS(std::abs(theta[j]));
      const double prof = HeadSurface::EyeProfile(s) / pc;
      for (int up = 0; up < 2; ++up) {
        const double D = up ? 13.0 : 9.0;
        for (int k = 0; k < 30; ++k) {
          const int i = up ? i_e + k : i_e - k;
          const int v = (k == 0 && !up) ? LowerCopy(i_e, j) : i * C + j;
          const double dv = std::abs(phi[i] - surface_.phi_eye) * surface_.k_eye;
          if (dv >= D) break;
          const double g = std::pow(1.0 - dv / D, 2);
          av_.lid_weights_.push_back({static_cast<std::uint32_t>(v), static_cast<float>(prof * g),
                                     static_cast<float>(g), static_cast<std::uint16_t>(c), static_cast<std::uint8_t>(side),
                                     static_cast<std::uint8_t>(up)});
        }
      }
    }
    for (int v = 0; v < pole_; ++v) {
      if ((P[v] - av_.eye_centre_[side]).norm() < design_.eyeball_r + 9.0 && P[v].z() > av_.eye_centre_[side].z())
        av_.eye_region_[side].push_back(v);
    }
  }
}

// Stage 10: the lip collision falloff.
void AvatarBuilder::BuildLipFalloff() {
  const int C = grid_.columns;
  const std::vector<double>& phi = grid_.phi;
  const int i_m = grid_.mouth_row, jm_a = grid_.mouth_right, jm_b = grid_.mouth_left;
  for (int j = jm_a + 1; j < jm_b; ++j) {
    const int c = static_cast<int>(av_.lip_pairs_.size());
    av_.lip_pairs_.push_back({i_m * C + j, LowerCopy(i_m, j)});
    for (int up = 0; up < 2; ++up) {
      const double D = up ? 14.0 : 16.0;
      for (int k = 0; k < 40; ++k) {
        const int i = up ? i_m + k : i_m - k;
        const int v = (k == 0 && !up) ? LowerCopy(i_m, j) : i * C + j;
        const double dv = std::abs(phi[i] - surface_.phi_mouth) * surface_.k_mouth;
        if (dv >= D) break;
        const double g = std::pow(1.0 - dv / D, 2);
        av_.lip_falloff_.push_back({static_cast<std::uint32_t>(v), static_cast<float>(g),
                                   static_cast<std::uint16_t>(c), static_cast<std::uint8_t>(up)});
      }
    }
  }
}

// Stage 11: the jaw and head blends, and which skin node each FAP drives.
void AvatarBuilder::BuildJawAndHeadBlends() {
  MeshPart& head = av_.parts_[static_cast<int>(PartId::kHead)];
  const auto& P = head.positions;
  const int nv = static_cast<int>(gv_.size());
  av_.jaw_pivot_ = Vector3f(0.f, -24.f, -4.f);
  av_.head_pivot_ = Vector3f(0.f, -78.f, -28.f);  // 7.1: top of the spine
  av_.jaw_weight_.assign(nv, 0.f);
  av_.head_weight_.assign(nv, 1.f);
  const double y_lower_border = P[Fdp("8.2")].y();
  for (int v = 0; v < nv; ++v) {
    const Vector3f& p = P[v];
    const double ax = std::abs(p.x());
    // Jaw boundary: below the lower lip in the middle, rising behind the
    // mouth corners toward the condyles in front of the ears.
    const double ex = std::max(0.0, (ax - (design_.mouth_half_width + 3.0)) / 42.0);
    const double yb = y_lower_border - 3.0 + 48.0 * ex * ex;
    double wj = Smooth(yb, yb - 17.0, p.y());
    wj *= Smooth(-12.0, 22.0, p.z());          // nothing behind the jaw
    wj *= Smooth(-160.0, -128.0, p.y());       // the neck stays
    if (gv_[v].slit == 0 || v == pole_) wj = 0;  // the lips follow their own FAPs
    av_.jaw_weight_[v] = static_cast<float>(wj);
    av_.head_weight_[v] = static_cast<float>(Smooth(-185.0, -120.0, p.y()));
  }
  // Lip FDPs must not ride the jaw (checked, not assumed).
  for (auto n : {"2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "8.1", "8.2", "8.3",
                 "8.4", "8.5", "8.6", "8.7", "8.8"})
    av_.jaw_weight_[Fdp(n)] = 0.f;
  for (auto n : {"2.1", "2.10"}) av_.jaw_weight_[Fdp(n)] = 1.f;
  av_.fap_node_.fill(-1);
  for (int n = 3; n <= kFapCount; ++n) {
    for (size_t k = 0; k < av_.nodes_.size(); ++k)
      if (av_.nodes_[k].name == FapTable(n).fdp) av_.fap_node_[n] = static_cast<int>(k);
  }
  av_.fdp_vertices_.push_back({"3.5", -1});
  av_.fdp_vertices_.push_back({"3.6", -1});
  av_.fdp_vertices_.push_back({"7.1", -1});
}

}  // namespace padface::synth
