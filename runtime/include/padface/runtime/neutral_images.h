#pragma once
// The person's neutral images (or one profile) become the analyzer's given
// neutral (track, analyze, replay, live). Errors start "neutral_images: ".

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/tracking/face_analyzer.h"

namespace padface::runtime {

// A single .json path is a profile from `padface calibrate`
// (schema padface.neutral_profile); a single video file is a neutral clip
// (FaceAnalyzer::NeutralFromClip: its first frames tracked as a video, the
// median shape; at most kMaxNeutralClipFrames frames and
// kMaxNeutralClipBytes of decoded pixels are read, so a long or large file
// cannot fill the memory: 300 frames at 640x480, about 40 at 1080p); images
// are read as stills (FaceAnalyzer::NeutralFromImages). Fails naming the
// image that cannot be read or has no face.
inline constexpr int kMaxNeutralClipFrames = 300;
inline constexpr size_t kMaxNeutralClipBytes = size_t{256} << 20;
inline Status UseNeutralImages(tracking::FaceAnalyzer& analyzer, const std::vector<std::string>& paths) {
  const auto is_json = [](const std::string& p) {
    return p.size() > 5 && p.compare(p.size() - 5, 5, ".json") == 0;
  };
  if (std::any_of(paths.begin(), paths.end(), is_json)) {
    if (paths.size() != 1) return Error{"neutral_images: give one profile (.json) or neutral images, not both"};
    auto face = tracking::LoadNeutralProfile(paths[0]);
    if (!face) return Error{"neutral_images: " + face.error().message};
    analyzer.neutral() = tracking::NeutralEstimator::Given(*face);
    return Status::Ok();
  }
  std::vector<cv::Mat> images;
  bool clip = false;
  for (const std::string& p : paths) {
    auto source = capture::OpenFrameSource(p);
    if (!source) return Error{"neutral_images: " + source.error().message};
    if ((*source)->info().kind == capture::SourceKind::kVideoFile) {
      if (paths.size() != 1) return Error{"neutral_images: give one neutral clip or neutral images, not both: " + p};
      clip = true;
      size_t bytes = 0;
      while (static_cast<int>(images.size()) < kMaxNeutralClipFrames && bytes < kMaxNeutralClipBytes) {
        auto next = (*source)->Next();
        if (!next) return Error{"neutral_images: " + next.error().message};
        if (!next->has_value()) break;
        bytes += (**next).image_bgr.total() * (**next).image_bgr.elemSize();
        images.push_back(std::move((**next).image_bgr));
      }
      break;
    }
    if ((*source)->info().kind == capture::SourceKind::kImage) {
      // Opening decoded it already (with the pixel limit): take that frame.
      auto next = (*source)->Next();
      if (!next) return Error{"neutral_images: " + next.error().message};
      if (next->has_value()) {
        images.push_back(std::move((**next).image_bgr));
        continue;
      }
    }
    auto img = capture::ReadImageBgr(p);  // a folder or camera: refused here, naming it
    if (!img) return Error{"neutral_images: " + img.error().message};
    images.push_back(*img);
  }
  auto face = clip ? analyzer.NeutralFromClip(images, paths[0]) : analyzer.NeutralFromImages(images, paths);
  if (!face) return Error{"neutral_images: " + face.error().message};
  analyzer.neutral() = tracking::NeutralEstimator::Given(*face);
  return Status::Ok();
}

}  // namespace padface::runtime
