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

#include "padface/synth/avatar.h"

namespace padface::synth {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;
using Eigen::Vector4f;

constexpr double kPi = 3.14159265358979323846;

double Clamp01(double x) { return std::min(1.0, std::max(0.0, x)); }
// Smoothstep from a (0) to b (1); a > b allowed (decreasing).
double Smooth(double a, double b, double x) {
  const double t = Clamp01((x - a) / (b - a));
  return t * t * (3.0 - 2.0 * t);
}
double Gauss2(double x, double y, double cx, double cy, double sx, double sy) {
  const double dx = (x - cx) / sx, dy = (y - cy) / sy;
  return std::exp(-0.5 * (dx * dx + dy * dy));
}
// Polynomial smooth maximum with blend width k.
double SMax(double a, double b, double k) {
  const double h = Clamp01(0.5 + 0.5 * (a - b) / k);
  return b + (a - b) * h + k * h * (1.0 - h);
}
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

// Samples of [0, pi] (both included) with density `rho`, n + 1 points.
template <typename F>
std::vector<double> DensitySamples(double lo, double hi, int n, F rho) {
  const int fine = 20000;
  std::vector<double> cdf(fine + 1, 0.0);
  for (int i = 1; i <= fine; ++i) {
    const double x = lo + (hi - lo) * (i - 0.5) / fine;
    cdf[i] = cdf[i - 1] + rho(x);
  }
  std::vector<double> out(n + 1);
  int k = 0;
  for (int s = 0; s <= n; ++s) {
    const double target = cdf[fine] * s / n;
    while (k < fine && cdf[k + 1] < target) ++k;
    const double f = (cdf[k + 1] > cdf[k]) ? (target - cdf[k]) / (cdf[k + 1] - cdf[k]) : 0.0;
    out[s] = lo + (hi - lo) * (k + f) / fine;
  }
  out[0] = lo;
  out[n] = hi;
  return out;
}

// Design constants of the head (mm, head frame). Eye line y = 0.
struct Design {
  Vector3d centre{0.0, 8.0, -8.0};   // origin of the radial function
  double eye_x = 32.0;               // half ES0
  double eye_half_width = 12.0;      // eye opening, centre to corner
  double iris_r = 6.0;
  double eyeball_r = 13.0;
  double mouth_half_width = 24.0;    // inner corners; outer corners 2 mm further
  double y_mouth = -63.0;            // inner lip line
  double y_nose_base = -45.0;        // 9.15
  double upper_lip_h = 7.0;          // 2.2 to 8.1
  double lower_lip_h = 10.0;         // 2.3 to 8.2
};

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
  // Glabella (frown lines): vertical, between the inner brow ends.
  if (y > 6 && y < 26 && ax < 11) {
    const double m = Smooth(11, 7.5, ax) * Smooth(6, 11, y) * Smooth(26, 21, y);
    return Vector3f(2.f, static_cast<float>(m), static_cast<float>(ax));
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

class HeadSurface {
 public:
  explicit HeadSurface(const Design& d) : d_(d) {}

  // Layout-space slits (set once the grid is known).
  double phi_mouth = 0, k_mouth = 1, theta_mouth = 0;  // theta_mouth: inner corner
  double phi_eye = 0, k_eye = 1;
  double theta_eye_in = 0, theta_eye_out = 0, theta_eye_c = 0;  // left eye (theta > 0)
  Vector3d eye_centre_l{0, 0, 0};

  static Vector3d Dir(double th, double ph) {
    return Vector3d(std::cos(ph) * std::sin(th), std::sin(ph), std::cos(ph) * std::cos(th));
  }

  // Skull + neck radius along `dir` (no features).
  double BaseRadius(const Vector3d& dir) const {
    const double dx = dir.x(), dy = dir.y(), dz = dir.z();
    const double taper = 1.0 - 0.16 * Smooth(-0.15, -0.8, dy);  // jaw narrower than the skull
    const double a = 77.0 * taper;
    const double b = dy > 0 ? 118.0 : 117.0;
    const double c = dz > 0 ? 98.0 : 102.0;
    const double n = dz > 0 ? 2.5 : 2.1;   // flatter face, rounder back of the head
    const double m = 2.2;
    const double hz = std::pow(std::abs(dx / a), n) + std::pow(std::abs(dz / c), n);
    const double den = std::pow(std::pow(hz, m / n) + std::pow(std::abs(dy / b), m), 1.0 / m);
    double r = 1.0 / den;
    if (dy < 0) {  // neck: elliptic cylinder around the axis x = 0, z = -20
      const double ax = 57.0, az = 53.0, zn = -24.0;
      const double cz = d_.centre.z() - zn;
      const double A = (dx / ax) * (dx / ax) + (dz / az) * (dz / az);
      const double B = 2.0 * cz * dz / (az * az);
      const double C = (cz / az) * (cz / az) - 1.0;
      const double disc = B * B - 4.0 * A * C;
      if (A > 1e-12 && disc > 0) {
        double t = (-B + std::sqrt(disc)) / (2.0 * A);
        // Flare toward the shoulders below y = -150 (one fixed-point step).
        const double y = d_.centre.y() + t * dy;
        const double flare = 1.0 + 0.006 * std::max(0.0, -150.0 - y);
        t *= flare;
        r = SMax(r, t, 16.0);
      }
    }
    return r;
  }

  struct Eval {
    Vector3d p;        // final position
    Vector3d base;     // skull point (no features)
    double lip = 0;    // vermilion amount in [0, 1] (0.5 at the border: the 8.x FDPs)
    double lip_t = 9;  // lips: |dv| / lip height (0 at the seam, 1 at the border), else 9
    bool lip_upper = false;
    double mouth_u = 9, mouth_dv = 0;  // mouth-local layout coords
  };

  // side: +1 upper copy / ordinary, -1 lower copy of a slit vertex.
  Eval At(double th, double ph, int side, bool on_mouth_slit, bool on_eye_slit) const {
    Eval e;
    // Eye opening warp (both eyes by symmetry).
    const double ath = std::abs(th);
    double phw = ph;
    {
      const double s = EyeS(ath);
      if (std::abs(s) < 1.0) {
        const double P = EyeProfile(s);
        const double dv = (ph - phi_eye) * k_eye;  // mm above the slit row
        const bool upper = on_eye_slit ? side > 0 : dv > 0;
        const double D = 16.0;
        if (upper) {
          const double g = dv < D ? (1 - dv / D) * (1 - dv / D) : 0.0;
          phw = ph + d_.iris_r * P * g / k_eye;
        } else {
          const double g = -dv < D ? (1 + dv / D) * (1 + dv / D) : 0.0;
          phw = ph - d_.iris_r * P * g / k_eye;
        }
      }
    }
    const Vector3d dir = Dir(th, phw);
    const double r0 = BaseRadius(dir);
    e.base = d_.centre + r0 * dir;
    const double X = e.base.x(), Y = e.base.y(), Z = e.base.z();
    const double ax = std::abs(X);
    const double front = Smooth(0.0, 45.0, Z);
    double h = 0.0;
    // Forehead and brow ridge.
    h += 3.5 * std::exp(-std::pow((Y - 15.0) / 7.0, 2)) * Smooth(62, 40, ax) * front;
    // Eye sockets.
    h -= 11.0 * Gauss2(ax, Y, d_.eye_x, 0.5, 12.5, 9.5) * front;
    h -= 3.0 * Gauss2(ax, Y, d_.eye_x + 4, -10, 16, 8) * front;
    // Cheeks and cheekbones.
    h += 6.0 * Gauss2(ax, Y, 38, -30, 15, 14) * front;
    h += 3.5 * Gauss2(ax, Y, 50, -12, 11, 8) * front;
    // Temples flatter.
    h -= 3.0 * Gauss2(ax, Y, 62, 18, 8, 16) * front;
    // Nose: a ridge from the nasion to the tip, alae, round tip.
    {
      const double yb = d_.y_nose_base;
      const double tip_y = yb + 11.0;
      double prof = 0.0;  // height along the ridge
      if (Y > tip_y) {
        const double t = Clamp01((10.0 - Y) / (10.0 - tip_y));  // 0 at the nasion
        prof = 2.0 + 19.0 * std::pow(t, 1.35);
      } else {
        const double t = Clamp01((Y - (yb - 3.0)) / (tip_y - (yb - 3.0)));  // underside
        prof = 21.0 * std::pow(Smooth(0, 1, t), 0.8);
      }
      const double w = 5.5 + 4.5 * Clamp01((10.0 - Y) / (10.0 - tip_y));
      h += prof * std::exp(-std::pow(ax / w, 2.2)) * Smooth(16, 4, Y - 10.0 + 12) * front;
      h += 4.0 * Gauss2(ax, Y, 0, tip_y + 1.0, 5.5, 4.5) * front;     // round tip
      h += 8.0 * Gauss2(ax, Y, 12.5, yb + 4.0, 4.8, 4.2) * front;    // alae
      h += 2.5 * Gauss2(ax, Y, 0, yb + 1.5, 3.0, 3.0) * front;       // columella
    }
    // Muzzle over the teeth, philtrum, chin, mentolabial sulcus.
    h += 9.0 * Gauss2(X, Y, 0, d_.y_mouth - 2, 27, 18) * front;
    h += 0.8 * (Gauss2(ax, Y, 5.0, d_.y_mouth + 12, 1.8, 5) - Gauss2(ax, Y, 0, d_.y_mouth + 12, 2.2, 5)) * front;
    h -= 2.2 * Gauss2(X, Y, 0, d_.y_mouth - 19, 14, 3.5) * front;
    h += 19.0 * Gauss2(X, Y, 0, d_.y_mouth - 35, 17, 10) * front;   // chin
    h += 7.0 * Gauss2(X, Y, 0, d_.y_mouth - 22, 24, 9) * front;     // lower lip support
    h -= 1.5 * Gauss2(ax, Y, 29, d_.y_mouth - 1, 3.5, 4) * front;   // corner dimples
    // Lips (mouth-local layout coordinates: exact along the slit).
    {
      const double u = th / theta_mouth;  // +-1 at the inner corners
      const double dv = (ph - phi_mouth) * k_mouth;
      e.mouth_u = u;
      e.mouth_dv = dv;
      const bool upper = on_mouth_slit ? side > 0 : dv > 0;
      const double au = std::abs(u) * d_.mouth_half_width;  // mm from the midline
      const double taper = Smooth(1.12, 0.72, std::abs(u));
      if (taper > 0) {
        double height, amp;
        if (upper) {
          height = d_.upper_lip_h * std::sqrt(std::max(0.0, 1 - std::pow(std::abs(u), 2.2))) +
                   1.3 * std::exp(-std::pow((au - 6.5) / 4.0, 2)) -
                   1.1 * std::exp(-std::pow(au / 2.4, 2));
          amp = 3.4;
        } else {
          height = d_.lower_lip_h * std::pow(std::max(0.0, 1 - u * u), 0.55);
          amp = 4.6;
        }
        height = std::max(height, 1.0);
        const double t = std::abs(dv) / height;
        double f = 0.0;
        if (t < 1.0) {  // zero at the seam (both lips meet there) and at the border
          const double s0 = std::pow(std::sin(kPi * 0.15), 0.6);
          f = amp * (std::pow(std::sin(kPi * (0.15 + 0.85 * t)), 0.6) - s0 * (1 - t)) * (1 - 0.25 * t);
        }
        f += 0.5 * std::exp(-std::pow((t - 1.0) / 0.12, 2));            // white roll
        f -= 3.4 * std::pow(std::max(0.0, 1 - t / 0.32), 2);            // roll in at the seam
        h += f * taper * front;
        e.lip = taper > 0.2 ? Clamp01((1.08 - t) / 0.16) * Smooth(1.1, 0.9, std::abs(u)) : 0;
        e.lip_t = t;
        e.lip_upper = upper;
      }
    }
    // Front features are heights along +z (a height field over the skull),
    // so they do not shift the layout vertically; hair and ears are radial.
    double hr = 6.0 * HairAmount(X, Y, Z);
    {
      // Ears: a flat disc standing off the side of the head, with a hollow
      // concha and a raised helix rim (in the side plane: y and z).
      const double rho = EarRho(Y, Z);
      const double ear_side = Smooth(42, 60, ax);
      const double ear = 10.0 * Smooth(1.12, 0.9, rho) - 4.0 * std::exp(-std::pow((rho - 0.38) / 0.24, 2)) +
                         1.6 * std::exp(-std::pow((rho - 0.84) / 0.09, 2));
      hr += ear * ear_side;
    }
    Vector3d p = d_.centre + (r0 + hr) * dir + Vector3d(0, 0, h);
    // Lids: hug the eyeballs (a height field over the eyeball fronts).
    for (int sgn : {1, -1}) {
      const Vector3d ec(sgn * eye_centre_l.x(), eye_centre_l.y(), eye_centre_l.z());
      const double R = d_.eyeball_r + 1.0;
      const double dx = p.x() - ec.x(), dy = p.y() - ec.y();
      const double q = R * R - dx * dx - dy * dy;
      if (q > 0 && p.z() > ec.z() - 4.0) p.z() = SMax(p.z(), ec.z() + std::sqrt(q), 1.6);
    }
    e.p = p;
    return e;
  }

  // Elliptic radius in the side plane around the ear centre (1 at its rim).
  static double EarRho(double Y, double Z) {
    const double ey = (Y + 12.0) / 25.0, ez = (Z + 4.0) / 13.0;
    return std::sqrt(ey * ey + ez * ez);
  }

  double HairAmount(double X, double Y, double Z) const {
    // Hairline height as a function of depth: high on the forehead, above the
    // ears at the sides, low at the nape.
    const double front_line = 52.0 + 0.006 * X * X;
    const double side_line = 22.0;
    const double back_line = -48.0;
    // Blend the three levels smoothly with depth (no corner at Z = 40).
    const double wf = Smooth(30.0, 78.0, Z), wb = Smooth(15.0, -45.0, Z);
    const double line = front_line * wf + back_line * wb + side_line * (1.0 - wf - wb);
    const double clear_ear = 1.0 - Smooth(1.45, 1.1, EarRho(Y, Z)) * Smooth(40, 58, std::abs(X));
    return Smooth(line - 6.0, line + 7.0, Y) * clear_ear;
  }

  // Eye-local horizontal coordinate: -1 at the inner corner, +1 at the outer.
  double EyeS(double ath) const {
    if (ath <= theta_eye_c) return -(theta_eye_c - ath) / (theta_eye_c - theta_eye_in);
    return (ath - theta_eye_c) / (theta_eye_out - theta_eye_c);
  }
  static double EyeProfile(double s) { return std::pow(std::max(0.0, 1.0 - s * s), 0.62); }

 private:
  const Design& d_;
};

}  // namespace

class AvatarBuilder {
 public:
  static Expected<Avatar> Build(const AvatarOptions& o);
};

namespace {

struct GridVertex {
  int row = 0, col = 0;
  int side = 1;         // +1 original (upper side on slits), -1 lower copy
  int slit = -1;        // -1 none, 0 mouth, 1 left eye, 2 right eye
};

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

Expected<Avatar> AvatarBuilder::Build(const AvatarOptions& o) {
  if (o.columns < 96 || o.columns % 2 != 0 || o.columns > 2048)
    return Error{"AvatarOptions.columns must be even and in [96, 2048], got " +
                 std::to_string(o.columns)};
  if (o.rows < 80 || o.rows > 2048)
    return Error{"AvatarOptions.rows must be in [80, 2048], got " + std::to_string(o.rows)};
  if (!(o.eyeball_radius_mm >= 9 && o.eyeball_radius_mm <= 16))
    return Error{"AvatarOptions.eyeball_radius_mm must be in [9, 16]"};
  if (!(o.iris_radius_mm >= 3 && o.iris_radius_mm < o.eyeball_radius_mm * 0.6))
    return Error{"AvatarOptions.iris_radius_mm must be in [3, 0.6 x eyeball radius)"};
  if (!(o.eye_separation_mm >= 50 && o.eye_separation_mm <= 80))
    return Error{"AvatarOptions.eye_separation_mm must be in [50, 80]"};
  if (!(o.mouth_width_mm >= 36 && o.mouth_width_mm <= 64))
    return Error{"AvatarOptions.mouth_width_mm must be in [36, 64]"};

  Design d;
  d.eye_x = o.eye_separation_mm / 2;
  d.eyeball_r = o.eyeball_radius_mm;
  d.iris_r = o.iris_radius_mm;
  d.mouth_half_width = o.mouth_width_mm / 2 - 2.0;
  HeadSurface S(d);

  // ---- Grid layout ----------------------------------------------------------
  const int C = o.columns, half = C / 2, R = o.rows;
  const std::vector<double> th_pos = DensitySamples(0.0, kPi, half, [](double t) {
    return 1.0 + 3.0 * std::exp(-std::pow(t / 0.95, 2)) + 1.6 * std::exp(-std::pow((t - 1.55) / 0.3, 2));  // face, ears
  });
  std::vector<double> theta(C);
  for (int j = 0; j < C; ++j) {
    const int k = j - half;
    theta[j] = k >= 0 ? th_pos[k] : -th_pos[-k];
  }
  const double phi_bot = -84.0 * kPi / 180, phi_top = 87.0 * kPi / 180;
  std::vector<double> phi = DensitySamples(phi_bot, phi_top, R - 1, [](double p) {
    const double deg = p * 180 / kPi;
    return 1.0 + 3.8 * Smooth(-66, -56, deg) * Smooth(26, 16, deg) +
           1.2 * std::exp(-std::pow((deg + 36) / 6.0, 2));  // extra rows at the lips
  });
  auto mirror_col = [&](int j) { return (2 * half - j) % C; };

  // Pick slit rows / columns from the skull surface (features do not move
  // the layout). Mouth row: skull y nearest the design mouth line at theta 0.
  auto base_at = [&](double th, double ph) {
    return Vector3d(d.centre + S.BaseRadius(HeadSurface::Dir(th, ph)) * HeadSurface::Dir(th, ph));
  };
  auto nearest_row = [&](double th, double y) {
    int best = 0;
    double bd = 1e9;
    for (int i = 0; i < R; ++i) {
      const Vector3d p = base_at(th, phi[i]);
      if (p.z() < 0) continue;
      if (std::abs(p.y() - y) < bd) { bd = std::abs(p.y() - y); best = i; }
    }
    return best;
  };
  auto nearest_col = [&](int row, double x) {  // among front columns with theta >= 0
    int best = half;
    double bd = 1e9;
    for (int j = half; j < C; ++j) {
      const Vector3d p = base_at(theta[j], phi[row]);
      if (p.z() < 0) continue;
      if (std::abs(p.x() - x) < bd) { bd = std::abs(p.x() - x); best = j; }
    }
    return best;
  };
  const int i_m = nearest_row(0.0, d.y_mouth);
  const int jm_b = nearest_col(i_m, d.mouth_half_width);  // left inner corner (2.4)
  const int jm_a = mirror_col(jm_b);                      // right inner corner (2.5)
  S.phi_mouth = phi[i_m];
  S.theta_mouth = theta[jm_b];
  S.k_mouth = (base_at(0, phi[i_m + 1]).y() - base_at(0, phi[i_m - 1]).y()) /
              (phi[i_m + 1] - phi[i_m - 1]);
  // Eyes: the column nearest the eye centre, then the row of y = 0 there.
  int je_c = half;
  {
    double bd = 1e9;
    for (int j = half; j < C; ++j) {
      const Vector3d p = base_at(theta[j], 0.0);
      if (p.z() < 0) continue;
      if (std::abs(p.x() - d.eye_x) < bd) { bd = std::abs(p.x() - d.eye_x); je_c = j; }
    }
  }
  const int i_e = nearest_row(theta[je_c], 0.0);
  const int je_in = nearest_col(i_e, d.eye_x - d.eye_half_width);
  const int je_out = nearest_col(i_e, d.eye_x + d.eye_half_width);
  S.phi_eye = phi[i_e];
  S.theta_eye_c = theta[je_c];
  S.theta_eye_in = theta[je_in];
  S.theta_eye_out = theta[je_out];
  S.k_eye = (base_at(theta[je_c], phi[i_e + 1]).y() - base_at(theta[je_c], phi[i_e - 1]).y()) /
            (phi[i_e + 1] - phi[i_e - 1]);
  {
    // Eyeball centre: behind the skull surface at the eye, so that the
    // eyeball's front sits a little behind the brow and cheek.
    const Vector3d b = base_at(theta[je_c], phi[i_e]);
    S.eye_centre_l = Vector3d(d.eye_x, 0.0, b.z() - d.eyeball_r - 1.0);
  }

  // ---- Head vertices --------------------------------------------------------
  std::vector<GridVertex> gv;
  gv.reserve(R * C + 200);
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j) gv.push_back({i, j, 1, -1});
  const int pole = static_cast<int>(gv.size());
  gv.push_back({R, 0, 1, -1});
  auto in_open = [](int j, int a, int b) { return j > a && j < b; };
  std::map<std::pair<int, int>, int> lower_copy;  // (row, col) -> copy index
  auto slit_of = [&](int i, int j) -> int {
    if (i == i_m && in_open(j, jm_a, jm_b)) return 0;
    if (i == i_e && in_open(j, je_in, je_out)) return 1;
    if (i == i_e && in_open(j, mirror_col(je_out), mirror_col(je_in))) return 2;
    return -1;
  };
  for (int i : {i_m, i_e}) {
    for (int j = 0; j < C; ++j) {
      const int s = slit_of(i, j);
      if (s < 0) continue;
      gv[i * C + j].slit = s;
      lower_copy[{i, j}] = static_cast<int>(gv.size());
      gv.push_back({i, j, -1, s});
    }
  }
  const int nv = static_cast<int>(gv.size());

