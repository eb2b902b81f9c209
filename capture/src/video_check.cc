#include "padface/capture/video_check.h"

#include <algorithm>
#include <cmath>

#include "padface/capture/video_codec.h"

namespace padface::capture {

Status VerifyVideoFile(const std::string& path, const std::string& label, int frames) {
  if (frames <= 0) return Error{label + ": no frames were written"};
  auto opened = VideoReader::Open(path);
  if (!opened)
    return Error{label + ": the written video cannot be opened again (disk full? the "
                 "container was not finished): " + opened.error().message};
  VideoReader& cap = **opened;
  cv::Mat first;
  if (!cap.Read(&first) || first.empty())
    return Error{label + ": the written video's first frame does not decode (disk full?)"};
  double count = cap.FrameCount();
  if (!(count > 0)) {  // the container states no count (its index is missing): decode them all
    count = 1;
    while (cap.Read(&first) && !first.empty()) ++count;
  }
  if (std::abs(count - frames) > std::max(2.0, 0.02 * frames))
    return Error{label + ": the written video holds " + std::to_string(std::lround(count)) +
                 " frames, " + std::to_string(frames) + " were written (disk full?)"};
  return Status::Ok();
}

}  // namespace padface::capture
