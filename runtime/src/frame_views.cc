#include "padface/runtime/frame_views.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "padface/core/peps.h"

namespace padface::runtime {
using tracking::AnalyzerOptions;
using tracking::FrameAnalysis;
using tracking::HeadPose;
using tracking::HeadPoseOptions;
using tracking::NeutralModeName;
using tracking::ProjectHeadPoint;
using tracking::TrackResult;
using tracking::TrackStateName;
using inverse::PadEstimate;
namespace {

const cv::Scalar kGreen(0, 220, 0), kRed(0, 0, 255), kBlue(255, 80, 0), kWhite(255, 255, 255),
    kGrey(150, 150, 150), kYellow(0, 220, 255), kDark(38, 34, 30);

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale, cv::Scalar colour,
          int thickness = 1) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

void DrawAxes(const HeadPose& pose, const HeadPoseOptions& po, int cols, int rows, double scale,
              cv::Mat* img) {
  const Point2 o = ProjectHeadPoint(pose, {0, 0, 0}, cols, rows, po);
  const std::array<std::array<double, 3>, 3> axes = {{{50, 0, 0}, {0, 50, 0}, {0, 0, 50}}};
  const cv::Scalar colours[3] = {kRed, kGreen, kBlue};
  for (int k = 0; k < 3; ++k) {
    const Point2 e = ProjectHeadPoint(pose, axes[k], cols, rows, po);
    cv::line(*img, cv::Point2d(o.x * scale, o.y * scale), cv::Point2d(e.x * scale, e.y * scale),
             colours[k], 2, cv::LINE_AA);
  }
}

// The 18 PEP bars in two columns; the bar's opacity follows the confidence.
void DrawPepBars(const LiveView& v, cv::Mat roi) {
  roi.setTo(kDark);
  Text(roi, "PEPs (measured, -1 .. +1)", {12, 22}, 0.55, kWhite);
  const bool have = v.analysis && v.analysis->has_peps;
  for (int i = 0; i < kPepCount; ++i) {
    const int col = i / 9, row = i % 9;
    const int x_label = 12 + col * 320, x0 = x_label + 160, y = 46 + row * 21;
    const PepId shown = PepAt(i), from = shown;
    Text(roi, std::string(Info(shown).code), {x_label, y + 5}, 0.45, kWhite);
    cv::rectangle(roi, cv::Point(x0 - 100, y - 6), cv::Point(x0 + 100, y + 6),
                  cv::Scalar(70, 64, 58), -1);
    if (have) {
      const double val = std::clamp(v.analysis->peps.value[from], -1.0, 1.0);
      const double c = std::clamp(v.analysis->peps.confidence[from], 0.0, 1.0);
      const cv::Scalar colour(60 + 140 * (1 - c), 90 + 150 * c, 230 - 130 * c);
      cv::rectangle(roi, cv::Point(x0, y - 6),
                    cv::Point(x0 + static_cast<int>(std::lround(100 * val)), y + 6), colour, -1);
      Text(roi, fmt::format("{:+.2f}", val), {x0 + 106, y + 5}, 0.4, kGrey);
    }
    cv::line(roi, cv::Point(x0, y - 8), cv::Point(x0, y + 8), kWhite, 1);
  }
}

void DrawPad(const LiveView& v, cv::Mat roi) {
  roi.setTo(kDark);
  const PadEstimate* e = v.estimate;
  const bool have = e && e->tracking_ok;
  Text(roi, "PAD (estimate +- sigma)", {12, 22}, 0.55, kWhite);
  const char* names[3] = {"P", "A", "D"};
  for (int d = 0; d < 3; ++d) {
    const int y = 50 + d * 28, x0 = 200;
    Text(roi, names[d], {12, y + 6}, 0.6, kWhite);
    cv::rectangle(roi, cv::Point(x0 - 150, y - 8), cv::Point(x0 + 150, y + 8),
                  cv::Scalar(70, 64, 58), -1);
    cv::line(roi, cv::Point(x0, y - 10), cv::Point(x0, y + 10), kWhite, 1);
    if (!e) continue;
    const double val = e->pad[d], sig = e->sigma[d];
    const cv::Scalar colour = val >= 0 ? cv::Scalar(90, 200, 90) : cv::Scalar(80, 110, 230);
    cv::rectangle(roi, cv::Point(x0, y - 8),
                  cv::Point(x0 + static_cast<int>(std::lround(150 * val)), y + 8),
                  have ? colour : kGrey, -1);
    if (std::isfinite(sig)) {
      const int a = x0 + static_cast<int>(std::lround(150 * std::clamp(val - sig, -1.0, 1.0)));
      const int b = x0 + static_cast<int>(std::lround(150 * std::clamp(val + sig, -1.0, 1.0)));
      cv::line(roi, cv::Point(a, y), cv::Point(b, y), kWhite, 2);
      cv::line(roi, cv::Point(a, y - 5), cv::Point(a, y + 5), kWhite, 2);
      cv::line(roi, cv::Point(b, y - 5), cv::Point(b, y + 5), kWhite, 2);
    }
    Text(roi,
         std::isfinite(sig) ? fmt::format("{:+.2f} +- {:.2f}", val, sig)
                            : fmt::format("{:+.2f}", val),
         {x0 + 160, y + 6}, 0.5, kWhite);
  }
  const std::string word = have ? std::string(e->nearest_word) : std::string("(no face)");
  Text(roi, word, {12, 160}, 0.9, have ? kYellow : kGrey, 2);
  Text(roi,
       fmt::format("mode {}   mirror {}   {:.1f} fps   latency {:.0f} ms   dropped {}", v.mode,
                   v.mirror ? "on" : "off", v.fps, v.latency_ms, v.dropped),
       {12, 188}, 0.45, kWhite);
  if (!v.recording.empty())
    Text(roi, "REC " + v.recording, {12, 208}, 0.45, kRed);
  else if (!v.info.empty())
    Text(roi, v.info, {12, 208}, 0.45, kGrey);
  Text(roi, v.keys, {12, 230}, 0.42, kYellow);
}

}  // namespace

