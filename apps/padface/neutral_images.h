#pragma once
// --neutral IMAGE...: the person's neutral images become the analyzer's
// given neutral (shared by track and analyze).

#include <string>
#include <vector>

#include "padface/capture/frame_source.h"
#include "padface/tracking/face_analyzer.h"

namespace padface::app {

// Fails naming the image that cannot be read or has no face.
inline Status UseNeutralImages(FaceAnalyzer& analyzer, const std::vector<std::string>& paths) {
  std::vector<cv::Mat> images;
  for (const std::string& p : paths) {
    auto img = ReadImageBgr(p);
    if (!img) return Error{"--neutral: " + img.error().message};
    images.push_back(*img);
  }
  auto face = analyzer.NeutralFromImages(images, paths);
  if (!face) return Error{"--neutral: " + face.error().message};
  analyzer.neutral() = NeutralEstimator::Given(*face);
  return Status::Ok();
}

}  // namespace padface::app
