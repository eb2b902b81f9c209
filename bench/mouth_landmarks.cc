// Does dlib see the avatar's mouth where it is? (issue 14, sixth round; prints
// figures, not a test.) The avatar is rendered at rest, at the seven JAFFE
// category PADs and at the five poses of the closed loop's PAD track
// (recordings/avatar_pad_track.csv), at 480x360 (the loop's recording) and
// 640x480; padface's own tracker (dlib's HOG detector and 68-point shape
// predictor, as `analyze` runs it on a video frame; `--still` as on a photo)
// reads each image, and its mouth landmarks 48-67 are compared with the
// avatar's projected FDPs (exact).
//   padface_mouth_landmarks [--still] [--yaw DEG] [--overlay DIR]
// Columns: outer and inner lip mean distance (px); the signed vertical error
// of the inner upper (62) and lower (66) lip midpoints (dlib minus drawn, +
// is lower in the image); the inner opening 66-62 drawn and read (px), and
// the read opening's change from the rest face as a fraction of the drawn
// change ("follow": 1 = dlib follows the opening); the mouth width 48-54
// drawn and read; the worst inner point (px) and the inner points' mean
// vertical error (px: the opening is read from it); the lip-press shading
// depth (Wrinkle::kLipPress).
// Exit 1 only when rendering or the tracker cannot start.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "padface/core/model_files.h"
#include "padface/core/pad.h"
#include "padface/runtime/avatar_renders.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/export.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"
#include "padface/tracking/face_tracker.h"

using namespace padface;
using namespace padface::synth;
using namespace padface::tracking;

namespace {

struct Case {
  std::string name;
  Faps faps;
};

double Dist(const Point2& a, const Point2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace

int main(int argc, char** argv) {
  bool still = false;
  double yaw = 0;
  std::string overlay_dir;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--still")) {
      still = true;
    } else if (!std::strcmp(argv[i], "--yaw") && i + 1 < argc) {
      yaw = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--overlay") && i + 1 < argc) {
      overlay_dir = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s [--still] [--yaw DEG] [--overlay DIR]\n", argv[0]);
      return 2;
    }
  }
  auto avatar = Avatar::Build();
  if (!avatar) {
    std::fprintf(stderr, "avatar: %s\n", avatar.error().message.c_str());
    return 1;
  }
  auto hr = HeadlessRenderer::Create(*avatar);
  if (!hr) {
    std::fprintf(stderr, "renderer: %s\n", hr.error().message.c_str());
    return 1;
  }
  const PepFapTemplates& t = DefaultPepFapTemplates();
  const PadPepModel& m = DefaultPadPepModel();
  std::vector<Case> cases;
  cases.push_back({"rest", AvatarFaps(t, Peps{})});
  for (const auto& c : runtime::JaffeCategoryPads())
    cases.push_back({std::string("cat ") + c.code, AvatarFaps(t, PadToPeps(m, c.pad))});
  const struct { const char* name; Pad pad; } loop[] = {
      {"loop happy", {0.55, 0.24, 0.28}},
      {"loop angry", {-0.40, 0.22, 0.12}},
      {"loop surprise", {0.34, 0.34, 0.04}},
      {"loop sad", {-0.18, 0.03, -0.14}},
  };
  for (const auto& l : loop) cases.push_back({l.name, AvatarFaps(t, PadToPeps(m, l.pad))});