cv::Mat Letterbox(const cv::Mat& image, cv::Size size, double* scale_out, cv::Point* offset_out) {
  cv::Mat out(size, CV_8UC3, cv::Scalar(0, 0, 0));
  if (image.empty()) return out;
  const double scale = std::min(static_cast<double>(size.width) / image.cols,
                                static_cast<double>(size.height) / image.rows);
  const int w = std::max(1, static_cast<int>(std::lround(image.cols * scale)));
  const int h = std::max(1, static_cast<int>(std::lround(image.rows * scale)));
  const cv::Point off((size.width - w) / 2, (size.height - h) / 2);
  cv::Mat scaled;
  cv::resize(image, scaled, cv::Size(w, h), 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  scaled.copyTo(out(cv::Rect(off, cv::Size(w, h))));
  if (scale_out) *scale_out = scale;
  if (offset_out) *offset_out = off;
  return out;
}

cv::Mat SideBySideFrame(const cv::Mat& bgr, const std::optional<Landmarks68>& lm,
                        const cv::Mat& avatar, const std::string& label,
                        const std::optional<HeadPose>& pose, const HeadPoseOptions& pose_options) {
  const double scale = static_cast<double>(kSideBySidePx) / bgr.rows;
  cv::Mat in;
  cv::resize(
      bgr, in,
      cv::Size(std::max(2, static_cast<int>(std::lround(bgr.cols * scale))) & ~1, kSideBySidePx), 0,
      0, cv::INTER_AREA);
  cv::Mat marked = in.clone();
  if (lm) {
    for (int k = 0; k < kLandmarkCount; ++k)
      cv::circle(marked, cv::Point2d((*lm)[k].x * scale, (*lm)[k].y * scale), 2,
                 cv::Scalar(0, 255, 0), -1, cv::LINE_AA);
    if (pose) DrawAxes(*pose, pose_options, bgr.cols, bgr.rows, scale, &marked);
  } else {
    cv::putText(marked, "no face", cv::Point(10, 30), cv::FONT_HERSHEY_SIMPLEX, 0.8,
                cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
  }
  cv::Mat av = avatar.clone();
  cv::putText(av, label, cv::Point(8, kSideBySidePx - 12), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
  cv::Mat out;
  cv::hconcat(std::vector<cv::Mat>{in, marked, av}, out);
  return out;
}

void DrawFaceOverlay(const FrameAnalysis& a, const HeadPoseOptions& po, cv::Mat* img) {
  const int r = std::max(1, img->cols / 320);
  if (a.track.landmarks_px)
    for (const Point2& p : *a.track.landmarks_px)
      cv::circle(*img, cv::Point2d(p.x, p.y), r, kGreen, -1, cv::LINE_AA);
  if (a.pupils_px)
    for (const Point2& p : {a.pupils_px->right, a.pupils_px->left})
      cv::circle(*img, cv::Point2d(p.x, p.y), r + 1, kYellow, -1, cv::LINE_AA);
  if (a.pose && a.track.landmarks_px) DrawAxes(*a.pose, po, img->cols, img->rows, 1.0, img);
}

cv::Mat ComposeLiveWindow(const LiveView& v) {
  cv::Mat win(kLiveWindowHeight, kLiveWindowWidth, CV_8UC3, kDark);
  cv::Mat cam = win(LiveCameraPanel());
  Letterbox(v.camera_bgr, cam.size()).copyTo(cam);
  if (v.analysis) {
    const TrackResult& t = v.analysis->track;
    Text(cam,
         fmt::format("{} {:.2f}   neutral: {}", TrackStateName(t.state), t.confidence,
                     NeutralModeName(v.analysis->neutral_mode)),
         {10, 24}, 0.55, t.landmarks_px ? kGreen : kRed);
  }
  if (!v.status.empty()) {
    int base = 0;
    const cv::Size ts = cv::getTextSize(v.status, cv::FONT_HERSHEY_SIMPLEX, 0.9, 2, &base);
    const cv::Point at((cam.cols - ts.width) / 2, cam.rows / 2);
    cv::rectangle(cam, at + cv::Point(-12, 12), at + cv::Point(ts.width + 12, -ts.height - 12),
                  cv::Scalar(0, 0, 0), -1);
    Text(cam, v.status, at, 0.9, kYellow, 2);
  }
  cv::Mat av = win(LiveAvatarPanel());
  if (!v.avatar_bgr.empty()) Letterbox(v.avatar_bgr, av.size()).copyTo(av);
  Text(av, fmt::format("avatar ({})", v.mode), {10, 24}, 0.55, cv::Scalar(40, 40, 40));
  DrawPepBars(
      v, win(cv::Rect(0, kLivePanelHeight, kLivePanelWidth, kLiveWindowHeight - kLivePanelHeight)));
  DrawPad(v, win(cv::Rect(kLivePanelWidth, kLivePanelHeight, kLivePanelWidth,
                          kLiveWindowHeight - kLivePanelHeight)));
  return win;
}

void DrawTrackOverlay(cv::Mat& img, const FrameAnalysis& a, const AnalyzerOptions& ao) {
  const cv::Scalar green(0, 220, 0), red(0, 0, 255), blue(255, 80, 0), white(255, 255, 255);
  const std::string state = TrackStateName(a.track.state);
  cv::putText(img, fmt::format("{} {:.2f}", state, a.track.confidence), {8, 20},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, a.track.landmarks_px ? green : red, 1, cv::LINE_AA);
  if (a.track.landmarks_px) {
    for (const Point2& p : *a.track.landmarks_px) {
      cv::circle(img, cv::Point2d(p.x, p.y), 1, green, -1, cv::LINE_AA);
    }
  }
  if (a.pupils_px) {
    for (const Point2& p : {a.pupils_px->right, a.pupils_px->left}) {
      cv::circle(img, cv::Point2d(p.x, p.y), 2, cv::Scalar(0, 255, 255), -1, cv::LINE_AA);
    }
  }
  if (a.pose) {
    const Point2 o = ProjectHeadPoint(*a.pose, {0, 0, 0}, img.cols, img.rows, ao.pose);
    const std::array<std::array<double, 3>, 3> axes = {{{50, 0, 0}, {0, 50, 0}, {0, 0, 50}}};
    const cv::Scalar colours[3] = {red, green, blue};
    for (int k = 0; k < 3; ++k) {
      const Point2 e = ProjectHeadPoint(*a.pose, axes[k], img.cols, img.rows, ao.pose);
      cv::line(img, cv::Point2d(o.x, o.y), cv::Point2d(e.x, e.y), colours[k], 2, cv::LINE_AA);
    }
  }
  if (a.has_peps) {
    // PEP bars: centre line at x0, +-1 spans +-40 px; opacity by confidence.
    const int x0 = img.cols - 60;
    for (int i = 0; i < kPepCount; ++i) {
      const int y = 14 + i * 13;
      const double v = a.peps.value[PepAt(i)], c = a.peps.confidence[PepAt(i)];
      const cv::Scalar col(60 + 195 * (1 - c), 200 * c + 55, 60);
      cv::rectangle(img, cv::Point(x0, y - 4), cv::Point(x0 + static_cast<int>(std::lround(40 * v)), y + 4),
                    col, -1);
      cv::putText(img, std::string(Info(PepAt(i)).code), {x0 - 58, y + 4},
                  cv::FONT_HERSHEY_PLAIN, 0.8, white, 1, cv::LINE_AA);
      cv::line(img, cv::Point(x0, y - 5), cv::Point(x0, y + 5), white, 1);
    }
  }
}

}  // namespace padface::runtime