  Avatar av;
  MeshPart& head = av.parts_[static_cast<int>(PartId::kHead)];
  head.positions.resize(nv);
  head.colors.resize(nv);
  head.aux.assign(nv, Vector3f::Zero());
  std::vector<double> lip_amount(nv, 0.0);
  std::vector<double> lip_t(nv, 9.0), lip_u(nv, 9.0);
  std::vector<char> lip_upper(nv, 0);
  std::vector<Vector3d> base(nv);
  for (int v = 0; v < nv; ++v) {
    const GridVertex& g = gv[v];
    HeadSurface::Eval e;
    if (v == pole) {
      e.p = d.centre + S.BaseRadius(Vector3d(0, 1, 0)) * Vector3d(0, 1, 0) +
            Vector3d(0, 6.0 * S.HairAmount(0, 200, 0), 0);
      e.base = e.p;
    } else {
      e = S.At(theta[g.col], phi[g.row], g.side, g.slit == 0, g.slit == 1 || g.slit == 2);
    }
    head.positions[v] = e.p.cast<float>();
    base[v] = e.base;
    lip_amount[v] = e.lip;
    lip_t[v] = e.lip_t;
    lip_u[v] = e.mouth_u;
    lip_upper[v] = e.lip_upper;
  }
  // Triangles.
  auto vid = [&](int i, int j, bool lower_side) {
    j = (j + C) % C;
    if (lower_side) {
      auto it = lower_copy.find({i, j});
      if (it != lower_copy.end()) return it->second;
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
                                             static_cast<std::uint32_t>(pole)});
  }
  ComputeNormals(head.positions, head.indices, &head.normals);

