// Where do the closed loop's neutral-segment offsets come from? (issue 14,
// seventh round; prints figures, not a test.) The loop reads the avatar's
// recording (recordings/avatar_pad_track.mp4, lossy MPEG-4, tracked as
// video: a detection on the first frame, then the box the last landmarks
// imply) against a neutral image. This tracks the avatar's neutral several
// ways and prints, for each, how its landmarks differ from the recording's
// own neutral segment (frames 1..15, 0..1 s, the same face), and the PEPs
// that segment reads against it:
//   source: the rendered PNG (exact pixels) or a frame of the mp4 (frame 7);
//   mode:   still (refined: sub-pixel crop, 10 predictions), still without
//           refinement (one prediction in the detection box), one video frame
//           (the detection box), video steady state (the image fed N times as
//           frames: the box of the previous landmarks, as every frame of the
//           clip after its first).
//   padface_neutral_modes [RECORDING] [--size WxH] [--neutral PNG] [--neutral-video CLIP]
// Landmark columns: mean dy of the brows 17-26 and of the inner brows 21/22,
// dy of the chin 8, in % of the eye-centre distance (head frame; + is lower
// in the image), the neutral minus the recording's mean.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "padface/capture/frame_source.h"
#include "padface/core/model_files.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/forward.h"
#include "padface/synth/renderer.h"
#include "padface/tracking/face_analyzer.h"
#include "padface/tracking/face_observation.h"
#include "padface/tracking/pep_measure.h"

using namespace padface;
using namespace padface::tracking;

