// video_frames FILE: decodes every frame of a video with OpenCV's FFmpeg
// backend and prints how many decoded (exit 1 when it cannot be opened or
// holds none). The interrupt test uses it to show a cut file is playable.
#include <cstdio>

#include <opencv2/videoio.hpp>

int main(int argc, char** argv) {
  if (argc != 2) return std::fprintf(stderr, "usage: video_frames FILE\n"), 2;
  cv::VideoCapture cap(argv[1], cv::CAP_FFMPEG);
  if (!cap.isOpened()) return std::fprintf(stderr, "%s: cannot open\n", argv[1]), 1;
  cv::Mat frame;
  long n = 0;
  while (cap.read(frame) && !frame.empty()) ++n;
  std::printf("%ld\n", n);
  return n > 0 ? 0 : 1;
}
