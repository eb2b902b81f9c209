// The avatar's head surface (internal to padface_synth): the design
// constants and the radial function that places every skin vertex, shared by
// the builder's stages (avatar_builder.h). See avatar_build.cc for the
// construction in one paragraph.
#ifndef PADFACE_SYNTH_SRC_AVATAR_SURFACE_H_
#define PADFACE_SYNTH_SRC_AVATAR_SURFACE_H_

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

namespace padface::synth::internal {

inline constexpr double kPi = 3.14159265358979323846;

inline double Clamp01(double x) { return std::min(1.0, std::max(0.0, x)); }
// Smoothstep from a (0) to b (1); a > b allowed (decreasing).
inline double Smooth(double a, double b, double x) {
  const double t = Clamp01((x - a) / (b - a));
  return t * t * (3.0 - 2.0 * t);
}
inline double Gauss2(double x, double y, double cx, double cy, double sx, double sy) {
  const double dx = (x - cx) / sx, dy = (y - cy) / sy;
  return std::exp(-0.5 * (dx * dx + dy * dy));
}
// Polynomial smooth maximum with blend width k.
inline double SMax(double a, double b, double k) {
  const double h = Clamp01(0.5 + 0.5 * (a - b) / k);
  return b + (a - b) * h + k * h * (1.0 - h);
}
// Samples of [0, pi] (both included) with density `rho`, n + 1 points.
template <typename F>
inline std::vector<double> DensitySamples(double lo, double hi, int n, F rho) {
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
  Eigen::Vector3d centre{0.0, 8.0, -8.0};   // origin of the radial function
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
class HeadSurface {
 public:
  explicit HeadSurface(const Design& d) : d_(d) {}

  // Layout-space slits (set once the grid is known).
  double phi_mouth = 0, k_mouth = 1, theta_mouth = 0;  // theta_mouth: inner corner
  double phi_eye = 0, k_eye = 1;
  double theta_eye_in = 0, theta_eye_out = 0, theta_eye_c = 0;  // left eye (theta > 0)
  Eigen::Vector3d eye_centre_l{0, 0, 0};

  static Eigen::Vector3d Dir(double th, double ph) {
    return Eigen::Vector3d(std::cos(ph) * std::sin(th), std::sin(ph), std::cos(ph) * std::cos(th));
  }

  // Skull + neck radius along `dir` (no features).
  double BaseRadius(const Eigen::Vector3d& dir) const {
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
    Eigen::Vector3d p;        // final position
    Eigen::Vector3d base;     // skull point (no features)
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
    const Eigen::Vector3d dir = Dir(th, phw);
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
    Eigen::Vector3d p = d_.centre + (r0 + hr) * dir + Eigen::Vector3d(0, 0, h);
    // Lids: hug the eyeballs (a height field over the eyeball fronts).
    for (int sgn : {1, -1}) {
      const Eigen::Vector3d ec(sgn * eye_centre_l.x(), eye_centre_l.y(), eye_centre_l.z());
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

}  // namespace padface::synth::internal

#endif  // PADFACE_SYNTH_SRC_AVATAR_SURFACE_H_
