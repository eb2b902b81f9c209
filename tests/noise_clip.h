#pragma once
// Small synthetic clips for the frame-source and `track` tests: MJPEG AVI
// frames of uniform noise (no face), and a copy cut short to make a
// truncated file.
#include <fstream>
#include <iterator>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

namespace padface::test {

// `frames` 160x120 frames of noise from cv::RNG(seed), 25 fps. False when
// OpenCV cannot write the file.
inline bool WriteNoiseClip(const std::string& path, int frames, int seed) {
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(160, 120));
  if (!w.isOpened()) return false;
  cv::RNG rng(seed);
  for (int i = 0; i < frames; ++i) {
    cv::Mat m(120, 160, CV_8UC3);
    rng.fill(m, cv::RNG::UNIFORM, 0, 255);
    w.write(m);
  }
  return true;
}

// The first `fraction` of the bytes of `from`, written to `to`.
inline void WriteCutCopy(const std::string& from, const std::string& to, double fraction) {
  std::ifstream in(from, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(to, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size() * fraction));
}

}  // namespace padface::test