  std::printf("tracker mode: %s; yaw %.1f deg\n", still ? "still (refined)" : "video frame", yaw);
  double worst_inner_all = 0;
  for (const auto [w, h] : {std::pair{480, 360}, std::pair{640, 480}}) {
    CameraOptions co;
    co.width = w;
    co.height = h;
    co.yaw_deg = yaw;
    const Camera cam(co);
    std::printf("\n%dx%d\n%-14s %6s %6s %7s %7s %6s %6s %6s %6s %6s %6s %6s %5s\n", w, h, "face", "outer",
                "inner", "d62y", "d66y", "open", "open'", "follow", "width", "width'", "i_max",
                "i_dy", "press");
    double rest_open_drawn = 0, rest_open_read = 0;
    double sum_inner = 0, worst_inner = 0, sum_dy = 0;
    std::vector<double> chin_dx, chin_dy;
    int n_faces = 0;
    for (const Case& c : cases) {
      auto img = hr->Render(c.faps, cam);
      if (!img) {
        std::fprintf(stderr, "render: %s\n", img.error().message.c_str());
        return 1;
      }
      auto tracker = FaceTracker::Create();
      if (!tracker) {
        std::fprintf(stderr, "tracker: %s\n", tracker.error().message.c_str());
        return 1;
      }
      const TrackResult r = tracker->Track(*img, 0, 0.0, still);
      if (!r.landmarks_px) {
        std::printf("%-14s (no face found)\n", c.name.c_str());
        continue;
      }
      const Landmarks68& d = *r.landmarks_px;
      const Landmarks68 a = ProjectLandmarks(*avatar, c.faps, cam);
      double outer = 0, inner = 0, imax = 0, inner_dy = 0;
      for (int k = 48; k < 60; ++k) outer += Dist(d[k], a[k]) / 12;
      for (int k = 60; k < 68; ++k) {
        inner += Dist(d[k], a[k]) / 8;
        imax = std::max(imax, Dist(d[k], a[k]));
        inner_dy += std::abs(d[k].y - a[k].y) / 8;
      }
      const double open_drawn = a[66].y - a[62].y, open_read = d[66].y - d[62].y;
      if (c.name == "rest") {
        rest_open_drawn = open_drawn;
        rest_open_read = open_read;
      }
      const double dd = open_drawn - rest_open_drawn;
      const double follow = std::abs(dd) > 1.0 ? (open_read - rest_open_read) / dd : NAN;
      sum_dy += inner_dy;
      chin_dx.push_back(d[8].x - a[8].x);
      chin_dy.push_back(d[8].y - a[8].y);
      const float press = WrinkleDepths(c.faps, avatar->fapu())[static_cast<int>(Wrinkle::kLipPress)];
      std::printf("%-14s %6.2f %6.2f %+7.2f %+7.2f %6.2f %6.2f %6.2f %6.1f %6.1f %6.2f %6.2f %5.2f\n",
                  c.name.c_str(), outer, inner, d[62].y - a[62].y, d[66].y - a[66].y, open_drawn,
                  open_read, follow, a[54].x - a[48].x, d[54].x - d[48].x, imax, inner_dy, press);
      sum_inner += inner;
      worst_inner = std::max(worst_inner, imax);
      ++n_faces;
      if (!overlay_dir.empty()) {
        cv::Mat o = img->clone();
        for (int k = 48; k < 68; ++k) {
          cv::circle(o, cv::Point2d(a[k].x, a[k].y), 1, cv::Scalar(0, 255, 0), -1);
          cv::circle(o, cv::Point2d(d[k].x, d[k].y), 1, cv::Scalar(0, 0, 255), -1);
        }
        std::string stem = c.name;
        for (char& ch : stem)
          if (ch == ' ') ch = '_';
        // The mouth, 4x, beside the same crop without the dots.
        const double cx = (a[48].x + a[54].x) / 2, cy = (a[51].y + a[57].y) / 2;
        const double half = 0.9 * (a[54].x - a[48].x);
        cv::Rect box(static_cast<int>(cx - half), static_cast<int>(cy - 0.6 * half),
                     static_cast<int>(2 * half), static_cast<int>(1.2 * half));
        box &= cv::Rect(0, 0, o.cols, o.rows);
        cv::Mat both, crop_dots, crop_plain;
        cv::resize(o(box), crop_dots, cv::Size(), 4, 4, cv::INTER_NEAREST);
        cv::resize((*img)(box), crop_plain, cv::Size(), 4, 4, cv::INTER_NEAREST);
        cv::hconcat(crop_plain, crop_dots, both);
        (void)WritePng(overlay_dir + "/" + std::to_string(w) + "_" + stem + ".png", both);
      }
    }
    std::printf("chin (8): dlib minus drawn, x / y px, per face:");
    for (size_t i = 0; i < chin_dx.size(); ++i) std::printf(" %+.1f/%+.1f", chin_dx[i], chin_dy[i]);
    std::printf("\n");
    std::printf("over %d faces: inner-lip error mean %.2f px (vertical only %.2f px), worst point "
                "%.2f px\n", n_faces, n_faces ? sum_inner / n_faces : 0.0,
                n_faces ? sum_dy / n_faces : 0.0, worst_inner);
    worst_inner_all = std::max(worst_inner_all, worst_inner);
  }
  std::printf("\n(green = drawn, red = dlib in the overlays; worst inner-lip point over both sizes "
              "%.2f px)\n", worst_inner_all);
  return 0;
}
