// SVG plots: data mapped to the plot area, bands, gaps and escaping.
#include <cmath>
#include <regex>

#include <gtest/gtest.h>

#include "padface/report/svg_plot.h"

namespace padface::report {
namespace {

TEST(SvgPlot, MapsDataToTheAreaAndDrawsBandsLegendAndTimeline) {
  PlotSeries p{"P <pleasure>", "#d62728", {0, 1, 2}, {-1, 0, 1}, {0.1, 0.1, 0.1}};
  PlotOptions o;
  o.width_px = 376;  // plot area: 376 - 56 - 120 = 200 px wide
  o.height_px = 152; // 152 - 12 - 40 = 100 px high
  o.timeline = {{0, 1, "#2ca02c", "tracking"}, {1, 2, "#cccccc", "lost"}};
  o.height_px += 18;  // the strip takes 18 px more at the bottom
  const std::string svg = SvgLinePlot({p}, o);
  EXPECT_EQ(svg.rfind("<svg ", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  // (0,-1) -> left bottom, (2,1) -> right top of the 200 x 100 area at (56,12).
  EXPECT_NE(svg.find("M56.0,112.0 L156.0,62.0 L256.0,12.0"), std::string::npos) << svg;
  EXPECT_NE(svg.find("fill-opacity=\"0.15\""), std::string::npos);  // the sigma band
  EXPECT_NE(svg.find("P &lt;pleasure&gt;"), std::string::npos);     // escaped legend
  EXPECT_NE(svg.find("<title>lost</title>"), std::string::npos);
  EXPECT_EQ(svg.find("<script"), std::string::npos);
}

TEST(SvgPlot, NanBreaksTheLineAndValuesAreClipped) {
  PlotSeries s{"A", "#000", {0, 1, 2, 3}, {0, NAN, 5, 0}, {}};
  PlotOptions o;
  const std::string svg = SvgLinePlot({s}, o);
  // Two sub-paths: one point, then two.
  const std::regex moves(" ?M[0-9.]+,[0-9.]+");
  const auto n = std::distance(std::sregex_iterator(svg.begin(), svg.end(), moves),
                               std::sregex_iterator());
  EXPECT_EQ(n, 2);
  // y = 5 is clipped to the top of the area (y = 12).
  EXPECT_NE(svg.find(",12.0"), std::string::npos);
}

TEST(SvgPlot, Escape) { EXPECT_EQ(HtmlEscape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;"); }

}  // namespace
}  // namespace padface::report
