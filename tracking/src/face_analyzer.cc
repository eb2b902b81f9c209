#include "padface/tracking/face_analyzer.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace padface::tracking {

Expected<FaceAnalyzer> FaceAnalyzer::Create(const AnalyzerOptions& options,
                                            const PepFapTemplates& templates,
                                            NeutralEstimator neutral) {
  auto tracker = FaceTracker::Create(options.tracker);
  if (!tracker) return tracker.error();
  return FaceAnalyzer(options, templates, std::move(*tracker), std::move(neutral));
}

FaceAnalyzer::FaceAnalyzer(AnalyzerOptions o, PepFapTemplates t, FaceTracker tracker,
                           NeutralEstimator n)
    : o_(std::move(o)), templates_(std::move(t)), tracker_(std::move(tracker)),
      neutral_(std::move(n)), filter_(o_.filter_options) {}

const NeutralFace& FaceAnalyzer::WithPepSd(const NeutralFace& n) {
  if (n.pep_sd || n.uncertainty_hf.empty() || o_.measure.neutral_noise_reference_sd <= 0) return n;
  const auto same = [&](const NeutralFace& m) {
    if (m.yaw_rad != n.yaw_rad || m.pitch_rad != n.pitch_rad || m.confidence != n.confidence ||
        m.uncertainty_hf.size() != n.uncertainty_hf.size() ||
        m.pupils_hf.has_value() != n.pupils_hf.has_value()) {
      return false;
    }
    for (size_t k = 0; k < m.uncertainty_hf.size(); ++k) {
      if (m.uncertainty_hf[k].variance != n.uncertainty_hf[k].variance) return false;
    }
    if (n.pupils_hf && (m.pupils_hf->left.x != n.pupils_hf->left.x ||
                        m.pupils_hf->left.y != n.pupils_hf->left.y ||
                        m.pupils_hf->right.x != n.pupils_hf->right.x ||
                        m.pupils_hf->right.y != n.pupils_hf->right.y)) {
      return false;
    }
    for (int i = 0; i < kLandmarkCount; ++i) {
      if (m.landmarks_hf[i].x != n.landmarks_hf[i].x || m.landmarks_hf[i].y != n.landmarks_hf[i].y) {
        return false;
      }
    }
    return true;
  };
  if (!measured_neutral_ || !same(*measured_neutral_)) {
    measured_neutral_ = n;
    Peps pair_correlation{};
    const bool pairs = o_.measure.neutral_noise_pair_correlation;  // else not used
    const bool full = o_.measure.neutral_noise_full_covariance;     // else not used
    auto correlation =
        full ? std::make_shared<std::array<double, kPepCount * kPepCount>>() : nullptr;
    measured_neutral_->pep_sd = NeutralPepSd(n, n.uncertainty_hf, templates_, o_.measure,
                                             pairs ? &pair_correlation : nullptr,
                                             correlation.get());
    if (pairs) measured_neutral_->pep_pair_correlation = pair_correlation;
    if (full) measured_neutral_->pep_correlation = std::move(correlation);
  }
  return *measured_neutral_;
}

void FaceAnalyzer::Reset() {
  tracker_.Reset();
  filter_.Reset();
  neutral_.Reset();
  last_pose_.reset();
  measured_neutral_.reset();
}

TrackedFrame FaceAnalyzer::Observe(const cv::Mat& image, int index, double t, bool is_still) {
  TrackedFrame f;
  if (image.channels() == 1) {
    f.gray = image;
  } else {
    cv::cvtColor(image, f.gray, cv::COLOR_BGR2GRAY);
  }
  f.index = index;
  f.t = t;
  f.is_still = is_still;
  f.seen = ObserveTrack(tracker_, f.gray, index, t, is_still, last_pose_, o_.observation());
  last_pose_ = f.seen.pose;  // none without landmarks (ObserveTrack sets it only with them)
  return f;
}

