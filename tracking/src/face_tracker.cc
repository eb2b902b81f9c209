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
#include "padface/tracking/tracking_policy.h"
#include "mirror.h"

namespace padface::tracking {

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

}  // namespace

// The tracker: TrackingPolicy's decisions over dlib's detector and the shape
// predictor on the frame's pixels (its FrameEvidence).
struct FaceTracker::Impl final : FrameEvidence {
  explicit Impl(const TrackerOptions& o) : options(o), policy(o) {}

  TrackerOptions options;
  dlib::frontal_face_detector detector;  // this tracker's copy (its operator() is not const)
  std::shared_ptr<const ShapeModel> model;  // shared, read-only
  TrackingPolicy policy;
  bool refining_still = false;  // the frame being tracked is a refined still
  cv::Mat last_thumb;           // 16x16 of the tracked face region
  // The frame being tracked (set for the duration of Track).
  const cv::Mat* gray = nullptr;
  bool is_still = false;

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
    const double half_w = options.predict_box_px / 2, half_h = box.height * s / 2;
    const PixelRect r{std::lround(qc - half_w), std::lround(qc - half_h),
                      std::lround(qc + half_w) - 1, std::lround(qc + half_h) - 1};
    cv::Mat crop;
    std::array<Point2, kLandmarkCount> q;
    if (!refine && s >= 1) {
      // Enlarged: only the pixels the trees read, each as cv::warpAffine's
      // INTER_LINEAR would make it (LinearWarp: the same landmarks as on
      // the whole crop, without resampling its n x n pixels).
      q = model->Predict(LinearWarp(gray, m, n, n), r);
    } else {
      cv::warpAffine(gray, crop, m, cv::Size(n, n), s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR,
                     cv::BORDER_REPLICATE);
      q = model->Predict(crop, r);
    }
    if (refine) {
      // Averaging over the predictor's start: the box and the box shifted by
      // 4% of its width left, right, up and down, each on the crop and on its
      // mirror (the landmarks mirrored back, iBUG left/right pairs swapped):
      // 10 predictions. (Box scale jitter, +-6%, was tried: as good on JAFFE
      // but it shrank the synthetic-warp brow movements by half.)
      const std::array<int, kLandmarkCount>& kMirror = internal::MirroredLandmarkIndex();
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

  // HOG on a region around `box`: the best detection overlapping it (IoU >=
  // 0.25), in full-frame pixels, with its IoU with `box`.
  std::optional<FaceVerification> VerifyIn(const cv::Mat& gray, const FaceBox& box) {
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
    std::optional<FaceVerification> best;
    const FaceBox local{(box.left - roi.x) * s, (box.top - roi.y) * s, box.width * s,
                        box.height * s};
    for (const auto& d : dets) {
      const FaceBox b{static_cast<double>(d.rect.left()), static_cast<double>(d.rect.top()),
                      static_cast<double>(d.rect.width()), static_cast<double>(d.rect.height())};
      const double iou = Iou(b, local);
      if (iou >= 0.25 && (!best || d.detection_confidence > best->detection.score)) {
        FaceVerification v;
        v.detection.box = {roi.x + b.left / s, roi.y + b.top / s, b.width / s, b.height / s};
        v.detection.score = d.detection_confidence;
        v.iou = iou;
        best = v;
      }
    }
    return best;
  }

  // FrameEvidence over the frame being tracked.
  int width() const override { return gray->cols; }
  int height() const override { return gray->rows; }
  std::vector<FaceDetection> DetectFaces() override { return Detect(*gray, is_still); }
  std::optional<FaceVerification> Verify(const FaceBox& box) override {
    return VerifyIn(*gray, box);
  }
  Landmarks68 Fit(const FaceBox& box, double roll_rad) override { return Fit(*gray, box, roll_rad); }
  std::optional<double> RegionChange(const FaceBox& box) override {
    const cv::Mat thumb = Thumbnail(*gray, box);
    std::optional<double> change;
    if (!thumb.empty() && !last_thumb.empty()) {
      change = cv::norm(thumb, last_thumb, cv::NORM_L1) / thumb.total();
    }
    last_thumb = thumb;
    return change;
  }
  void RememberRegion(const FaceBox& box) override { last_thumb = Thumbnail(*gray, box); }
  void ForgetRegion() override { last_thumb = cv::Mat(); }

  TrackResult Track(const cv::Mat& image, int index, double t, bool still) {
    refining_still = still && options.refine_stills;
    const cv::Mat g = ToGray(image);
    gray = &g;
    is_still = still;
    TrackResult r = policy.Track(*this, index, t);
    gray = nullptr;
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
  auto impl = std::make_unique<Impl>(options);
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
  impl_->policy.Reset();
  impl_->ForgetRegion();
}

std::vector<FaceDetection> FaceTracker::Detect(const cv::Mat& gray, bool is_still) {
  return impl_->Detect(ToGray(gray), is_still);
}

Landmarks68 FaceTracker::FitLandmarks(const cv::Mat& gray, const FaceBox& box,
                                      std::optional<double> roll_rad) {
  impl_->refining_still = false;
  const cv::Mat g = ToGray(gray);
  if (roll_rad) return impl_->Fit(g, box, *roll_rad);
  impl_->gray = &g;
  const Landmarks68 l = TrackingPolicy::FitDetected(*impl_, box);
  impl_->gray = nullptr;
  return l;
}

FaceBox FaceTracker::BoxFromLandmarks(const Landmarks68& l) const {
  return impl_->policy.BoxFrom(l);
}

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

}  // namespace padface::tracking
