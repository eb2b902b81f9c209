#pragma once
// Self-contained SVG line plots for the HTML reports (no scripts, no
// network): time series with optional +-sigma bands and a timeline strip of
// categorical states (e.g. tracking / lost).
//
// Coordinates: data x runs left to right over [x_min, x_max], data y bottom
// to top over [y_min, y_max]; points outside are clipped to the plot area.
// THREAD SAFETY: value types and pure functions.

#include <string>
#include <vector>

namespace padface::report {

struct PlotSeries {
  std::string name;
  std::string color = "#1f77b4";      // any SVG colour
  std::vector<double> x, y;           // same length; NaN y breaks the line
  std::vector<double> sigma;          // empty, or one per point: band y +- sigma
};

struct TimelineSegment {
  double x0 = 0, x1 = 0;
  std::string color;   // fill
  std::string label;   // tooltip (<title>)
};

struct PlotOptions {
  int width_px = 800;
  int height_px = 240;
  std::string title;
  std::string x_label = "time (s)";
  std::string y_label;
  double y_min = -1.0;
  double y_max = 1.0;
  // x range; when x_min >= x_max it is taken from the data.
  double x_min = 0.0;
  double x_max = 0.0;
  // Optional strip under the plot.
  std::vector<TimelineSegment> timeline;
};

// An <svg> element (a complete fragment to inline into HTML).
std::string SvgLinePlot(const std::vector<PlotSeries>& series, const PlotOptions& options);

// Escapes &, <, >, " for HTML/SVG text and attributes.
std::string HtmlEscape(const std::string& text);

}  // namespace padface::report
