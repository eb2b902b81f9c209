// The lips' opening from the image (see lips_apart.h).
#include "padface/tracking/lips_apart.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace padface::tracking {
namespace {

// Bilinear grey level at (x, y); the caller keeps (x, y) inside
// [0, cols - 1) x [0, rows - 1).
double Bilinear(const cv::Mat& g, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  const uchar* r0 = g.ptr<uchar>(y0);
  const uchar* r1 = g.ptr<uchar>(y0 + 1);
  return r0[x0] * (1 - fx) * (1 - fy) + r0[x0 + 1] * fx * (1 - fy) + r1[x0] * (1 - fx) * fy +
         r1[x0 + 1] * fx * fy;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// One profile from `a` to `b` (pixels): one sample a pixel, each the mean
// of three pixels across the profile. Empty when it leaves the image or is
// under two pixels long.
std::vector<double> Profile(const cv::Mat& g, Point2 a, Point2 b, double* step_px) {
  const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
  if (!(len >= 2.0) || !std::isfinite(len)) return {};
  const int n = static_cast<int>(std::ceil(len)) + 1;
  const double nx = -dy / len, ny = dx / len;  // across the profile, unit
  std::vector<double> p(n);
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / (n - 1);
    double s = 0;
    for (int k = -1; k <= 1; ++k) {
      const double x = a.x + dx * t + k * nx, y = a.y + dy * t + k * ny;
      if (!(x >= 0 && y >= 0 && x < g.cols - 1 && y < g.rows - 1)) return {};
      s += Bilinear(g, x, y);
    }
    p[i] = s / 3.0;
  }
  *step_px = len / (n - 1);
  return p;
}

}  // namespace

int LongestNotLipRun(const std::vector<double>& p, const LipsApartOptions& o, double skin) {
  if (p.size() < 3) return 0;
  // The lips' grey level: the profile's median, unless that is itself
  // cavity-dark against the profile's outer fifths (a mouth open wider than
  // its lips are high), then the outer fifths' median. Not the outer fifths
  // alone: dlib often puts the outer lower lip 57 below the lip, on the
  // chin's skin.
  const size_t k = std::max<size_t>(1, (p.size() + 4) / 5);
  std::vector<double> ends(p.begin(), p.begin() + k);
  ends.insert(ends.end(), p.end() - k, p.end());
  const double ends_level = Median(ends);
  double lip = Median(p);
  if (lip < o.cavity_ratio * ends_level) lip = ends_level;
  const auto not_lip = [&](double v) {
    return v < o.cavity_ratio * lip || v > o.teeth_ratio * lip ||
           (skin > 0 && v > o.teeth_over_skin * skin);
  };
  // Runs of not-lip samples, a single lip-like sample inside one bridged;
  // only runs with lip on both sides count (a run reaching an end of the
  // profile is the skin beyond an outer lip landmark, not the mouth).
  const int n = static_cast<int>(p.size());
  int best = 0;
  int i = 0;
  while (i < n) {
    if (!not_lip(p[i])) {
      ++i;
      continue;
    }
    int j = i;  // last not-lip sample of the run
    while (j + 1 < n && (not_lip(p[j + 1]) || (j + 2 < n && not_lip(p[j + 2])))) {
      j += not_lip(p[j + 1]) ? 1 : 2;
    }
    if (i > 0 && j < n - 1) best = std::max(best, j - i + 1);
    i = j + 1;
  }
  return best;
}

std::optional<LipsApart> MeasureLipsApart(const cv::Mat& gray, const Landmarks68& l,
                                          const LipsApartOptions& o) {
  if (gray.empty() || gray.type() != CV_8UC1) return std::nullopt;
  const Point2 r{(l[36].x + l[39].x) / 2, (l[36].y + l[39].y) / 2};
  const Point2 lf{(l[42].x + l[45].x) / 2, (l[42].y + l[45].y) / 2};
  const double eye = std::hypot(lf.x - r.x, lf.y - r.y);
  if (!(eye > 1e-6) || !std::isfinite(eye)) return std::nullopt;
  constexpr std::array<std::array<int, 2>, 3> kColumns = {{{51, 57}, {50, 58}, {52, 56}}};
  std::array<double, 3> open{};
  for (size_t c = 0; c < kColumns.size(); ++c) {
    double step = 0;
    const std::vector<double> p = Profile(gray, l[kColumns[c][0]], l[kColumns[c][1]], &step);
    if (p.empty()) return std::nullopt;
    // The skin above the upper lip (the philtrum's grey): teeth are
    // brighter than it, a glossy lower lip is not.
    const Point2 a = l[kColumns[c][0]], b = l[kColumns[c][1]];
    std::vector<double> skin;
    for (double t : {0.2, 0.3, 0.4}) {
      const double x = a.x - t * (b.x - a.x), y = a.y - t * (b.y - a.y);
      if (x >= 0 && y >= 0 && x < gray.cols - 1 && y < gray.rows - 1) skin.push_back(Bilinear(gray, x, y));
    }
    open[c] = LongestNotLipRun(p, o, skin.empty() ? 0.0 : Median(skin)) * step / eye;
  }
  LipsApart a;
  a.centre = open[0];
  a.right = open[1];
  a.left = open[2];
  std::array<double, 3> s = open;
  std::sort(s.begin(), s.end());
  a.apart_hf = s[1];
  const double span = o.open_above - o.closed_below;
  const double u = span > 0 ? std::clamp((o.open_above - a.apart_hf) / span, 0.0, 1.0)
                            : (a.apart_hf <= o.closed_below ? 1.0 : 0.0);
  a.closed_confidence = u * u * (3 - 2 * u);
  return a;
}

}  // namespace padface::tracking