  // Mirror map.
  av.mirror_.resize(nv);
  for (int v = 0; v < nv; ++v) {
    const GridVertex& g = gv[v];
    if (v == pole) { av.mirror_[v] = v; continue; }
    const int mj = mirror_col(g.col);
    av.mirror_[v] = g.side > 0 ? g.row * C + mj : lower_copy.at({g.row, mj});
  }

  // ---- FDPs and landmarks ---------------------------------------------------
  const auto& P = head.positions;
  auto fdp = [&](const std::string& name, int v) { av.fdp_vertices_.push_back({name, v}); };
  auto mirror_name = [](const std::string& n) {
    // Left FDP name -> right FDP name, by the MPEG-4 numbering.
    static const std::map<std::string, std::string> m = {
        {"2.4", "2.5"}, {"2.6", "2.7"}, {"2.8", "2.9"}, {"3.1", "3.2"}, {"3.3", "3.4"},
        {"3.7", "3.12"}, {"3.11", "3.8"}, {"4.1", "4.2"}, {"4.3", "4.4"}, {"4.5", "4.6"},
        {"5.1", "5.2"}, {"5.3", "5.4"}, {"8.3", "8.4"}, {"8.5", "8.6"}, {"8.7", "8.8"},
        {"9.1", "9.2"}};
    return m.at(n);
  };
  auto fdp_pair = [&](const std::string& left, int v) {
    fdp(left, v);
    fdp(mirror_name(left), av.mirror_[v]);
  };
  // Nearest front vertex (normal toward +z) to (x, y) among originals.
  auto nearest_front = [&](double x, double y) {
    int best = 0;
    double bd = 1e18;
    for (int v = 0; v < pole; ++v) {
      if (P[v].z() < 25 || head.normals[v].z() < 0.15f) continue;
      const double dd = std::pow(P[v].x() - x, 2) + std::pow(P[v].y() - y, 2);
      if (dd < bd) { bd = dd; best = v; }
    }
    return best;
  };
  auto col_of_x = [&](int row, double x) {  // column at row with vertex x nearest
    int best = half;
    double bd = 1e9;
    for (int j = half; j < C; ++j) {
      if (P[row * C + j].z() < 0) continue;
      const double dd = std::abs(P[row * C + j].x() - x);
      if (dd < bd) { bd = dd; best = j; }
    }
    return best;
  };
  // Mouth.
  const int jm_c = half;
  const int jm_q = col_of_x(i_m, 12.0);  // quarter column (2.6/2.8)
  fdp("2.2", i_m * C + jm_c);
  fdp("2.3", lower_copy.at({i_m, jm_c}));
  fdp_pair("2.4", i_m * C + jm_b);
  fdp_pair("2.6", i_m * C + jm_q);
  fdp_pair("2.8", lower_copy.at({i_m, jm_q}));
  auto border_row = [&](int col, bool upper) {
    // Row of the vermilion border in column `col` (the lip amount crosses 0.5).
    int best = i_m;
    for (int k = 1; k < 20; ++k) {
      const int i = upper ? i_m + k : i_m - k;
      const int v = i * C + col;
      if (lip_amount[v] >= 0.5) best = i; else break;
    }
    return best;
  };
  fdp("8.1", border_row(jm_c, true) * C + jm_c);
  fdp("8.2", border_row(jm_c, false) * C + jm_c);
  fdp_pair("8.5", border_row(jm_q, true) * C + jm_q);
  fdp_pair("8.7", border_row(jm_q, false) * C + jm_q);
  const int jm_o = col_of_x(i_m, d.mouth_half_width + 2.0);
  fdp_pair("8.3", i_m * C + jm_o);
  // Chin: 2.1 is the bottom of the frontal chin outline (walking down the
  // midline from the mouth, the first vertex whose normal turns away from
  // the viewer); 2.10 is the chin boss.
  {
    int chin = 0;
    for (int i = i_m - 1; i > 0; --i) {
      const int v = i * C + jm_c;
      chin = v;
      if (head.normals[v].z() < 0.45f && head.normals[v].y() < 0 && head.positions[v].y() < d.y_mouth - 28) break;
    }
    fdp("2.1", chin);
    int boss = 0;
    double bd = 1e9;
    for (int i = 0; i < R; ++i) {
      const int v = i * C + jm_c;
      if (P[v].z() > 40 && std::abs(P[v].y() - (d.y_mouth - 26)) < bd) {
        bd = std::abs(P[v].y() - (d.y_mouth - 26));
        boss = v;
      }
    }
    fdp("2.10", boss);
  }
  // Eyes (left eye: theta > 0).
  fdp_pair("3.1", i_e * C + je_c);
  fdp_pair("3.3", lower_copy.at({i_e, je_c}));
  fdp_pair("3.7", i_e * C + je_out);
  fdp_pair("3.11", i_e * C + je_in);
  // Brows: a quadratic curve inner (14, 14) - top (31, 21.5) - outer (52, 14.5),
  // close over the eye as on a relaxed real face (higher brows read as a
  // brow raise, i.e. surprise, at rest).
  auto brow_pt = [](double t) {
    const Vector2d a(14, 14.5), b(30, 24.5), c(53, 13.5);  // control points
    return Vector2d((1 - t) * (1 - t) * a + 2 * (1 - t) * t * b + t * t * c);
  };
  auto brow_thick = [](double t) { return 9.0 - 4.5 * t; };
  {
    const Vector2d p1 = brow_pt(0.0), p3 = brow_pt(0.45), p5 = brow_pt(1.0);
    fdp_pair("4.1", nearest_front(p1.x() + 1.0, p1.y()));
    fdp_pair("4.3", nearest_front(p3.x(), p3.y()));
    fdp_pair("4.5", nearest_front(p5.x() - 1.0, p5.y()));
  }
  fdp_pair("5.1", nearest_front(40, -36));
  fdp_pair("5.3", nearest_front(47, -14));
  // Nose.
  {
    int tip = 0;
    double zmax = -1e9;
    for (int i = 0; i < R; ++i) {
      const int v = i * C + jm_c;
      if (P[v].y() < -20 && P[v].y() > d.y_nose_base && P[v].z() > zmax) { zmax = P[v].z(); tip = v; }
    }
    fdp("9.3", tip);
    int sn = 0;
    double bd = 1e9;
    for (int i = 0; i < R; ++i) {
      const int v = i * C + jm_c;
      if (P[v].z() > 40 && std::abs(P[v].y() - d.y_nose_base) < bd) {
        bd = std::abs(P[v].y() - d.y_nose_base);
        sn = v;
      }
    }
    fdp("9.15", sn);
    fdp_pair("9.1", nearest_front(16.5, d.y_nose_base + 4.0));
  }
  auto F = [&](const std::string& n) {
    for (auto& [name, v] : av.fdp_vertices_)
      if (name == n) return v;
    PADFACE_CHECK(false, "unknown FDP in builder");
    return 0;
  };

