#include "padface/report/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>

namespace padface::report {

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

// "Nice" tick step for a range: 1, 2 or 5 times a power of ten.
double TickStep(double range, int target_ticks) {
  if (!(range > 0)) return 1.0;
  const double raw = range / std::max(1, target_ticks);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

}  // namespace

std::string SvgLinePlot(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  double x_min = o.x_min, x_max = o.x_max;
  if (!(x_min < x_max)) {
    x_min = std::numeric_limits<double>::infinity();
    x_max = -x_min;
    for (const PlotSeries& s : series) {
      for (double x : s.x) {
        if (std::isfinite(x)) {
          x_min = std::min(x_min, x);
          x_max = std::max(x_max, x);
        }
      }
    }
    if (!std::isfinite(x_min)) x_min = 0, x_max = 1;
    if (x_max <= x_min) x_max = x_min + 1;
  }
  const double y_min = o.y_min, y_max = o.y_max > o.y_min ? o.y_max : o.y_min + 1;
  const bool strip = !o.timeline.empty();
  const double left = 56, right = 120, top = o.title.empty() ? 12 : 30;
  const double bottom = strip ? 58 : 40;
  const double pw = std::max(10.0, o.width_px - left - right);
  const double ph = std::max(10.0, o.height_px - top - bottom);
  auto px = [&](double x) { return left + (x - x_min) / (x_max - x_min) * pw; };
  auto py = [&](double y) {
    const double c = std::clamp(y, y_min, y_max);
    return top + (1.0 - (c - y_min) / (y_max - y_min)) * ph;
  };
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n",
      o.width_px, o.height_px, o.width_px, o.height_px);
  svg += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"white\"/>\n",
                     o.width_px, o.height_px);
  if (!o.title.empty()) {
    svg += fmt::format("<text x=\"{}\" y=\"18\" font-size=\"13\" font-weight=\"bold\">{}</text>\n",
                       left, HtmlEscape(o.title));
  }
  // Grid and ticks.
  const double ys = TickStep(y_max - y_min, 4);
  for (double y = std::ceil(y_min / ys) * ys; y <= y_max + 1e-9; y += ys) {
    svg += fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\"/>"
        "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{:g}</text>\n",
        left, py(y), left + pw, py(y), std::abs(y) < 1e-9 ? "#999" : "#e5e5e5", left - 4,
        py(y) + 4, std::abs(y) < 1e-9 ? 0.0 : y);
  }
  const double xs = TickStep(x_max - x_min, 8);
  for (double x = std::ceil(x_min / xs) * xs; x <= x_max + 1e-9; x += xs) {
    svg += fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#f0f0f0\"/>"
        "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{:g}</text>\n",
        px(x), top, px(x), top + ph, px(x), top + ph + 14, x);
  }
  svg += fmt::format(
      "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" "
      "stroke=\"#888\"/>\n",
      left, top, pw, ph);
  // Bands first, then lines.
  for (const PlotSeries& s : series) {
    if (s.sigma.size() != s.y.size() || s.x.size() != s.y.size()) continue;
    std::string upper, lower;
    auto flush = [&] {
      if (!upper.empty()) {
        svg += fmt::format("<path d=\"M{}L{}Z\" fill=\"{}\" fill-opacity=\"0.15\" stroke=\"none\"/>\n",
                           upper, lower, s.color);
      }
      upper.clear();
      lower.clear();
    };
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.y[i]) || !std::isfinite(s.sigma[i])) {
        flush();
        continue;
      }
      upper += fmt::format("{}{:.1f},{:.1f}", upper.empty() ? "" : " ", px(s.x[i]),
                           py(s.y[i] + s.sigma[i]));
      lower = fmt::format("{:.1f},{:.1f}{}{}", px(s.x[i]), py(s.y[i] - s.sigma[i]),
                          lower.empty() ? "" : " ", lower);
    }
    flush();
  }
  for (const PlotSeries& s : series) {
    std::string d;
    bool pen_down = false;
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.y[i]) || !std::isfinite(s.x[i])) {
        pen_down = false;
        continue;
      }
      d += fmt::format("{}{:.1f},{:.1f}", pen_down ? " L" : " M", px(s.x[i]), py(s.y[i]));
      pen_down = true;
    }
    if (!d.empty()) {
      svg += fmt::format(
          "<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\"><title>{}</title></path>\n",
          d.substr(1), s.color, HtmlEscape(s.name));
    }
  }
  // Legend.
  for (size_t i = 0; i < series.size(); ++i) {
    const double ly = top + 8 + 16 * i;
    svg += fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" "
        "stroke-width=\"3\"/><text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n",
        left + pw + 10, ly, left + pw + 28, ly, series[i].color, left + pw + 32, ly + 4,
        HtmlEscape(series[i].name));
  }
  if (strip) {
    const double sy = top + ph + 20;
    for (const TimelineSegment& seg : o.timeline) {
      const double x0 = px(std::clamp(seg.x0, x_min, x_max));
      const double x1 = px(std::clamp(seg.x1, x_min, x_max));
      svg += fmt::format(
          "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"10\" fill=\"{}\">"
          "<title>{}</title></rect>\n",
          x0, sy, std::max(0.5, x1 - x0), seg.color, HtmlEscape(seg.label));
    }
  }
  if (!o.x_label.empty()) {
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n",
                       left + pw / 2, o.height_px - 4.0, HtmlEscape(o.x_label));
  }
  if (!o.y_label.empty()) {
    svg += fmt::format(
        "<text transform=\"translate(14,{:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
        top + ph / 2, HtmlEscape(o.y_label));
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace padface::report
