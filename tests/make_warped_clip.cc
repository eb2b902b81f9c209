// make_warped_clip OUT.mp4: the project-made regression clip with known PEPs.
// Debian's public-domain astronaut.png (Eileen Collins, NASA; python3-skimage)
// is warped piecewise-affinely, frame by frame, by the landmark displacements
// of a known PEP track (neutral, a smile that comes and goes, then surprise),
// cropped to the face and written as MPEG-4 video with:
//   OUT.mp4.json   the recording sidecar (recorded timestamps, 25 fps)
//   OUT.peps.csv   the PEP truth per frame (frame,timestamp,<18 PEP codes>)
// The displacements use the shipped PEP-to-FAP templates, as padface
// measures with them. Run once; the outputs are committed in recordings/.
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/core/io.h"
#include "padface/core/model_files.h"
#include "padface/synth/forward.h"
#include "padface/tracking/face_analyzer.h"
#include "padface/tracking/pep_measure.h"
#include "piecewise_warp.h"

namespace {

using namespace padface;
using namespace padface::tracking;
using namespace padface::synth;
using padface::capture::ReadImageBgr;

constexpr const char* kAstronaut = "/usr/lib/python3/dist-packages/skimage/data/astronaut.png";
constexpr int kFrames = 50;
constexpr double kFps = 25.0;
constexpr int kOutPx = 256;

// The PEP truth at frame `i`: piecewise-linear between keyframes.
Peps TruthAt(int i) {
  struct Key {
    int frame;
    double smile, open, brows, eyes;
  };
  static const Key keys[] = {{0, 0, 0, 0, 0},       {8, 0, 0, 0, 0},  {20, 0.6, 0, 0, 0},
                             {28, 0.6, 0, 0, 0},    {34, 0, 0, 0, 0}, {46, 0, 0.4, 0.5, 0.4},
                             {49, 0, 0.4, 0.5, 0.4}};
  size_t k = 0;
  while (k + 2 < std::size(keys) && keys[k + 1].frame <= i) ++k;
  const Key& a = keys[k];
  const Key& b = keys[k + 1];
  const double w = std::clamp(double(i - a.frame) / (b.frame - a.frame), 0.0, 1.0);
  const auto lerp = [w](double x, double y) { return x + w * (y - x); };
  const double smile = lerp(a.smile, b.smile), open = lerp(a.open, b.open);
  const double brows = lerp(a.brows, b.brows), eyes = lerp(a.eyes, b.eyes);
  Peps p;
  p[PepId::k3_2] = smile;
  p[PepId::k3_4] = 0.8 * smile;
  p[PepId::k3_1] = open;
  p[PepId::k4_1] = open;
  p[PepId::k1_1L] = p[PepId::k1_1R] = brows;
  p[PepId::k2_1L] = p[PepId::k2_1R] = eyes - 0.3 * smile;
  return p;
}

int Run(const std::string& out) {
  auto photo = ReadImageBgr(kAstronaut);
  if (!photo) {
    std::fprintf(stderr, "%s (install python3-skimage)\n", photo.error().message.c_str());
    return 1;
  }
  AnalyzerOptions still;
  still.filter = false;
  auto analyzer = FaceAnalyzer::Create(still, DefaultPepFapTemplates(),
                                       NeutralEstimator::Stranger(DefaultNeutralFacePrior()));
  if (!analyzer) return std::fprintf(stderr, "%s\n", analyzer.error().message.c_str()), 1;
  auto neutral = analyzer->NeutralFromImages({*photo}, {kAstronaut});
  if (!neutral) return std::fprintf(stderr, "%s\n", neutral.error().message.c_str()), 1;
  analyzer->Reset();
  const FrameAnalysis base = analyzer->Analyze(*photo, 0, 0, true);
  if (!base.track.landmarks_px) return std::fprintf(stderr, "no face in %s\n", kAstronaut), 1;
  const Landmarks68 l0 = *base.track.landmarks_px;
  // The crop: a square around the landmarks, 2.2 times their extent.
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const Point2& p : l0) {
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  const int side =
      std::min<int>({static_cast<int>(2.2 * std::max(x1 - x0, y1 - y0)), photo->cols, photo->rows});
  const int cx = static_cast<int>((x0 + x1) / 2), cy = static_cast<int>((y0 + y1) / 2);
  const cv::Rect crop(std::clamp(cx - side / 2, 0, photo->cols - side),
                      std::clamp(cy - side / 2, 0, photo->rows - side), side, side);
  cv::VideoWriter writer(out, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), kFps,
                         cv::Size(kOutPx, kOutPx), true);
  if (!writer.isOpened()) return std::fprintf(stderr, "%s: cannot write\n", out.c_str()), 1;
  writer.set(cv::VIDEOWRITER_PROP_QUALITY, 95);
  std::string truth = "frame,timestamp";
  for (const PepInfo& pi : PepTable()) truth += "," + std::string(pi.code);
  truth += "\n";
  nlohmann::ordered_json ts = nlohmann::ordered_json::array(),
                         idx = nlohmann::ordered_json::array();
  for (int i = 0; i < kFrames; ++i) {
    const Peps peps = TruthAt(i);
    const Landmarks68 moved =
        DisplaceLandmarks(l0, *neutral, PepsToFaps(DefaultPepFapTemplates(), peps));
    cv::Mat frame;
    cv::resize(test::WarpPiecewiseAffine(*photo, l0, moved)(crop), frame, cv::Size(kOutPx, kOutPx),
               0, 0, cv::INTER_AREA);
    writer.write(frame);
    const double t = i / kFps;
    truth += fmt::format("{},{:.6f}", i, t);
    for (const PepInfo& pi : PepTable()) truth += fmt::format(",{:.4f}", peps[pi.id]);
    truth += "\n";
    ts.push_back(t);
    idx.push_back(i);
  }
  writer.release();
  nlohmann::ordered_json sidecar;
  sidecar["schema"] = "padface.recording";
  sidecar["version"] = 1;
  sidecar["padface_version"] = PADFACE_VERSION;
  sidecar["source"] = {{"kind", "file"},
                       {"path", "astronaut.png (python3-skimage), warped by make_warped_clip"},
                       {"pixel_format", "bgr24"},
                       {"width", kOutPx},
                       {"height", kOutPx},
                       {"fps", kFps}};
  sidecar["codec"] = "MPEG-4 part 2 (mp4v)";
  sidecar["container"] = "mp4";
  sidecar["frame_count"] = kFrames;
  sidecar["timestamps_s"] = ts;
  sidecar["source_frame_index"] = idx;
  const std::string stem =
      (std::filesystem::path(out).parent_path() / std::filesystem::path(out).stem()).string();
  if (Status st = WriteFileAtomic(out + ".json", sidecar.dump(1) + "\n"); !st)
    return std::fprintf(stderr, "%s\n", st.error().message.c_str()), 1;
  if (Status st = WriteFileAtomic(stem + ".peps.csv", truth); !st)
    return std::fprintf(stderr, "%s\n", st.error().message.c_str()), 1;
  std::printf("wrote %s (+ .json) and %s.peps.csv: %d frames %dx%d\n", out.c_str(), stem.c_str(),
              kFrames, kOutPx, kOutPx);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_warped_clip OUT.mp4\n");
    return 2;
  }
  return Run(argv[1]);
}