  // Landmarks.
  auto single = [](int v) { LandmarkAnchor a; a.vertex = {v, v}; return a; };
  auto& L = av.landmarks_;
  {
    // Jaw contour 0-16: the frontal outline of the face below the eye line,
    // sampled in polar bins around (0, cy), points at equal arc length from
    // the eye-line level (0 / 16) to the chin bottom (8 = FDP 2.1).
    const double cy = -30.0;
    const double ychin = P[F("2.1")].y();
    const int bins = 116;  // 1 degree each, from 156 (up-left) to 272 degrees
    std::vector<int> far_v(bins, -1);
    std::vector<double> far_r(bins, -1);
    for (int v = 0; v < pole; ++v) {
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
    outline.push_back(F("2.1"));
    std::vector<double> arc(outline.size(), 0.0);
    for (size_t i = 1; i < outline.size(); ++i)
      arc[i] = arc[i - 1] + std::hypot(P[outline[i]].x() - P[outline[i - 1]].x(),
                                       P[outline[i]].y() - P[outline[i - 1]].y());
    for (int k = 0; k <= 8; ++k) {
      const double target = arc.back() * k / 8.0;
      size_t i = 0;
      while (i + 1 < arc.size() && arc[i] < target) ++i;
      const int v = k == 8 ? F("2.1") : outline[i];
      L[k] = single(v);
      L[16 - k] = single(av.mirror_[v]);
    }
    // Brows: right 17 (outer) .. 21 (inner); left 22 (inner) .. 26 (outer).
    const double ts[5] = {0.0, 0.22, 0.45, 0.72, 1.0};
    for (int k = 0; k < 5; ++k) {
      const Vector2d p = brow_pt(ts[k]);
      int v = nearest_front(p.x() + (k == 0 ? 1.0 : (k == 4 ? -1.0 : 0.0)), p.y());
      if (k == 0) v = F("4.1");
      if (k == 2) v = F("4.3");
      if (k == 4) v = F("4.5");
      L[22 + k] = single(v);
      L[21 - k] = single(av.mirror_[v]);
    }
    // Nose bridge 27-30, lower nose 31-35.
    L[27] = single(nearest_front(0, 4));
    L[28] = single(nearest_front(0, -7));
    L[29] = single(nearest_front(0, -18));
    L[30] = single(F("9.3"));
    L[35] = single(F("9.1"));
    L[31] = single(F("9.2"));
    L[33] = single(F("9.15"));
    L[34] = single(nearest_front(7.5, d.y_nose_base + 1.0));
    L[32] = single(av.mirror_[L[34].vertex[0]]);
    // Eyes: left 42 inner, 43-44 upper, 45 outer, 46-47 lower.
    const int jl1 = col_of_x(i_e, d.eye_x - d.eye_half_width / 3);
    const int jl2 = col_of_x(i_e, d.eye_x + d.eye_half_width / 3);
    L[42] = single(F("3.11"));
    L[43] = single(i_e * C + jl1);
    L[44] = single(i_e * C + jl2);
    L[45] = single(F("3.7"));
    L[46] = single(lower_copy.at({i_e, jl2}));
    L[47] = single(lower_copy.at({i_e, jl1}));
    // Right eye: 36 outer, 37-38 upper, 39 inner, 40-41 lower (mirrors).
    L[36] = single(av.mirror_[L[45].vertex[0]]);
    L[37] = single(av.mirror_[L[44].vertex[0]]);
    L[38] = single(av.mirror_[L[43].vertex[0]]);
    L[39] = single(av.mirror_[L[42].vertex[0]]);
    L[40] = single(av.mirror_[L[47].vertex[0]]);
    L[41] = single(av.mirror_[L[46].vertex[0]]);
    // Outer lip: 48 right corner .. 54 left corner, 55-59 lower left..right.
    const int j16 = col_of_x(i_m, 16.5), j6 = col_of_x(i_m, 6.5), j8 = col_of_x(i_m, 8.0);
    L[54] = single(F("8.3"));
    L[53] = single(border_row(j16, true) * C + j16);
    L[52] = single(border_row(j6, true) * C + j6);
    L[51] = single(F("8.1"));
    L[50] = single(av.mirror_[L[52].vertex[0]]);
    L[49] = single(av.mirror_[L[53].vertex[0]]);
    L[48] = single(F("8.4"));
    L[55] = single(border_row(j16, false) * C + j16);
    L[56] = single(border_row(j8, false) * C + j8);
    L[57] = single(F("8.2"));
    L[58] = single(av.mirror_[L[56].vertex[0]]);
    L[59] = single(av.mirror_[L[55].vertex[0]]);
    // Inner lip 60-67.
    L[60] = single(F("2.5"));
    L[61] = single(F("2.7"));
    L[62] = single(F("2.2"));
    L[63] = single(F("2.6"));
    L[64] = single(F("2.4"));
    L[65] = single(F("2.8"));
    L[66] = single(F("2.3"));
    L[67] = single(F("2.9"));
  }

  // ---- Colours --------------------------------------------------------------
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
    const double y_chin = P[F("2.1")].y();
    const Vector4f nostril = Srgb(92, 52, 44, 0.05f);
    const Vector4f blush = Srgb(236, 160, 146, 0.22f);
    for (int v = 0; v < nv; ++v) {
      const Vector3d& b = base[v];
      const Vector3f& p = P[v];
      const double ax = std::abs(p.x());
      Vector4f c = skin;
      c = Mix(c, blush, 0.55 * Gauss2(ax, p.y(), 42, -30, 10, 8) * (p.z() > 0));
      c = Mix(c, Srgb(226, 170, 150, 0.2f), 0.5 * Gauss2(ax, p.y(), d.eye_x, 6, 11, 5) * (p.z() > 0));
      // Soft occlusion where real faces are darker: the eye sockets, the
      // sides of the nose, under the lower lip and the mouth corners.
      if (p.z() > 0) {
        c = Mix(c, shadow, 0.45 * Gauss2(ax, p.y(), d.eye_x - 3.0, 6.0, 15, 6) +
                               0.30 * Gauss2(ax, p.y(), 12.0, -18.0, 4.5, 14) +
                               0.35 * Gauss2(ax, p.y(), 0.0, d.y_mouth - 15.0, 16, 3.5) +
                               0.25 * Gauss2(ax, p.y(), d.mouth_half_width + 4.0, d.y_mouth, 4.0, 5.0));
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
      if (p.z() > 0 && lip_t[v] < 2.0) {
        const double t = lip_t[v], au = std::abs(lip_u[v]);
        const double across = Smooth(1.16, 0.78, t);       // graded border
        const double along = Smooth(1.12, 0.86, au);       // toward the corners
        const Vector4f lip_c = lip_upper[v] ? upper_lip : lower_lip;
        c = Mix(c, lip_c, across * along);
        if (!lip_upper[v])
          c = Mix(c, lip_highlight,
                  0.7 * std::exp(-std::pow((t - 0.42) / 0.2, 2)) * Smooth(0.75, 0.2, au));
        // The seam: dark within ~0.8 mm of the line, out past the inner
        // corners to the outer ones (u ~1.08).
        const double seam = std::pow(Clamp01(1.0 - t / 0.14), 1.5) * Smooth(1.16, 1.0, au);
        c = Mix(c, seam_c, 0.85 * seam);
      }
      // The commissures: a small shadow at each outer corner.
      if (p.z() > 0)
        c = Mix(c, corner_c, 0.55 * Gauss2(ax, p.y(), d.mouth_half_width + 2.0, d.y_mouth, 2.6, 2.0));
      // Upper-lid crease: a soft darker arc above the upper lid.
      if (p.z() > 40 && p.y() > 3.0) {
        const double rho = std::hypot((ax - d.eye_x) / 14.5, (p.y() - 0.5) / 10.0);
        c = Mix(c, Srgb(178, 120, 104, 0.2f), 0.55 * std::exp(-std::pow((rho - 1.0) / 0.07, 2)) *
                                                   Smooth(3.0, 7.0, p.y()));
      }
      // Brows.
      if (p.z() > 20) {
        double best = 1e9, bt = 0;
        for (int s = 0; s <= 60; ++s) {
          const double t = s / 60.0;
          const Vector2d q = brow_pt(t);
          const double dd = std::hypot(ax - q.x(), p.y() - q.y());
          if (dd < best) { best = dd; bt = t; }
        }
        const double hw = brow_thick(bt) / 2;
        const double end_fade = Smooth(-0.02, 0.06, bt) * Smooth(1.02, 0.9, bt);
        c = Mix(c, brow, Smooth(hw + 0.7, hw - 0.7, best) * (0.35 + 0.65 * end_fade));
      }
      // Hair.
      c = Mix(c, hair, S.HairAmount(b.x(), b.y(), b.z()));
      // Nostrils: dark under the alae.
      c = Mix(c, nostril, 0.9 * Gauss2(ax, p.y(), 7.0, d.y_nose_base + 2.2, 3.0, 1.6) *
                              (head.normals[v].y() < 0.3f));
      head.colors[v] = c;
      head.aux[v] = WrinkleRegion(p, head.normals[v]);
      // The lips' own region (Wrinkle::kLipPress): the vermilion's mask, the
      // coordinate its t (0 at the seam, 1 at the border).
      if (p.z() > 0 && lip_t[v] < 1.3 && std::abs(lip_u[v]) < 1.16)
        head.aux[v] = Vector3f(9.f, static_cast<float>(Smooth(1.25, 0.9, lip_t[v]) *
                                                       Smooth(1.16, 0.95, std::abs(lip_u[v]))),
                               static_cast<float>(lip_t[v]));
    }
    // Lash line on the lid margins and the row above the upper margin.
    for (int j = 0; j < C; ++j) {
      const int s = slit_of(i_e, j);
      if (s < 1) continue;
      head.colors[i_e * C + j] = lash;
      head.colors[lower_copy.at({i_e, j})] = Mix(head.colors[lower_copy.at({i_e, j})], lash, 0.7);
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
      auto& lc = head.colors[lower_copy.at({i_m, j})];
      lc = Mix(lc, inner_c, 0.7);
    }
  }

  // ---- Rigid parts ----------------------------------------------------------
  av.eyeball_radius_ = static_cast<float>(d.eyeball_r);
  av.iris_radius_ = static_cast<float>(d.iris_r);
  av.eye_centre_[0] = S.eye_centre_l.cast<float>();
  av.eye_centre_[1] = Vector3f(-S.eye_centre_l.x(), S.eye_centre_l.y(), S.eye_centre_l.z());
  for (int side = 0; side < 2; ++side) {
    // Eyeballs are built at the origin; their part transform places them.
    av.parts_[static_cast<int>(side == 0 ? PartId::kEyeL : PartId::kEyeR)] =
        Ellipsoid(Vector3d::Zero(), Vector3d::Constant(d.eyeball_r), 40, 48,
                  Srgb(245, 245, 245, 0.8f), true);
  }
  const double z_lip = P[F("2.2")].z();
  const double ym = P[F("2.2")].y();
  // The upper incisors' edges 1.8 mm below the seam and 8 mm behind the lip
  // front (fifth round: 0.6 mm and 9.5 mm, hidden behind the upper lip in
  // the open surprise mouth): a parted real mouth shows the upper teeth's
  // edges.
  const double z_teeth = z_lip - 8.0;
  av.parts_[static_cast<int>(PartId::kUpperTeeth)] =
      TeethArch(ym + 9.5, ym - 1.8, z_teeth, 23.0, 15.0, 3.5, true);
  av.parts_[static_cast<int>(PartId::kLowerTeeth)] =
      TeethArch(ym - 1.0, ym - 10.5, z_teeth - 2.0, 21.0, 14.0, 3.5, false);
  av.parts_[static_cast<int>(PartId::kTongue)] =
      Ellipsoid(Vector3d(0, ym - 10.0, z_lip - 31), Vector3d(16, 5.0, 16), 16, 24,
                Srgb(190, 92, 96, 0.5f), false);
  {
    MeshPart m = Ellipsoid(Vector3d(0, ym - 3, z_lip - 33), Vector3d(27, 15, 22.5), 20, 28,
                           Srgb(70, 22, 26, 0.05f), false);
    av.parts_[static_cast<int>(PartId::kMouth)] = std::move(m);
  }

  // ---- FAPU -----------------------------------------------------------------
  {
    const Vector3f pupil_l = av.eye_centre_[0] + Vector3f(0, 0, av.eyeball_radius_);
    const Vector3f pupil_r = av.eye_centre_[1] + Vector3f(0, 0, av.eyeball_radius_);
    const double irisd0 = 0.5 * ((P[F("3.1")].y() - P[F("3.3")].y()) + (P[F("3.2")].y() - P[F("3.4")].y()));
    const double es0 = pupil_l.x() - pupil_r.x();
    const double ens0 = pupil_l.y() - P[F("9.15")].y();
    const double mns0 = P[F("9.15")].y() - P[F("2.2")].y();
    const double mw0 = P[F("8.3")].x() - P[F("8.4")].x();
    auto f = Fapu::FromReferenceDistances(irisd0, es0, ens0, mns0, mw0);
    if (!f) return Error{"avatar FAPU: " + f.error().message};
    av.fapu_ = *f;
  }

  // ---- Skin field nodes and weights (normalised, masked, compact IDW) -------
  // Side classes for masks: 0 none, 1 mouth upper, 2 mouth lower, 3/4 left
  // eye upper/lower, 5/6 right eye upper/lower.
  struct NodeSpec { std::string name; int vertex; double radius; int cls; };
  std::vector<NodeSpec> ns;
  auto add = [&](const std::string& n, double r, int cls) { ns.push_back({n, F(n), r, cls}); };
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
      const double x = d.eye_x + sx * d.eye_half_width;
      int j = col_of_x(i_e, x);
      if (side == 1) j = mirror_col(j);
      ns.push_back({"_" + up + (sx < 0 ? "i" : "o"), i_e * C + j, 7, 3 + 2 * side});
      ns.push_back({"_" + lo + (sx < 0 ? "i" : "o"), lower_copy.at({i_e, j}), 7, 4 + 2 * side});
    }
  }
  for (auto n : {"3.7", "3.11", "3.8", "3.12"}) add(n, 7, 0);
  for (const NodeSpec& s : ns) av.nodes_.push_back({s.name, s.vertex});

  // Upper-ness of vertex v with respect to a slit (1 above, 0 below, a fan
  // beyond the corners).
  auto upperness = [&](int v, int slit) {
    const GridVertex& g = gv[v];
    if (v == pole) return 1.0;
    if (g.slit == slit) return g.side > 0 ? 1.0 : 0.0;
    double dphi, e;
    if (slit == 0) {
      dphi = (phi[g.row] - S.phi_mouth) * S.k_mouth;
      e = (std::abs(theta[g.col]) - S.theta_mouth) * 95.0;
    } else {
      const double th = slit == 1 ? theta[g.col] : -theta[g.col];
      dphi = (phi[g.row] - S.phi_eye) * S.k_eye;
      const double s = S.EyeS(th);
      e = (std::abs(s) - 1.0) * d.eye_half_width;
      if (th < 0) e = 50.0;  // the other side of the head
    }
    if (e > 0 && std::abs(dphi) < 1e-9) return 0.5;
    return Clamp01(0.5 + std::atan2(dphi, e) / kPi);
  };
  auto compat = [&](int v, int cls) {
    switch (cls) {
      case 1: return upperness(v, 0);
      case 2: return 1.0 - upperness(v, 0);
      case 3: return upperness(v, 1);
      case 4: return 1.0 - upperness(v, 1);
      case 5: return upperness(v, 2);
      case 6: return 1.0 - upperness(v, 2);
      default: return 1.0;
    }
  };
  av.skin_offsets_.assign(nv + 1, 0);
  std::vector<double> w(ns.size()), kk(ns.size());
  for (int v = 0; v < nv; ++v) {
    av.skin_offsets_[v] = static_cast<std::uint32_t>(av.skin_weights_.size());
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
      av.skin_weights_.push_back({static_cast<std::uint32_t>(exact), 1.f});
      continue;
    }
    if (sum <= 0) continue;
    const double envelope = 1.0 - env;
    for (size_t n = 0; n < ns.size(); ++n) {
      const double wn = w[n] / sum * envelope;
      if (wn > 1e-5) av.skin_weights_.push_back({static_cast<std::uint32_t>(n), static_cast<float>(wn)});
    }
  }
  av.skin_offsets_[nv] = static_cast<std::uint32_t>(av.skin_weights_.size());

  // ---- Lid fields -------------------------------------------------------------
  for (int side = 0; side < 2; ++side) {
    std::vector<int> cols;
    for (int j = je_in + 1; j < je_out; ++j) cols.push_back(side == 0 ? j : mirror_col(j));
    std::sort(cols.begin(), cols.end());  // right corner (x < 0) first
    for (size_t c = 0; c < cols.size(); ++c)
      av.lid_pairs_[side].push_back({i_e * C + cols[c], lower_copy.at({i_e, cols[c]})});
    const double th_c = theta[je_c];
    const double pc = HeadSurface::EyeProfile(S.EyeS(th_c));
    for (size_t c = 0; c < cols.size(); ++c) {
      const int j = cols[c];
      const double s = S.EyeS(std::abs(theta[j]));
      const double prof = HeadSurface::EyeProfile(s) / pc;
      for (int up = 0; up < 2; ++up) {
        const double D = up ? 13.0 : 9.0;
        for (int k = 0; k < 30; ++k) {
          const int i = up ? i_e + k : i_e - k;
          const int v = (k == 0 && !up) ? lower_copy.at({i_e, j}) : i * C + j;
          const double dv = std::abs(phi[i] - S.phi_eye) * S.k_eye;
          if (dv >= D) break;
          const double g = std::pow(1.0 - dv / D, 2);
          av.lid_weights_.push_back({static_cast<std::uint32_t>(v), static_cast<float>(prof * g),
                                     static_cast<float>(g), static_cast<std::uint16_t>(c), static_cast<std::uint8_t>(side),
                                     static_cast<std::uint8_t>(up)});
        }
      }
    }
    for (int v = 0; v < pole; ++v) {
      if ((P[v] - av.eye_centre_[side]).norm() < d.eyeball_r + 9.0 && P[v].z() > av.eye_centre_[side].z())
        av.eye_region_[side].push_back(v);
    }
  }

  // ---- Lip collision falloff ---------------------------------------------------
  for (int j = jm_a + 1; j < jm_b; ++j) {
    const int c = static_cast<int>(av.lip_pairs_.size());
    av.lip_pairs_.push_back({i_m * C + j, lower_copy.at({i_m, j})});
    for (int up = 0; up < 2; ++up) {
      const double D = up ? 14.0 : 16.0;
      for (int k = 0; k < 40; ++k) {
        const int i = up ? i_m + k : i_m - k;
        const int v = (k == 0 && !up) ? lower_copy.at({i_m, j}) : i * C + j;
        const double dv = std::abs(phi[i] - S.phi_mouth) * S.k_mouth;
        if (dv >= D) break;
        const double g = std::pow(1.0 - dv / D, 2);
        av.lip_falloff_.push_back({static_cast<std::uint32_t>(v), static_cast<float>(g),
                                   static_cast<std::uint16_t>(c), static_cast<std::uint8_t>(up)});
      }
    }
  }

  // ---- Jaw and head blends -------------------------------------------------------
  av.jaw_pivot_ = Vector3f(0.f, -24.f, -4.f);
  av.head_pivot_ = Vector3f(0.f, -78.f, -28.f);  // 7.1: top of the spine
  av.jaw_weight_.assign(nv, 0.f);
  av.head_weight_.assign(nv, 1.f);
  const double y_lower_border = P[F("8.2")].y();
  for (int v = 0; v < nv; ++v) {
    const Vector3f& p = P[v];
    const double ax = std::abs(p.x());
    // Jaw boundary: below the lower lip in the middle, rising behind the
    // mouth corners toward the condyles in front of the ears.
    const double ex = std::max(0.0, (ax - (d.mouth_half_width + 3.0)) / 42.0);
    const double yb = y_lower_border - 3.0 + 48.0 * ex * ex;
    double wj = Smooth(yb, yb - 17.0, p.y());
    wj *= Smooth(-12.0, 22.0, p.z());          // nothing behind the jaw
    wj *= Smooth(-160.0, -128.0, p.y());       // the neck stays
    if (gv[v].slit == 0 || v == pole) wj = 0;  // the lips follow their own FAPs
    av.jaw_weight_[v] = static_cast<float>(wj);
    av.head_weight_[v] = static_cast<float>(Smooth(-185.0, -120.0, p.y()));
  }
  // Lip FDPs must not ride the jaw (checked, not assumed).
  for (auto n : {"2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "8.1", "8.2", "8.3",
                 "8.4", "8.5", "8.6", "8.7", "8.8"})
    av.jaw_weight_[F(n)] = 0.f;
  for (auto n : {"2.1", "2.10"}) av.jaw_weight_[F(n)] = 1.f;
  av.fap_node_.fill(-1);
  for (int n = 3; n <= kFapCount; ++n) {
    for (size_t k = 0; k < av.nodes_.size(); ++k)
      if (av.nodes_[k].name == FapTable(n).fdp) av.fap_node_[n] = static_cast<int>(k);
  }
  av.fdp_vertices_.push_back({"3.5", -1});
  av.fdp_vertices_.push_back({"3.6", -1});
  av.fdp_vertices_.push_back({"7.1", -1});
  return av;
}

Expected<Avatar> Avatar::Build(const AvatarOptions& options) {
  return AvatarBuilder::Build(options);
}

}  // namespace padface::synth