namespace {

struct Shape {
  Landmarks68 hf{};
  std::optional<PupilPair> pupils;
  std::optional<HeadPose> pose;
  bool ok = false;
};

Shape Observe(const cv::Mat& bgr, bool still, bool refine, int repeats) {
  TrackerOptions to;
  to.refine_stills = refine;
  auto tracker = FaceTracker::Create(to);
  if (!tracker) {
    std::fprintf(stderr, "tracker: %s\n", tracker.error().message.c_str());
    std::exit(1);
  }
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  Shape s;
  std::optional<HeadPose> pose;
  for (int i = 0; i < repeats; ++i) {
    const FaceObservation o = ObserveFace(*tracker, gray, i, i / 15.0, still, pose, {});
    if (!o.has_face()) return s;
    pose = o.pose;
    s.hf = o.landmarks_hf;
    s.pupils = o.pupils_hf;
    s.pose = o.pose;
    s.ok = true;
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string recording = "recordings/avatar_pad_track.mp4", neutral_png, neutral_video;
  int w = 480, h = 360;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--size") && i + 1 < argc) {
      if (std::sscanf(argv[++i], "%dx%d", &w, &h) != 2) return 2;
    } else if (!std::strcmp(argv[i], "--neutral-video") && i + 1 < argc) {
      neutral_video = argv[++i];
    } else if (!std::strcmp(argv[i], "--neutral") && i + 1 < argc) {
      neutral_png = argv[++i];
    } else if (argv[i][0] != '-') {
      recording = argv[i];
    } else {
      std::fprintf(stderr, "usage: %s [RECORDING] [--size WxH] [--neutral PNG] [--neutral-video CLIP]\n", argv[0]);
      return 2;
    }
  }
  // The recording's frames and the analysis of its frames as `analyze` tracks them.
  auto src = capture::OpenFrameSource(recording);
  if (!src) {
    std::fprintf(stderr, "%s\n", src.error().message.c_str());
    return 1;
  }
  std::vector<capture::Frame> frames;
  while (true) {
    auto f = (*src)->Next();
    if (!f || !f->has_value()) break;
    frames.push_back(std::move(**f));
  }
  if (frames.size() < 16) {
    std::fprintf(stderr, "%s: fewer than 16 frames\n", recording.c_str());
    return 1;
  }
  // The recording tracked as video; the neutral segment's mean shape.
  Landmarks68 clip_mean{};
  std::vector<Landmarks68> clip_hf;
  {
    auto tracker = FaceTracker::Create();
    std::optional<HeadPose> pose;
    for (size_t i = 0; i < frames.size(); ++i) {
      cv::Mat gray;
      cv::cvtColor(frames[i].image_bgr, gray, cv::COLOR_BGR2GRAY);
      const FaceObservation o =
          ObserveFace(*tracker, gray, static_cast<int>(i), frames[i].timestamp_s, false, pose, {});
      pose = o.pose;
      clip_hf.push_back(o.landmarks_hf);
    }
    for (int i = 1; i <= 15; ++i)
      for (int k = 0; k < 68; ++k) {
        clip_mean[k].x += clip_hf[i][k].x / 15;
        clip_mean[k].y += clip_hf[i][k].y / 15;
      }
  }
  // The avatar's neutral, rendered as the loop's script renders it.
  auto avatar = synth::Avatar::Build();
  if (!avatar) {
    std::fprintf(stderr, "avatar: %s\n", avatar.error().message.c_str());
    return 1;
  }
  auto hr = synth::HeadlessRenderer::Create(*avatar);
  if (!hr) {
    std::fprintf(stderr, "renderer: %s\n", hr.error().message.c_str());
    return 1;
  }
  synth::CameraOptions co;
  co.width = w;
  co.height = h;
  auto png = hr->Render(synth::AvatarFaps(DefaultPepFapTemplates(), Peps{}), synth::Camera(co));
  if (!png) {
    std::fprintf(stderr, "render: %s\n", png.error().message.c_str());
    return 1;
  }
  if (!neutral_png.empty()) {
    auto given = capture::ReadImageBgr(neutral_png);
    if (!given) {
      std::fprintf(stderr, "%s\n", given.error().message.c_str());
      return 1;
    }
    cv::Mat d;
    cv::absdiff(*png, *given, d);
    std::printf("rendered PNG vs %s: mean |diff| %.3f grey levels\n", neutral_png.c_str(), cv::mean(d)[0]);
    *png = *given;
  }
  cv::Mat frame7 = frames[7].image_bgr;
  if (!neutral_video.empty()) {  // frame 7 of another clip (e.g. a neutral clip of the avatar)
    auto nv = capture::OpenFrameSource(neutral_video);
    if (!nv) {
      std::fprintf(stderr, "%s\n", nv.error().message.c_str());
      return 1;
    }
    for (int i = 0; i <= 7; ++i) {
      auto f = (*nv)->Next();
      if (!f || !f->has_value()) {
        std::fprintf(stderr, "%s: fewer than 8 frames\n", neutral_video.c_str());
        return 1;
      }
      frame7 = (**f).image_bgr;
    }
    cv::Mat d;
    cv::absdiff(frame7, frames[7].image_bgr, d);
    std::printf("%s frame 7 vs the recording's frame 7: mean |diff| %.3f\n", neutral_video.c_str(), cv::mean(d)[0]);
  }
  {
    cv::Mat d;
    cv::absdiff(*png, frame7, d);
    std::printf("rendered PNG vs mp4 frame 7: mean |diff| %.2f grey levels, max %.0f\n",
                cv::mean(d)[0], [&] { double mx; cv::minMaxLoc(d.reshape(1), nullptr, &mx); return mx; }());
  }
  const struct { const char* name; bool still, refine; int repeats; } modes[] = {
      {"still, refined (today)", true, true, 1},
      {"still, one prediction", true, false, 1},
      {"video, first frame", false, false, 1},
      {"video, steady (8 frames)", false, false, 8},
      {"video, steady (30 frames)", false, false, 30},
  };
  const char* peps[] = {"1.1L", "1.1R", "1.2L", "1.2R", "1.3L", "1.3R", "3.1", "3.2", "3.3", "3.4", "4.1", "4.2"};
  std::printf("\n%-8s %-26s %7s %7s %7s %7s |", "source", "mode", "brows", "21/22", "chin", "mouth");
  for (const char* p : peps) std::printf(" %5s", p);
  std::printf("   (neutral segment's PEPs; then happy, surprise P-relevant 3.4 / 4.1)\n");
  const PepFapTemplates& t = DefaultPepFapTemplates();
  for (int source = 0; source < 2; ++source) {
    const cv::Mat& img = source == 0 ? *png : frame7;
    for (const auto& m : modes) {
      const Shape s = Observe(img, m.still, m.refine, m.repeats);
      if (!s.ok) {
        std::printf("%-8s %-26s (no face)\n", source == 0 ? "png" : "mp4 f7", m.name);
        continue;
      }
      double brow = 0, inner = 0;
      for (int k = 17; k <= 26; ++k) brow += (s.hf[k].y - clip_mean[k].y) / 10;
      inner = (s.hf[21].y - clip_mean[21].y + s.hf[22].y - clip_mean[22].y) / 2;
      const double chin = s.hf[8].y - clip_mean[8].y;
      double mouth = 0;
      for (int k = 48; k < 68; ++k) mouth += (s.hf[k].y - clip_mean[k].y) / 20;
      std::printf("%-8s %-26s %+7.2f %+7.2f %+7.2f %+7.2f |", source == 0 ? "png" : "mp4 f7", m.name,
                  100 * brow, 100 * inner, 100 * chin, 100 * mouth);
      std::vector<PupilPair> pupils;
      if (s.pupils) pupils.push_back(*s.pupils);
      auto face = MakeNeutralFace({s.hf}, pupils, 1.0);
      if (!face) {
        std::printf(" neutral: %s\n", face.error().message.c_str());
        continue;
      }
      if (s.pose) {  // as FaceAnalyzer::NeutralFromImages
        face->yaw_rad = ViewYaw(*s.pose);
        face->pitch_rad = ViewPitch(*s.pose);
      }
      auto an = FaceAnalyzer::Create({}, t, NeutralEstimator::Given(*face));
      if (!an) {
        std::printf(" analyzer: %s\n", an.error().message.c_str());
        continue;
      }
      std::array<double, kPepCount> seg{}, su{};
      int n = 0, ns = 0;
      for (size_t i = 0; i < frames.size(); ++i) {
        const FrameAnalysis a = an->Analyze(frames[i].image_bgr, static_cast<int>(i), frames[i].timestamp_s, false);
        const double ts = frames[i].timestamp_s;
        if (!a.has_peps) continue;
        if (ts <= 1.0 + 1e-6) {
          for (int k = 0; k < kPepCount; ++k) seg[k] += a.peps.value.values()[k];
          ++n;
        }
        if (ts >= 6.0 - 1e-6 && ts <= 7.0 + 1e-6) {
          for (int k = 0; k < kPepCount; ++k) su[k] += a.peps.value.values()[k];
          ++ns;
        }
      }
      for (const char* p : peps) std::printf(" %+5.2f", n ? seg[Index(*PepFromCode(p))] / n : NAN);
      std::printf("   su 3.1 %+5.2f 4.1 %+5.2f 1.1L %+5.2f\n", ns ? su[Index(PepId::k3_1)] / ns : NAN,
                  ns ? su[Index(PepId::k4_1)] / ns : NAN, ns ? su[Index(PepId::k1_1L)] / ns : NAN);
    }
  }
  // How the clip's own shape moves over the neutral segment (frame 0: the detection box).
  std::printf("\nrecording, frame 0 (detection) minus frames 1..15: brows %+.2f, chin %+.2f (%%)\n",
              [&] { double b = 0; for (int k = 17; k <= 26; ++k) b += (clip_hf[0][k].y - clip_mean[k].y) / 10; return 100 * b; }(),
              100 * (clip_hf[0][8].y - clip_mean[8].y));
  return 0;
}
