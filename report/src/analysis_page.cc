#include "padface/report/analysis_page.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "padface/report/svg_plot.h"

namespace padface::report {
namespace {

constexpr const char* kStyle = R"(<style>
body{font-family:sans-serif;margin:24px;color:#222;max-width:1100px}
h1{font-size:22px;margin-bottom:4px}h2{font-size:17px;margin-top:28px;border-bottom:1px solid #ccc}
table{border-collapse:collapse}td,th{padding:3px 10px;text-align:left;border-bottom:1px solid #eee}
th{background:#f4f4f4}.num{text-align:right;font-variant-numeric:tabular-nums}
.meta{color:#666;font-size:13px}.kf{display:inline-block;margin:0 14px 14px 0;vertical-align:top;
font-size:13px}.kf img{height:170px;border:1px solid #bbb;margin-right:2px}
.bar{display:inline-block;height:10px;background:#4a7ab8;vertical-align:middle}
.legend span{display:inline-block;margin-right:8px}.row{display:flex;gap:28px;align-items:flex-start;flex-wrap:wrap}.sw{display:inline-block;width:12px;height:12px;
vertical-align:middle;margin-right:4px}
</style>)";

const char* StateColor(const std::string& s) {
  if (s == "tracking") return "#59a14f";
  if (s == "reacquired") return "#edc948";
  return "#e15759";
}

std::vector<double> Durations(const AnalysisPage& page) {
  const size_t n = page.frames.size();
  std::vector<double> dt(n, 0.0);
  std::vector<double> steps;
  for (size_t i = 0; i + 1 < n; ++i) {
    dt[i] = std::max(0.0, page.frames[i + 1].t - page.frames[i].t);
    steps.push_back(dt[i]);
  }
  double last = page.fps > 0 ? 1.0 / page.fps : 0.0;
  if (last == 0.0 && !steps.empty()) {
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    last = steps[steps.size() / 2];
  }
  if (n > 0) dt[n - 1] = last;
  return dt;
}

std::vector<std::pair<std::string, double>> Sorted(const std::map<std::string, double>& m) {
  std::vector<std::pair<std::string, double>> v(m.begin(), m.end());
  std::stable_sort(v.begin(), v.end(),
                   [](const auto& x, const auto& y) { return x.second > y.second; });
  return v;
}

}  // namespace

AnalysisSummary Summarize(const AnalysisPage& page) {
  AnalysisSummary s;
  const std::vector<double> dt = Durations(page);
  std::map<std::string, double> words, states;
  for (size_t i = 0; i < page.frames.size(); ++i) {
    const PageFrame& f = page.frames[i];
    ++s.frames;
    s.duration_s += dt[i];
    states[f.state] += dt[i];
    if (!f.has_face) continue;
    ++s.with_face;
    s.mean_p += f.p;
    s.mean_a += f.a;
    s.mean_d += f.d;
    words[f.word.empty() ? "(none)" : f.word] += dt[i];
  }
  if (s.with_face > 0) {
    s.mean_p /= s.with_face;
    s.mean_a /= s.with_face;
    s.mean_d /= s.with_face;
  }
  s.word_seconds = Sorted(words);
  s.state_seconds = Sorted(states);
  return s;
}

std::string AnalysisPageHtml(const AnalysisPage& page) {
  const AnalysisSummary sum = Summarize(page);
  const std::vector<double> dt = Durations(page);
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>padface: " +
      HtmlEscape(page.input) + "</title>\n" + kStyle + "</head><body>\n";
  h += "<h1>padface analysis: " + HtmlEscape(page.input) + "</h1>\n";
  h += fmt::format(
      "<p class=\"meta\">{} frames, {:.2f} s{}; face measured in {} frames ({:.0f}%). "
      "Per-frame data: <a href=\"{}\">{}</a>{}</p>\n",
      sum.frames, sum.duration_s, page.fps > 0 ? fmt::format(" at {:.2f} fps", page.fps) : "",
      sum.with_face, sum.frames ? 100.0 * sum.with_face / sum.frames : 0.0, HtmlEscape(page.csv),
      HtmlEscape(page.csv),
      page.fap.empty() ? ""
                       : ", re-synthesised animation: <a href=\"" + HtmlEscape(page.fap) + "\">" +
                             HtmlEscape(page.fap) + "</a> (MPEG-4 FAP)");

  // Summary.
  h += "<h2 id=\"summary\">Summary</h2>\n<div class=\"row\"><div><table><tr><th>mean "
       "P</th><th>mean A</th><th>mean D</th></tr>\n";
  if (sum.with_face > 0) {
    h += fmt::format(
        "<tr><td class=\"num\">{:.3f}</td><td class=\"num\">{:.3f}</td><td "
        "class=\"num\">{:.3f}</td></tr>\n",
        sum.mean_p, sum.mean_a, sum.mean_d);
  } else {
    h += "<tr><td colspan=\"3\">no frame with a face</td></tr>\n";
  }
  h += "</table>\n<p class=\"meta\">Mean over the frames with a face.</p>\n";
  h += "<table><tr><th>tracking state</th><th class=\"num\">time (s)</th></tr>\n";
  for (const auto& [state, sec] : sum.state_seconds)
    h += fmt::format(
        "<tr><td><span class=\"sw\" style=\"background:{}\"></span>{}</td><td "
        "class=\"num\">{:.2f}</td></tr>\n",
        StateColor(state), HtmlEscape(state), sec);
  h += "</table></div><div>\n";
  const double face_time = [&] {
    double t = 0;
    for (const auto& w : sum.word_seconds) t += w.second;
    return t;
  }();
  h += "<table><tr><th>nearest emotion word</th><th class=\"num\">time (s)</th><th "
       "class=\"num\">share</th><th></th></tr>\n";
  for (const auto& [word, sec] : sum.word_seconds) {
    const double share = face_time > 0 ? sec / face_time : 0;
    h += fmt::format(
        "<tr><td>{}</td><td class=\"num\">{:.2f}</td><td class=\"num\">{:.0f}%</td>"
        "<td><span class=\"bar\" style=\"width:{:.0f}px\"></span></td></tr>\n",
        HtmlEscape(word), sec, 100 * share, 200 * share);
  }
  h += "</table></div></div>\n";

  // Plots.
  std::vector<TimelineSegment> timeline;
  for (size_t i = 0; i < page.frames.size(); ++i) {
    const PageFrame& f = page.frames[i];
    if (!timeline.empty() && timeline.back().label == f.state &&
        std::abs(timeline.back().x1 - f.t) < 1e-9) {
      timeline.back().x1 = f.t + dt[i];
    } else {
      timeline.push_back({f.t, f.t + dt[i], StateColor(f.state), f.state});
    }
  }
  PlotSeries ps{"P (pleasure)", "#d62728", {}, {}, {}}, as{"A (arousal)", "#1f77b4", {}, {}, {}},
      ds{"D (dominance)", "#2ca02c", {}, {}, {}}, cs{"confidence", "#555555", {}, {}, {}};
  for (const PageFrame& f : page.frames) {
    // No face: a gap (the estimate there is only the temporal prior).
    const double gap = std::numeric_limits<double>::quiet_NaN();
    ps.x.push_back(f.t);
    ps.y.push_back(f.has_face ? f.p : gap);
    ps.sigma.push_back(f.sigma_p);
    as.x.push_back(f.t);
    as.y.push_back(f.has_face ? f.a : gap);
    as.sigma.push_back(f.sigma_a);
    ds.x.push_back(f.t);
    ds.y.push_back(f.has_face ? f.d : gap);
    ds.sigma.push_back(f.sigma_d);
    cs.x.push_back(f.t);
    cs.y.push_back(f.confidence);
  }
  PlotOptions po;
  po.width_px = 1000;
  po.height_px = 300;
  po.title = "PAD over time (bands: +-1 sigma)";
  po.y_label = "PAD";
  po.timeline = timeline;
  if (!page.frames.empty()) {
    po.x_min = page.frames.front().t;
    po.x_max = page.frames.back().t + dt.back();
  }
  h += "<h2 id=\"timeline\">PAD over time</h2>\n" + SvgLinePlot({ps, as, ds}, po) + "\n";
  h += "<p class=\"legend meta\">Gaps: no face measured (the CSV keeps the temporal prior's "
       "estimate "
       "there). Strip under the plots: tracking state: ";
  for (const char* st : {"tracking", "reacquired", "lost"})
    h += std::string("<span><span class=\"sw\" style=\"background:") + StateColor(st) +
         "\"></span>" + st + "</span>";
  h += "</p>\n";
  PlotOptions co = po;
  co.height_px = 170;
  co.title = "Tracking confidence";
  co.y_label = "confidence";
  co.y_min = 0;
  co.y_max = 1;
  h += SvgLinePlot({cs}, co) + "\n";

  // Keyframes.
  h += "<h2 id=\"keyframes\">Keyframes: the face and the avatar's re-synthesis</h2>\n";
  if (page.keyframes.empty()) h += "<p>No keyframes.</p>\n";
  for (const PageKeyframe& k : page.keyframes) {
    h += fmt::format(
        "<div class=\"kf\"><img src=\"{}\" alt=\"input frame {}\"><img src=\"{}\" "
        "alt=\"avatar at frame {}\"><br>frame {}, t {:.2f} s: P {:.2f} A {:.2f} D {:.2f} "
        "({})</div>\n",
        HtmlEscape(k.face_image), k.frame, HtmlEscape(k.avatar_image), k.frame, k.frame, k.t, k.p,
        k.a, k.d, HtmlEscape(k.word));
  }
  h += "<p class=\"meta\">Made by padface analyze --report.</p>\n</body></html>\n";
  return h;
}

std::string BatchIndexHtml(const std::vector<IndexEntry>& entries) {
  std::string h = std::string(
                      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
                      "<title>padface analysis</title>\n") +
                  kStyle + "</head><body>\n";
  h += fmt::format("<h1>padface analysis: {} inputs</h1>\n", entries.size());
  h += "<table><tr><th>input</th><th>status</th><th class=\"num\">frames</th><th "
       "class=\"num\">with face</th>"
       "<th class=\"num\">mean P</th><th class=\"num\">mean A</th><th class=\"num\">mean "
       "D</th></tr>\n";
  for (const IndexEntry& e : entries) {
    const std::string name =
        e.html.empty() ? HtmlEscape(e.input)
                       : "<a href=\"" + HtmlEscape(e.html) + "\">" + HtmlEscape(e.input) + "</a>";
    if (e.has_summary) {
      h += fmt::format(
          "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
          "<td class=\"num\">{:.3f}</td><td class=\"num\">{:.3f}</td><td "
          "class=\"num\">{:.3f}</td></tr>\n",
          name, HtmlEscape(e.status), e.frames, e.with_face, e.mean_p, e.mean_a, e.mean_d);
    } else {
      h += fmt::format("<tr><td>{}</td><td>{}</td><td colspan=\"5\"></td></tr>\n", name,
                       HtmlEscape(e.status));
    }
  }
  h += "</table>\n</body></html>\n";
  return h;
}

}  // namespace padface::report
