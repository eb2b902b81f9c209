#include "padface/capture/video_check.h"

#include <algorithm>
#include <cmath>

#include <opencv2/videoio.hpp>

namespace padface::capture {

Status VerifyVideoFile(const std::string& path, const std::string& label, int frames) {
  if (frames <= 0) return Error{label + ": no frames were written"};
  cv::VideoCapture cap;
  try {
    cap.open(path, cv::CAP_FFMPEG);
  } catch (const cv::Exception& e) {
    return Error{label + ": the written video cannot be opened (disk full?): " + e.what()};
  }
  if (!cap.isOpened())
    return Error{label + ": the written video cannot be opened again (disk full? the "
                 "container was not finished)"};
  cv::Mat first;
  if (!cap.read(first) || first.empty())
    return Error{label + ": the written video's first frame does not decode (disk full?)"};
  double count = cap.get(cv::CAP_PROP_FRAME_COUNT);
  if (!(count > 0)) {  // the container states no count (its index is missing): decode them all
    count = 1;
    while (cap.read(first) && !first.empty()) ++count;
  }
  if (std::abs(count - frames) > std::max(2.0, 0.02 * frames))
    return Error{label + ": the written video holds " + std::to_string(std::lround(count)) +
                 " frames, " + std::to_string(frames) + " were written (disk full?)"};
  return Status::Ok();
}

}  // namespace padface::capture
