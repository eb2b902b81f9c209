// Closing-the-loop check (prints figures, not a test): does dlib's HOG face
// detector find the avatar's rendered faces, and where do dlib's 68
// landmarks land relative to the avatar's own projected landmarks?
// Usage: padface_bench_render_dlib [shape_predictor_68_face_landmarks.dat]
// The only translation unit of padface that includes dlib.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv.h>
#include <opencv2/imgproc.hpp>

#include "padface/core/model_files.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/export.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"

using namespace padface;
using namespace padface::synth;

int main(int argc, char** argv) {
  const std::string model =
      argc > 1 ? argv[1] : "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
  auto avatar = Avatar::Build();
  if (!avatar) return 1;
  auto hr = HeadlessRenderer::Create(*avatar);
  if (!hr) {
    std::fprintf(stderr, "%s\n", hr.error().message.c_str());
    return 1;
  }
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  dlib::shape_predictor sp;
  dlib::deserialize(model) >> sp;

  struct Case { const char* name; Faps faps; double yaw; };
  const PepFapTemplates& t = DefaultPepFapTemplates();
  const PadPepModel& m = DefaultPadPepModel();
  const Case cases[] = {
      {"neutral", Faps{}, 0},
      {"happy", PepsToFaps(t, PadToPeps(m, {0.55, 0.24, 0.28})), 0},
      {"surprise", PepsToFaps(t, PadToPeps(m, {0.34, 0.34, 0.04})), 0},
      {"angry", PepsToFaps(t, PadToPeps(m, {-0.40, 0.22, 0.12})), 0},
      {"neutral yaw 20", Faps{}, 20},
  };
  std::printf("%-16s %6s %9s %9s %9s %9s %9s\n", "case", "faces", "mean_px", "jaw_px", "brows_px",
              "eyes_px", "mouth_px");
  for (const Case& c : cases) {
    CameraOptions co;  // 640x480
    co.yaw_deg = c.yaw;
    const Camera cam(co);
    auto img = hr->Render(c.faps, cam);
    if (!img) return 1;
    dlib::cv_image<dlib::bgr_pixel> dimg(*img);
    const std::vector<dlib::rectangle> faces = detector(dimg);
    if (faces.empty()) {
      std::printf("%-16s %6d  (not detected)\n", c.name, 0);
      continue;
    }
    const dlib::full_object_detection shape = sp(dimg, faces[0]);
    AvatarFrame frame = avatar->NeutralFrame();
    avatar->Deform(c.faps, &frame);
    const Landmarks68 ours = ProjectLandmarks(*avatar, frame, cam);
    double sum[5] = {0, 0, 0, 0, 0};
    int cnt[5] = {0, 0, 0, 0, 0};
    for (int k = 0; k < 68; ++k) {
      const double e = std::hypot(shape.part(k).x() - ours[k].x, shape.part(k).y() - ours[k].y);
      const int g = k <= 16 ? 1 : (k <= 26 ? 2 : (k >= 36 && k <= 47 ? 3 : (k >= 48 ? 4 : 0)));
      sum[0] += e;
      ++cnt[0];
      if (g > 0) { sum[g] += e; ++cnt[g]; }
      cv::circle(*img, cv::Point2d(ours[k].x, ours[k].y), 2, cv::Scalar(0, 255, 0), -1);
      cv::circle(*img, cv::Point(shape.part(k).x(), shape.part(k).y()), 2, cv::Scalar(0, 0, 255), -1);
    }
    std::printf("%-16s %6zu %9.2f %9.2f %9.2f %9.2f %9.2f\n", c.name, faces.size(), sum[0] / cnt[0],
                sum[1] / cnt[1], sum[2] / cnt[2], sum[3] / cnt[3], sum[4] / cnt[4]);
    const std::string out = std::string("/tmp/padface_dlib_") + (c.name[0]) + std::to_string(static_cast<int>(c.yaw)) + ".png";
    (void)WritePng(out, *img);
  }
  {
    const Landmarks68 n = ProjectLandmarks(*avatar, Faps{}, Camera(CameraOptions{}));
    double top = 1e9;
    for (int k = 17; k <= 26; ++k) top = std::min(top, n[k].y);
    std::printf("(mean distance in pixels between dlib's and the avatar's projected landmarks; "
                "neutral brow-to-chin height %.0f px, eye-corner distance %.0f px; overlays: green = "
                "avatar, red = dlib, in /tmp/padface_dlib_*.png)\n",
                n[8].y - top, n[45].x - n[36].x);
  }
  return 0;
}