FrameAnalysis FaceAnalyzer::Measure(TrackedFrame f) {
  const double t = f.t;
  const bool is_still = f.is_still;
  FrameAnalysis a;
  FaceObservation& seen = f.seen;
  CompleteObservation(f.gray, o_.observation(), &seen);  // the pupils, the head frame
  a.track = std::move(seen.track);
  a.neutral_mode = neutral_.mode();
  if (!a.track.landmarks_px) {
    filter_.Reset();
    return a;
  }
  const Landmarks68& l = *a.track.landmarks_px;
  if (a.track.state == TrackState::kReacquired) filter_.Reset();
  a.pose = seen.pose;
  a.pupils_px = seen.pupils_px;
  neutral_.Observe(t, seen.landmarks_hf, seen.pupils_hf, a.pose, a.track.confidence, is_still);
  a.neutral_mode = neutral_.mode();
  const auto& neutral = neutral_.Current();
  if (!neutral) return a;

  PepMeasureExtras extras;
  extras.pupils_px = a.pupils_px;
  extras.pose = a.pose;
  extras.landmark_confidence = a.track.confidence;
  extras.lips_apart = seen.lips_apart;
  PepMeasurement measured = MeasurePeps(l, WithPepSd(*neutral), templates_, extras, o_.measure);
  a.observed_faps = measured.observed_faps;
  PepObservation obs = std::move(measured.observation);
  if (o_.filter && !is_still) obs = filter_.Apply(t, obs);
  a.peps = obs;
  a.has_peps = true;
  return a;
}

FrameAnalysis FaceAnalyzer::Analyze(const cv::Mat& image, int index, double t, bool is_still) {
  return Measure(Observe(image, index, t, is_still));
}

namespace {

// The median shape, pupils and pose of the observations of a neutral.
struct NeutralSamples {
  std::vector<Landmarks68> shapes;
  std::vector<PupilPair> pupils;
  std::vector<double> yaws, pitches;
  void Add(const FaceObservation& seen) {
    shapes.push_back(seen.landmarks_hf);
    if (seen.pose) {
      yaws.push_back(ViewYaw(*seen.pose));
      pitches.push_back(ViewPitch(*seen.pose));
    }
    if (seen.pupils_hf) pupils.push_back(*seen.pupils_hf);
  }
  Expected<NeutralFace> Face() {
    auto face = MakeNeutralFace(shapes, pupils, 1.0);
    if (face && !yaws.empty()) {
      std::sort(yaws.begin(), yaws.end());
      std::sort(pitches.begin(), pitches.end());
      face->yaw_rad = yaws[yaws.size() / 2];
      face->pitch_rad = pitches[pitches.size() / 2];
    }
    return face;
  }
};

cv::Mat Gray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

}  // namespace

Expected<NeutralFace> FaceAnalyzer::NeutralFromImages(const std::vector<cv::Mat>& images,
                                                      const std::vector<std::string>& names) {
  NeutralSamples samples;
  for (size_t i = 0; i < images.size(); ++i) {
    const FaceObservation seen = ObserveStill(tracker_, images[i], o_.observation());
    if (!seen.has_face()) {
      return Error{(i < names.size() ? names[i] : "neutral image " + std::to_string(i)) +
                   ": no face found in the neutral image"};
    }
    samples.Add(seen);
  }
  tracker_.Reset();
  return samples.Face();
}

Expected<NeutralFace> FaceAnalyzer::NeutralFromClip(const std::vector<cv::Mat>& frames,
                                                    const std::string& name) {
  NeutralSamples samples;
  tracker_.Reset();
  std::optional<HeadPose> pose;
  for (size_t i = 0; i < frames.size(); ++i) {
    const FaceObservation seen = ObserveFace(tracker_, Gray(frames[i]), static_cast<int>(i),
                                             static_cast<double>(i), /*is_still=*/false, pose,
                                             o_.observation());
    pose = seen.pose;
    if (seen.has_face()) samples.Add(seen);
  }
  tracker_.Reset();
  if (samples.shapes.empty()) return Error{name + ": no face found in the neutral clip"};
  return samples.Face();
}

}  // namespace padface::tracking
