// The analyze report's summary and page (report/analysis_page.h), no I/O.
#include "padface/report/analysis_page.h"

#include <gtest/gtest.h>

#include <cmath>

namespace padface::report {
namespace {

PageFrame F(double t, double p, const char* state, const char* word, bool face) {
  PageFrame f;
  f.t = t;
  f.p = p;
  f.a = -p;
  f.d = 0.5;
  f.state = state;
  f.word = word;
  f.has_face = face;
  f.confidence = face ? 0.9 : 0.0;
  return f;
}

TEST(AnalysisPage, SummaryWeighsFramesByTheirDuration) {
  AnalysisPage page;
  page.fps = 10;
  // 0.0-0.1 no face; 0.1-0.4 Happy (frame of 0.3 s: a dropped-frame gap); 0.4-0.5 Sad.
  page.frames = {F(0.0, 0.0, "lost", "Mildness", false), F(0.1, 0.6, "tracking", "Happy", true),
                 F(0.4, -0.4, "tracking", "Sad", true)};
  const AnalysisSummary s = Summarize(page);
  EXPECT_EQ(s.frames, 3);
  EXPECT_EQ(s.with_face, 2);
  EXPECT_NEAR(s.duration_s, 0.5, 1e-12);
  EXPECT_NEAR(s.mean_p, 0.1, 1e-12);  // frames with a face only
  EXPECT_NEAR(s.mean_a, -0.1, 1e-12);
  ASSERT_EQ(s.word_seconds.size(), 2u);  // the no-face frame's word is not counted
  EXPECT_EQ(s.word_seconds[0].first, "Happy");
  EXPECT_NEAR(s.word_seconds[0].second, 0.3, 1e-12);
  EXPECT_EQ(s.word_seconds[1].first, "Sad");
  EXPECT_NEAR(s.word_seconds[1].second, 0.1, 1e-12);  // the last frame lasts 1/fps
  ASSERT_EQ(s.state_seconds.size(), 2u);
  EXPECT_EQ(s.state_seconds[0].first, "tracking");
  EXPECT_NEAR(s.state_seconds[0].second, 0.4, 1e-12);
}

TEST(AnalysisPage, HtmlIsSelfContainedAndEscaped) {
  AnalysisPage page;
  page.input = "a<b>.mp4";
  page.csv = "a.pad.csv";
  page.fps = 25;
  for (int i = 0; i < 20; ++i) page.frames.push_back(F(i / 25.0, 0.3, "tracking", "Happy", true));
  page.keyframes.push_back(
      {3, 0.12, 0.3, -0.3, 0.5, "Happy", "a.kf1.face.jpg", "a.kf1.avatar.jpg"});
  const std::string h = AnalysisPageHtml(page);
  EXPECT_NE(h.find("a&lt;b&gt;.mp4"), std::string::npos);
  EXPECT_EQ(h.find("a<b>"), std::string::npos);
  EXPECT_NE(h.find("<svg"), std::string::npos);
  EXPECT_NE(h.find("src=\"a.kf1.face.jpg\""), std::string::npos);
  EXPECT_NE(h.find("src=\"a.kf1.avatar.jpg\""), std::string::npos);
  EXPECT_NE(h.find("0.300"), std::string::npos);  // mean P
  EXPECT_EQ(h.find("<script"), std::string::npos);
  const std::string index =
      BatchIndexHtml({{"x.mp4", "x.html", "done", 20, 20, 0.3, -0.3, 0.5, true},
                      {"y.mp4", "", "error: cannot open", 0, 0, 0, 0, 0, false}});
  EXPECT_NE(index.find("href=\"x.html\""), std::string::npos);
  EXPECT_NE(index.find("error: cannot open"), std::string::npos);
}

}  // namespace
}  // namespace padface::report
