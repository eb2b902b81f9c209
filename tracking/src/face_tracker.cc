// FaceTracker: the translation unit that includes dlib's HOG detector (it
// costs ~20 s and 600 MB to compile; keep it the only one). The shape
// predictor is ShapeModel (shape_model.cc).
#include "padface/tracking/face_tracker.h"

#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/revision.h>
#include <dlib/opencv/cv_image.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "hash64.h"
#include "padface/core/io.h"
#include "padface/tracking/pep_measure.h"

namespace padface {

const char* TrackStateName(TrackState s) {
  switch (s) {
    case TrackState::kLost:
      return "lost";
    case TrackState::kTracking:
      return "tracking";
    case TrackState::kReacquired:
      return "reacquired";
  }
  return "?";
}

namespace {

cv::Mat ToGray(const cv::Mat& image) {
  PADFACE_CHECK(!image.empty() && image.depth() == CV_8U, "image must be 8-bit and non-empty");
  if (image.channels() == 1) return image;
  cv::Mat g;
  cv::cvtColor(image, g, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return g;
}

double Iou(const FaceBox& a, const FaceBox& b) {
  const double x0 = std::max(a.left, b.left), y0 = std::max(a.top, b.top);
  const double x1 = std::min(a.left + a.width, b.left + b.width);
  const double y1 = std::min(a.top + a.height, b.top + b.height);
  const double inter = std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0);
  const double uni = a.width * a.height + b.width * b.height - inter;
  return uni > 0 ? inter / uni : 0.0;
}

// Confidence from a HOG score: 0.73 at the detector's threshold (0), ~0.95
// at 1, 0.5 at -0.5.
double ScoreConfidence(double score) { return 1.0 / (1.0 + std::exp(-2.0 * (score + 0.5))); }

// Where the detector's box sits relative to the landmarks, in the head frame
// of the landmarks (eye-centre distance units): centre and width.
struct BoxModel {
  double cx_hf = 0.0;
  double cy_hf = -0.48;
  double width_hf = 2.44;
};

}  // namespace

struct FaceTracker::Impl {
  TrackerOptions options;
  dlib::frontal_face_detector detector;  // this tracker's copy (its operator() is not const)
  std::shared_ptr<const ShapeModel> model;  // shared, read-only
  bool refining_still = false;  // the frame being tracked is a refined still
  BoxModel box_model;
  int box_model_samples = 0;

  // Track state.
  bool tracking = false;
  Landmarks68 last_landmarks{};
  FaceBox last_box;
  double last_score = 0.0;
  int frames_since_verify = 0;
  int last_index = -1;
  double last_t = -1e300;
  std::optional<FaceBox> last_seen_box;  // after a loss, for the identity gate
  cv::Mat last_thumb;                    // 16x16 of the tracked face region

  // A 16x16 thumbnail of the box region: a scene cut or a face replaced by
  // something else changes it abruptly, while the predictor's landmarks
  // (which always look like a face) may not move at all.
  cv::Mat Thumbnail(const cv::Mat& gray, const FaceBox& box) const {
    cv::Rect roi(static_cast<int>(box.left), static_cast<int>(box.top), static_cast<int>(box.width),
                 static_cast<int>(box.height));
    roi &= cv::Rect(0, 0, gray.cols, gray.rows);
    if (roi.width < 4 || roi.height < 4) return cv::Mat();
    cv::Mat t;
    cv::resize(gray(roi), t, cv::Size(16, 16), 0, 0, cv::INTER_AREA);
    return t;
  }

  void ResetTrack() {
    tracking = false;
    last_thumb = cv::Mat();
    frames_since_verify = 0;
  }

