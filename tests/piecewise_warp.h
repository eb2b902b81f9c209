#pragma once
// Synthetic ground truth for tracking: a photo warped piecewise-affinely so
// that its landmarks move to given positions (tracking tests and the
// recordings/ clip generator share it).
#include <array>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "padface/core/landmarks.h"

namespace padface::test {

// Piecewise-affine warp: the triangles of `to` (68 landmarks + 8 border
// points, Delaunay) are filled from the same triangles of `from` in `src`.
inline cv::Mat WarpPiecewiseAffine(const cv::Mat& src, const Landmarks68& from,
                                   const Landmarks68& to) {
  std::vector<cv::Point2f> pf, pt;
  for (int i = 0; i < kLandmarkCount; ++i) {
    pf.emplace_back(from[i].x, from[i].y);
    pt.emplace_back(to[i].x, to[i].y);
  }
  const float w = src.cols - 1, h = src.rows - 1;
  for (const cv::Point2f& b :
       {cv::Point2f(0, 0), cv::Point2f(w / 2, 0), cv::Point2f(w, 0), cv::Point2f(w, h / 2),
        cv::Point2f(w, h), cv::Point2f(w / 2, h), cv::Point2f(0, h), cv::Point2f(0, h / 2)}) {
    pf.push_back(b);
    pt.push_back(b);
  }
  cv::Subdiv2D sub(cv::Rect(-2, -2, src.cols + 4, src.rows + 4));
  for (const auto& p : pt) sub.insert(p);
  std::vector<cv::Vec6f> tris;
  sub.getTriangleList(tris);
  const auto index_of = [&](cv::Point2f q) {
    int best = -1;
    double bd = 1e9;
    for (size_t i = 0; i < pt.size(); ++i) {
      const double d = cv::norm(pt[i] - q);
      if (d < bd) {
        bd = d;
        best = static_cast<int>(i);
      }
    }
    return bd < 1e-3 ? best : -1;
  };
  cv::Mat out = src.clone();
  for (const cv::Vec6f& t : tris) {
    const int a = index_of({t[0], t[1]}), b = index_of({t[2], t[3]}), c = index_of({t[4], t[5]});
    if (a < 0 || b < 0 || c < 0) continue;
    const std::array<cv::Point2f, 3> dst = {pt[a], pt[b], pt[c]}, srct = {pf[a], pf[b], pf[c]};
    cv::Rect r = cv::boundingRect(std::vector<cv::Point2f>(dst.begin(), dst.end()));
    r &= cv::Rect(0, 0, src.cols, src.rows);
    if (r.area() == 0) continue;
    cv::Point2f local[3];
    for (int k = 0; k < 3; ++k) local[k] = dst[k] - cv::Point2f(r.x, r.y);
    const cv::Mat m = cv::getAffineTransform(local, srct.data());
    cv::Mat patch;
    cv::warpAffine(src, patch, m, r.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                   cv::BORDER_REFLECT);
    cv::Mat mask = cv::Mat::zeros(r.size(), CV_8U);
    std::vector<cv::Point> poly;
    for (const auto& q : local) poly.emplace_back(cvRound(q.x), cvRound(q.y));
    cv::fillConvexPoly(mask, poly, cv::Scalar(255), cv::LINE_8);
    patch.copyTo(out(r), mask);
  }
  return out;
}

}  // namespace padface::test
