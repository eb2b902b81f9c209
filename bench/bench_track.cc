// padface_bench_track [CLIP]: throughput of tracking on a 640x480 clip, on
// one core, with every compared figure measured in this one run:
//   floor     decode + one shape prediction per frame (fixed box)
//   naive     decode + HOG detection on the full frame + shape prediction,
//             every frame (how dlib is usually called)
//   tracker   decode + FaceTracker (box reuse, periodic verification)
//   tracker_nv  the same without the periodic HOG verification
//   floor_rs  the floor's one prediction on the tracker's resampled crop
//   track     decode + the whole `padface track` pipeline (tracker, head
//             pose, pupils, neutral, 18 PEPs, One Euro)
//   analyze   decode + the per-frame work of `padface analyze`: the
//             FramePipeline it runs (track, then PAD with covariance by the
//             Ceres inverse under the temporal prior, the shipped model) and
//             the CSV row (not written: the disk is not measured)
// plus the start-up time to the first analysed frame and the peak resident
// memory after 1 and after 4 passes over the clip (it must not grow).
// The clip (default: ../shared/data/videos/clips/WolfgangLanger_Pexels.mp4,
// 640x360) is letterboxed to 640x480 and re-encoded once to a temporary
// file, so every variant decodes the same 640x480 video.
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "padface/runtime/frame_pipeline.h"
#include "padface/capture/frame_source.h"
#include "padface/tracking/face_analyzer.h"
#include "padface/tracking/shape_model.h"

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace padface;
  using namespace padface::tracking;
  using padface::capture::Frame;
  using padface::capture::OpenFrameSource;
  const auto t_start = Clock::now();
  cv::setNumThreads(1);
  std::string clip = argc > 1 ? argv[1] : std::string(PADFACE_BENCH_DATA_ROOT) + "/videos/clips/WolfgangLanger_Pexels.mp4";
  const std::string tmp = (std::filesystem::temp_directory_path() /
                           ("padface_bench_640x480_" + std::to_string(::getpid()) + ".avi")).string();
  int frames_written = 0;
  {
    auto src = OpenFrameSource(clip);
    if (!src) {
      std::fprintf(stderr, "bench_track: %s\n", src.error().message.c_str());
      return 1;
    }
    cv::VideoWriter w(tmp, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(640, 480));
    while (true) {
      auto f = (*src)->Next();
      if (!f || !f->has_value()) break;
      const cv::Mat& im = (*f)->image_bgr;
      const double s = std::min(640.0 / im.cols, 480.0 / im.rows);
      cv::Mat r, canvas(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
      cv::resize(im, r, cv::Size(), s, s, cv::INTER_AREA);
      r.copyTo(canvas(cv::Rect((640 - r.cols) / 2, (480 - r.rows) / 2, r.cols, r.rows)));
      w.write(canvas);
      ++frames_written;
    }
  }
  std::printf("clip: %s letterboxed to 640x480 MJPEG, %d frames; OpenCV threads: 1\n", clip.c_str(), frames_written);

  const PepFapTemplates& tpl = DefaultPepFapTemplates();
  // Each variant runs `rounds` times, interleaved with the others; the best
  // round counts (the machine is shared: the best round is the least
  // disturbed one).
  const auto time_once = [&](int max_frames, auto&& per_frame, int* frames) {
    auto src = OpenFrameSource(tmp);
    if (!src) return 1e9;
    int n = 0;
    const auto t0 = Clock::now();
    while (n < max_frames) {
      auto f = (*src)->Next();
      if (!f || !f->has_value()) break;
      per_frame(**f);
      ++n;
    }
    *frames = n;
    return Seconds(t0, Clock::now()) / std::max(1, n);
  };
  // Start-up: creating the analyzer (loading the shape model) to the first
  // analysed frame of `track` (decoder open, first full detection).
  const auto t_create = Clock::now();
  auto analyzer = FaceAnalyzer::Create(AnalyzerOptions{}, tpl, NeutralEstimator::Stranger(DefaultNeutralFacePrior()));
  if (!analyzer) {
    std::fprintf(stderr, "bench_track: %s\n", analyzer.error().message.c_str());
    return 1;
  }
  {
    auto src = OpenFrameSource(tmp);
    auto f = (*src)->Next();
    const FrameAnalysis a = analyzer->Analyze((**f).image_bgr, 0, 0.0, false);
    std::printf("start-up to the first analysed frame (model load, decoder open, first detection): %.3f s "
                "(%s); process start incl. writing the 640x480 clip: %.3f s\n",
                Seconds(t_create, Clock::now()), a.has_peps ? "face found" : "no face",
                Seconds(t_start, Clock::now()));
  }
  {
    // The analyzer above took the process-wide model (ShapeModel::Shared);
    // these load it again on their own: from the cache, and from the .dat
    // parsed by dlib (what every tracker did before the cache).
    auto cached = ShapeModel::Load(kDefaultShapeModelPath, DefaultShapeCacheDir());
    auto parsed = ShapeModel::Load(kDefaultShapeModelPath, "");
    if (!cached || !parsed) {
      std::fprintf(stderr, "bench_track: %s\n",
                   (cached ? parsed.error() : cached.error()).message.c_str());
      return 1;
    }
    std::printf("loading the 68-point shape model alone: %.3f s from its cache (%s, %s, %s), %.3f s "
                "from the .dat parsed by dlib\n",
                (*cached)->load_info().seconds, ShapeModelSourceName((*cached)->load_info().source),
                (*cached)->load_info().cache_path.c_str(),
                (*cached)->load_info().huge_pages ? "read into huge pages" : "memory-mapped",
                (*parsed)->load_info().seconds);
  }
  // The floor predicts on the frame directly (no resampling), the cheapest
  // possible call of the shape predictor.
  TrackerOptions direct;
  direct.direct_min_box_px = 0;
  auto floor_tracker = FaceTracker::Create(direct);
  // The same one prediction on the resampled crop the tracker uses for faces
  // narrower than direct_min_box_px or tilted (a 384 px square: since
  // session 15 only the pixels the trees read, LinearWarp, for enlarged
  // faces; cv::warpAffine for shrunk ones), forced here whatever the face's
  // size.
  TrackerOptions always_crop;
  always_crop.direct_min_box_px = 1e9;
  auto crop_tracker = FaceTracker::Create(always_crop);
  auto tracker = FaceTracker::Create();
  // The tracker without its periodic HOG verification: the difference is
  // what verification costs per frame.
  TrackerOptions no_verify;
  no_verify.verify_interval_frames = 1 << 30;
  auto unverified_tracker = FaceTracker::Create(no_verify);
  cv::Mat gray;
  // The floor's fixed box: the first frame's detection.
  FaceBox box;
  {
    auto src = OpenFrameSource(tmp);
    auto f = (*src)->Next();
    cv::cvtColor((**f).image_bgr, gray, cv::COLOR_BGR2GRAY);
    auto d = tracker->Detect(gray);
    if (d.empty()) {
      std::fprintf(stderr, "bench_track: no face in the first frame\n");
      return 1;
    }
    box = d.front().box;
  }
  TrackerOptions full_res;
  full_res.min_face_width_px = 80;  // detector at full resolution
  auto naive_tracker = FaceTracker::Create(full_res);
  const int naive_frames = std::min(frames_written, 80);
  auto pipeline = runtime::FramePipeline::Create(runtime::PipelineOptions{}, tpl, DefaultPadPepModel(), false);
  if (!pipeline) {
    std::fprintf(stderr, "bench_track: %s\n", pipeline.error().message.c_str());
    return 1;
  }
  const int rounds = 3;
  double best[8] = {1e9, 1e9, 1e9, 1e9, 1e9, 1e9, 1e9, 1e9};
  int counts[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  size_t csv_bytes = 0;
  for (int round = 0; round < rounds; ++round) {
    best[0] = std::min(best[0], time_once(frames_written, [&](const Frame&) {}, &counts[0]));
    best[1] = std::min(best[1], time_once(frames_written, [&](const Frame& f) {
      cv::cvtColor(f.image_bgr, gray, cv::COLOR_BGR2GRAY);
      (void)floor_tracker->FitLandmarks(gray, box, 0.0);  // exactly one prediction
    }, &counts[1]));
    best[2] = std::min(best[2], time_once(naive_frames, [&](const Frame& f) {
      cv::cvtColor(f.image_bgr, gray, cv::COLOR_BGR2GRAY);
      auto d = naive_tracker->Detect(gray);
      if (!d.empty()) (void)naive_tracker->FitLandmarks(gray, d.front().box, 0.0);
    }, &counts[2]));
    tracker->Reset();
    best[3] = std::min(best[3], time_once(frames_written, [&](const Frame& f) {
      (void)tracker->Track(f.image_bgr, f.index, f.timestamp_s);
    }, &counts[3]));
    analyzer->Reset();
    best[4] = std::min(best[4], time_once(frames_written, [&](const Frame& f) {
      (void)analyzer->Analyze(f.image_bgr, f.index, f.timestamp_s, false);
    }, &counts[4]));
    pipeline->Reset();
    best[5] = std::min(best[5], time_once(frames_written, [&](const Frame& f) {
      auto p = pipeline->Process(f);
      if (p) csv_bytes += runtime::PadCsvRow(f, *p).size();
    }, &counts[5]));
    best[6] = std::min(best[6], time_once(frames_written, [&](const Frame& f) {
      cv::cvtColor(f.image_bgr, gray, cv::COLOR_BGR2GRAY);
      (void)crop_tracker->FitLandmarks(gray, box, 0.0);
    }, &counts[6]));
    unverified_tracker->Reset();
    best[7] = std::min(best[7], time_once(frames_written, [&](const Frame& f) {
      (void)unverified_tracker->Track(f.image_bgr, f.index, f.timestamp_s);
    }, &counts[7]));
  }
  const char* names[8] = {"decode", "floor", "naive", "tracker", "track", "analyze", "floor_rs",
                          "tracker_nv"};
  std::printf("throughput (one core, best of %d interleaved rounds):\n", rounds);
  for (int k = 0; k < 8; ++k) {
    std::printf("  %-8s %4d frames  %7.2f ms/frame  %7.1f fps\n", names[k], counts[k], 1000 * best[k], 1 / best[k]);
  }
  const double decode = 1 / best[0], floor = 1 / best[1], naive = 1 / best[2], trk = 1 / best[3],
               track = 1 / best[4];
  std::printf("ratios: track / naive = %.1fx (target >= 10x); floor / track = %.2fx (target <= 2x); "
              "tracker / naive = %.1fx; floor / tracker = %.2fx; naive / floor = %.1fx (the ceiling of "
              "track / naive); decode alone %.1f fps\n",
              track / naive, floor / track, trk / naive, floor / trk, floor / naive, decode);
  std::printf("where tracker's time over the floor goes (ms/frame): HOG verification every %d "
              "frames %.2f (tracker - tracker_nv); the rest of FaceTracker::Track (region "
              "thumbnail, policy, box, and the resampled crop on frames that need one) %.2f "
              "(tracker_nv - floor); "
              "tracker / floor = %.2fx, without verification %.2fx. A resampled crop, when the "
              "tracker makes one (faces under %.0f px wide, here %.0f px, or tilted over ~6 "
              "degrees), costs %.2f ms more than predicting on the frame (floor_rs - floor)\n",
              TrackerOptions().verify_interval_frames, 1000 * (best[3] - best[7]),
              1000 * (best[7] - best[1]), best[3] / best[1], best[7] / best[1],
              TrackerOptions().direct_min_box_px, box.width, 1000 * (best[6] - best[1]));
  std::printf("analyze end to end (decode, track, PEPs, PAD with sigmas, CSV row): %.1f fps; the PAD "
              "inverse and the row add %.2f ms/frame to track (%zu CSV bytes formatted)\n",
              1 / best[5], 1000 * (best[5] - best[4]), csv_bytes);

  // Peak memory must not grow with clip length: 1 pass, then 3 more.
  analyzer->Reset();
  double t_offset = 0;
  int idx = 0;
  const auto pass = [&]() {
    auto src = OpenFrameSource(tmp);
    double last = 0;
    while (true) {
      auto f = (*src)->Next();
      if (!f || !f->has_value()) break;
      last = (**f).timestamp_s;
      (void)analyzer->Analyze((**f).image_bgr, idx++, t_offset + last, false);
    }
    t_offset += last + 0.04;
  };
  pass();
  const double rss1 = PeakRssMb();
  for (int k = 0; k < 3; ++k) pass();
  const double rss4 = PeakRssMb();
  std::printf("peak resident memory (one shape model shared by this process's 5 trackers): %.1f MB after 1 "
              "pass (%d frames), %.1f MB after 4 passes (%d frames): growth %.1f MB\n",
              rss1, frames_written, rss4, idx, rss4 - rss1);
  std::filesystem::remove(tmp);
  return 0;
}