  std::vector<FaceDetection> DetectAt(const cv::Mat& gray, double scale, bool upsample,
                                      double threshold) {
    cv::Mat img = gray;
    if (scale != 1.0) {
      cv::resize(gray, img, cv::Size(), scale, scale,
                 scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    }
    if (!img.isContinuous()) img = img.clone();
    std::vector<dlib::rect_detection> dets;
    double s = scale;
    if (upsample) {
      dlib::array2d<unsigned char> up;
      dlib::assign_image(up, dlib::cv_image<unsigned char>(img));
      dlib::pyramid_up(up);
      detector(up, dets, threshold);
      s *= 2.0;
    } else {
      detector(dlib::cv_image<unsigned char>(img), dets, threshold);
    }
    std::vector<FaceDetection> out;
    for (const auto& d : dets) {
      FaceDetection f;
      f.box = {d.rect.left() / s, d.rect.top() / s, (d.rect.width()) / s, (d.rect.height()) / s};
      f.score = d.detection_confidence;
      out.push_back(f);
    }
    std::sort(out.begin(), out.end(),
              [](const FaceDetection& a, const FaceDetection& b) { return a.score > b.score; });
    return out;
  }

  double DetectScale() const {
    return std::min(1.0, 80.0 / std::max(1.0, options.min_face_width_px));
  }

  std::vector<FaceDetection> Detect(const cv::Mat& gray, bool is_still) {
    auto dets = DetectAt(gray, DetectScale(), false, options.detect_threshold);
    if (dets.empty() && is_still && options.exhaustive_on_stills) {
      if (DetectScale() < 1.0) dets = DetectAt(gray, 1.0, false, options.detect_threshold);
      if (dets.empty() && gray.cols * gray.rows <= 2000 * 2000) {
        dets = DetectAt(gray, 1.0, true, options.detect_threshold);
      }
    }
    return dets;
  }

  // Shape prediction in `box`, on a crop resampled so the box is
  // predict_box_px wide and rotated by -roll_rad so the face is upright (the
  // predictor is trained on upright faces and is not rotation-equivariant).
  Landmarks68 Fit(const cv::Mat& gray, const FaceBox& box, double roll_rad = 0.0) {
    Landmarks68 l{};
    const bool refine = refining_still;
    if (!refine && std::abs(roll_rad) < 0.1 && box.width >= options.direct_min_box_px) {
      // Upright and large enough: predict on the frame itself (no copy).
      const PixelRect r{std::lround(box.left), std::lround(box.top),
                        std::lround(box.left + box.width) - 1, std::lround(box.top + box.height) - 1};
      return model->Predict(gray, r);
    }
    const double s = options.predict_box_px / std::max(1.0, box.width);
    const double side = options.predict_box_px * 1.5;  // crop: the box plus a margin
    const int n = static_cast<int>(std::ceil(side));
    const double c = std::cos(roll_rad), sn = std::sin(roll_rad);
    const double cx = box.cx(), cy = box.cy(), qc = n / 2.0;
    // crop = s * R(-roll) * (p - centre) + qc
    cv::Matx23d m(s * c, s * sn, 0, -s * sn, s * c, 0);
    m(0, 2) = qc - (m(0, 0) * cx + m(0, 1) * cy);
    m(1, 2) = qc - (m(1, 0) * cx + m(1, 1) * cy);
    cv::Mat crop;
    cv::warpAffine(gray, crop, m, cv::Size(n, n), s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR,
                   cv::BORDER_REPLICATE);
    const double half_w = options.predict_box_px / 2, half_h = box.height * s / 2;
    const PixelRect r{std::lround(qc - half_w), std::lround(qc - half_h),
                      std::lround(qc + half_w) - 1, std::lround(qc + half_h) - 1};
    std::array<Point2, kLandmarkCount> q = model->Predict(crop, r);
    if (refine) {
      // Averaging over the predictor's start: the box and the box shifted by
      // 4% of its width left, right, up and down, each on the crop and on its
      // mirror (the landmarks mirrored back, iBUG left/right pairs swapped):
      // 10 predictions. (Box scale jitter, +-6%, was tried: as good on JAFFE
      // but it shrank the synthetic-warp brow movements by half.)
      static const std::array<int, kLandmarkCount> kMirror = [] {
        std::array<int, kLandmarkCount> m{};
        for (int i = 0; i < kLandmarkCount; ++i) m[i] = i;
        const int pairs[][2] = {{0, 16},  {1, 15},  {2, 14},  {3, 13},  {4, 12},  {5, 11},
                                {6, 10},  {7, 9},   {17, 26}, {18, 25}, {19, 24}, {20, 23},
                                {21, 22}, {31, 35}, {32, 34}, {36, 45}, {37, 44}, {38, 43},
                                {39, 42}, {40, 47}, {41, 46}, {48, 54}, {49, 53}, {50, 52},
                                {55, 59}, {56, 58}, {60, 64}, {61, 63}, {65, 67}};
        for (const auto& p : pairs) {
          m[p[0]] = p[1];
          m[p[1]] = p[0];
        }
        return m;
      }();
      cv::Mat flipped;
      cv::flip(crop, flipped, 1);
      std::array<Point2, kLandmarkCount> sum{};
      int count = 0;
      const double shifts[5][2] = {{0, 0}, {0.04, 0}, {-0.04, 0}, {0, 0.04}, {0, -0.04}};
      for (const auto& sh : shifts) {
        const long width = r.right - r.left + 1;  // dlib's rectangle::width()
        const long dx = std::lround(sh[0] * width), dy = std::lround(sh[1] * width);
        const PixelRect rk{r.left + dx, r.top + dy, r.right + dx, r.bottom + dy};
        const PixelRect rf{n - 1 - rk.right, rk.top, n - 1 - rk.left, rk.bottom};
        const Landmarks68 a = model->Predict(crop, rk);
        const Landmarks68 f = model->Predict(flipped, rf);
        for (int i = 0; i < kLandmarkCount; ++i) {
          const Point2& pf = f[kMirror[i]];
          sum[i].x += a[i].x + (n - 1 - pf.x);
          sum[i].y += a[i].y + pf.y;
        }
        count += 2;
      }
      for (int i = 0; i < kLandmarkCount; ++i) q[i] = {sum[i].x / count, sum[i].y / count};
    }
    for (int i = 0; i < kLandmarkCount; ++i) {
      const double u = (q[i].x - qc) / s, v = (q[i].y - qc) / s;
      l[i] = {cx + c * u - sn * v, cy + sn * u + c * v};
    }
    return l;
  }

  // Fit in a detector box: a first fit gives the roll, a second fits the
  // upright face when the head is tilted.
  // Upright first; when the head is tilted, refit twice in the box and roll
  // the previous fit implies (the detector's box is poor for tilted faces).
  Landmarks68 FitDetected(const cv::Mat& gray, const FaceBox& box) {
    Landmarks68 l = Fit(gray, box, 0.0);
    for (int pass = 0; pass < 2; ++pass) {
      const double roll = HeadFrameOf(l).roll_rad;
      if (std::abs(roll) < 0.1) break;
      l = Fit(gray, box, roll);
    }
    return l;
  }

  FaceBox BoxFrom(const Landmarks68& l) const {
    const HeadFrameTransform t = HeadFrameOf(l);
    const Point2 c = FromHeadFrame(t, Point2{box_model.cx_hf, box_model.cy_hf});
    const double w = box_model.width_hf * t.scale_px;
    return {c.x - w / 2, c.y - w / 2, w, w};
  }

  // Learns the detector's framing from a detection and the landmarks fitted
  // in it (running mean, first 50 detections).
  void LearnBoxModel(const FaceBox& det, const Landmarks68& l) {
    const HeadFrameTransform t = HeadFrameOf(l);
    const Point2 c = ToHeadFrame(t, Point2{det.cx(), det.cy()});
    const double w = det.width / t.scale_px;
    if (!(w > 1.0 && w < 5.0)) return;  // implausible fit
    if (box_model_samples < 50) ++box_model_samples;
    const double a = 1.0 / box_model_samples;
    box_model.cx_hf += a * (c.x - box_model.cx_hf);
    box_model.cy_hf += a * (c.y - box_model.cy_hf);
    box_model.width_hf += a * (w - box_model.width_hf);
  }

  // HOG on a region around `box`: the best detection overlapping it (IoU >=
  // 0.25), in full-frame pixels, with its IoU with `box`.
  struct Verified {
    FaceDetection det;
    double iou = 0;
  };
  std::optional<Verified> Verify(const cv::Mat& gray, const FaceBox& box) {
    const double margin = 0.3 * box.width;
    cv::Rect roi(static_cast<int>(box.left - margin), static_cast<int>(box.top - margin),
                 static_cast<int>(box.width + 2 * margin),
                 static_cast<int>(box.height + 2 * margin));
    roi &= cv::Rect(0, 0, gray.cols, gray.rows);
    if (roi.width < 20 || roi.height < 20) return std::nullopt;
    const double s = 92.0 / std::max(1.0, box.width);  // HOG window: 80 px
    cv::Mat crop;
    cv::resize(gray(roi), crop, cv::Size(), s, s, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    std::vector<dlib::rect_detection> dets;
    detector(dlib::cv_image<unsigned char>(crop), dets, options.verify_threshold);
    std::optional<Verified> best;
    const FaceBox local{(box.left - roi.x) * s, (box.top - roi.y) * s, box.width * s,
                        box.height * s};
    for (const auto& d : dets) {
      const FaceBox b{static_cast<double>(d.rect.left()), static_cast<double>(d.rect.top()),
                      static_cast<double>(d.rect.width()), static_cast<double>(d.rect.height())};
      const double iou = Iou(b, local);
      if (iou >= 0.25 && (!best || d.detection_confidence > best->det.score)) {
        Verified v;
        v.det.box = {roi.x + b.left / s, roi.y + b.top / s, b.width / s, b.height / s};
        v.det.score = d.detection_confidence;
        v.iou = iou;
        best = v;
      }
    }
    return best;
  }

  // Full detection; picks the same person where possible.
  std::optional<FaceDetection> Acquire(const cv::Mat& gray, bool is_still, TrackResult* r) {
    auto dets = Detect(gray, is_still);
    r->detection_ran = true;
    r->faces_detected = static_cast<int>(dets.size());
    if (dets.empty()) return std::nullopt;
    if (last_seen_box) {
      const FaceBox& lb = *last_seen_box;
      const FaceDetection* nearest = nullptr;
      double best_d = 1e300;
      for (const auto& d : dets) {
        const double dist = std::hypot(d.box.cx() - lb.cx(), d.box.cy() - lb.cy()) / lb.width;
        const double size = std::abs(std::log(d.box.width / lb.width));
        if (dist < options.reacquire_gate_face_widths && size < 0.5 && dist < best_d) {
          best_d = dist;
          nearest = &d;
        }
      }
      if (nearest) return *nearest;
    }
    return dets.front();
  }

  bool LandmarksInImage(const Landmarks68& l, const cv::Mat& gray) const {
    int inside = 0;
    for (const Point2& p : l) {
      if (p.x >= 0 && p.y >= 0 && p.x < gray.cols && p.y < gray.rows) ++inside;
    }
    return inside >= 48;
  }

  TrackResult Track(const cv::Mat& image, int index, double t, bool is_still) {
    PADFACE_CHECK(index > last_index, "frame indices must increase");
    PADFACE_CHECK(t >= last_t, "timestamps must not decrease");
    refining_still = is_still && options.refine_stills;
    last_index = index;
    last_t = t;
    const cv::Mat gray = ToGray(image);
    TrackResult r;
    r.frame_index = index;
    r.timestamp_s = t;

    if (tracking) {
      const FaceBox box = BoxFrom(last_landmarks);
      Landmarks68 l = Fit(gray, box, HeadFrameOf(last_landmarks).roll_rad);
      const FaceBox nb = BoxFrom(l);
      const double jump = std::hypot(nb.cx() - box.cx(), nb.cy() - box.cy()) / box.width;
      const double scale = std::abs(std::log(nb.width / box.width));
      const cv::Mat thumb = Thumbnail(gray, box);
      const bool cut =
          !thumb.empty() && !last_thumb.empty() &&
          cv::norm(thumb, last_thumb, cv::NORM_L1) / thumb.total() > options.max_region_change;
      last_thumb = thumb;
      const bool suspicious = jump > options.max_jump_face_widths ||
                              scale > std::log1p(options.max_scale_change) ||
                              !LandmarksInImage(l, gray) || cut;
      ++frames_since_verify;
      bool keep = true;
      if (suspicious || frames_since_verify >= options.verify_interval_frames) {
        r.verification_ran = true;
        const auto ver = suspicious ? std::nullopt : Verify(gray, nb);
        if (ver) {
          last_score = ver->det.score;
          frames_since_verify = 0;
          if (ver->iou < 0.5) {
            // The landmarks drift off the face the detector sees: re-anchor.
            l = FitDetected(gray, ver->det.box);
            r.box = ver->det.box;
            r.reanchored = true;
          }
        } else {
          // Failed: look again in the whole frame, near the tracked face.
          last_seen_box = nb;
          auto det = Acquire(gray, is_still, &r);
          if (det) {
            const double dist =
                std::hypot(det->box.cx() - nb.cx(), det->box.cy() - nb.cy()) / nb.width;
            l = FitDetected(gray, det->box);
            LearnBoxModel(det->box, l);
            r.reanchored = true;
            last_score = det->score;
            frames_since_verify = 0;
            r.box = det->box;
            keep = dist < options.reacquire_gate_face_widths;
            if (!keep) {
              // Another face: a new track starts here.
              last_landmarks = l;
              last_box = det->box;
              r.state = TrackState::kReacquired;
              r.confidence = ScoreConfidence(last_score);
              r.landmarks_px = l;
              return r;
            }
          } else {
            keep = false;
          }
        }
      }
      if (keep) {
        last_landmarks = l;
        last_box = r.box.width > 0 ? r.box : box;
        r.state = TrackState::kTracking;
        r.box = last_box;
        r.confidence =
            ScoreConfidence(last_score) * std::max(0.5, 1.0 - 0.03 * frames_since_verify);
        r.landmarks_px = l;
        return r;
      }
      ResetTrack();
      r.state = TrackState::kLost;
      r.confidence = 0;
      return r;
    }

    auto det = Acquire(gray, is_still, &r);
    if (!det) {
      r.state = TrackState::kLost;
      return r;
    }
    Landmarks68 l = FitDetected(gray, det->box);
    LearnBoxModel(det->box, l);
    tracking = true;
    last_landmarks = l;
    last_box = det->box;
    last_seen_box = det->box;
    last_score = det->score;
    frames_since_verify = 0;
    last_thumb = Thumbnail(gray, BoxFrom(l));
    r.state = TrackState::kReacquired;
    r.box = det->box;
    r.confidence = ScoreConfidence(det->score);
    r.landmarks_px = l;
    return r;
  }
};

namespace {

// The detector cache: magic, then the 64-bit hash of the payload (dlib's
// serialisation of the decoded detector).
constexpr char kDetectorMagic[8] = {'P', 'A', 'D', 'F', 'H', 'O', 'G', '\n'};

// dlib's frontal face detector, from the cache when it is valid, else
// decoded from the compressed model compiled into dlib and cached.
dlib::frontal_face_detector LoadDetector(const std::string& cache_dir, FaceDetectorLoadInfo* info) {
  const auto t0 = std::chrono::steady_clock::now();
  dlib::frontal_face_detector d;
  info->cache_path = FaceDetectorCachePath(cache_dir);
  info->from_cache = false;
  std::string file;
  if (!info->cache_path.empty()) {
    std::ifstream in(info->cache_path, std::ios::binary);
    file.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  if (file.size() > 16 && std::memcmp(file.data(), kDetectorMagic, 8) == 0) {
    uint64_t want;
    std::memcpy(&want, file.data() + 8, 8);
    Hash64 h;
    h.Update(reinterpret_cast<const unsigned char*>(file.data()) + 16, file.size() - 16);
    if (h.Final() == want) {
      try {
        std::istringstream payload(file.substr(16));
        dlib::deserialize(d, payload);
        info->from_cache = true;
      } catch (const std::exception&) {
        info->from_cache = false;
      }
    }
  }
  if (!info->from_cache) {
    d = dlib::get_frontal_face_detector();
    if (!info->cache_path.empty()) {
      std::ostringstream payload;
      dlib::serialize(d, payload);
      const std::string bytes = payload.str();
      Hash64 h;
      h.Update(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
      const uint64_t hash = h.Final();
      std::error_code ec;
      std::filesystem::create_directories(cache_dir, ec);
      // Best effort: without a cache the next process decodes again.
      (void)WriteFileAtomic(info->cache_path, std::string(kDetectorMagic, 8) +
                                                  std::string(reinterpret_cast<const char*>(&hash), 8) +
                                                  bytes);
    }
  }
  info->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

// The process-wide detector the trackers copy (loaded by the first).
const dlib::frontal_face_detector& SharedDetector() {
  static const dlib::frontal_face_detector d = [] {
    FaceDetectorLoadInfo info;
    return LoadDetector(DefaultShapeCacheDir(), &info);
  }();
  return d;
}

Status CheckTrackerOptions(const TrackerOptions& options) {
  if (!(options.min_face_width_px > 0) || options.verify_interval_frames < 1 ||
      !(options.predict_box_px >= 64)) {
    return Error{
        "tracker options: min_face_width_px > 0, verify_interval_frames >= 1 and "
        "predict_box_px >= 64 are required"};
  }
  return Status{};
}
}  // namespace

Expected<FaceTracker> FaceTracker::Create(const TrackerOptions& options) {
  if (Status s = CheckTrackerOptions(options); !s.ok()) return s.error();
  auto model = ShapeModel::Shared(options.shape_model_path);
  if (!model) return model.error();
  return Create(options, *model);
}

Expected<FaceTracker> FaceTracker::Create(const TrackerOptions& options,
                                          std::shared_ptr<const ShapeModel> model) {
  if (Status s = CheckTrackerOptions(options); !s.ok()) return s.error();
  PADFACE_CHECK(model != nullptr, "FaceTracker::Create needs a shape model");
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->model = std::move(model);
  impl->detector = SharedDetector();  // a copy: a few hundred KB of filters
  return FaceTracker(std::move(impl));
}

FaceTracker::FaceTracker(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FaceTracker::FaceTracker(FaceTracker&&) noexcept = default;
FaceTracker& FaceTracker::operator=(FaceTracker&&) noexcept = default;
FaceTracker::~FaceTracker() = default;

TrackResult FaceTracker::Track(const cv::Mat& image, int frame_index, double timestamp_s,
                               bool is_still) {
  return impl_->Track(image, frame_index, timestamp_s, is_still);
}

void FaceTracker::Reset() {
  impl_->ResetTrack();
  impl_->last_seen_box.reset();
  impl_->last_index = -1;
  impl_->last_t = -1e300;
}

std::vector<FaceDetection> FaceTracker::Detect(const cv::Mat& gray, bool is_still) {
  return impl_->Detect(ToGray(gray), is_still);
}

Landmarks68 FaceTracker::FitLandmarks(const cv::Mat& gray, const FaceBox& box,
                                      std::optional<double> roll_rad) {
  impl_->refining_still = false;
  if (roll_rad) return impl_->Fit(ToGray(gray), box, *roll_rad);
  return impl_->FitDetected(ToGray(gray), box);
}

FaceBox FaceTracker::BoxFromLandmarks(const Landmarks68& l) const { return impl_->BoxFrom(l); }

const TrackerOptions& FaceTracker::options() const { return impl_->options; }

std::string FaceDetectorCachePath(const std::string& cache_dir) {
  if (cache_dir.empty()) return "";
  return (std::filesystem::path(cache_dir) /
          ("frontal_face_detector-dlib" + std::to_string(DLIB_MAJOR_VERSION) + "." +
           std::to_string(DLIB_MINOR_VERSION) + "." + std::to_string(DLIB_PATCH_VERSION) +
           ".v1.padface-hog"))
      .string();
}

FaceDetectorLoadInfo LoadFaceDetector(const std::string& cache_dir) {
  FaceDetectorLoadInfo info;
  const dlib::frontal_face_detector d = LoadDetector(cache_dir, &info);
  std::ostringstream out;
  dlib::serialize(d, out);
  info.serialized = out.str();
  return info;
}

}  // namespace padface
