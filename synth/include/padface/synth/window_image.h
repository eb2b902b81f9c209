#pragma once
// WindowImage: shows a CPU image (BGR8) in the current context's default
// framebuffer (a window): the image is uploaded to a texture attached to a
// framebuffer object and blitted, scaled to fit with its aspect ratio kept.
// The live window composes its panels with OpenCV and shows them this way.
// THREAD SAFETY: needs its GL context current; destroy it while current.

#include <memory>
#include <opencv2/core.hpp>

#include "padface/core/status.h"

namespace padface::synth {

class WindowImage {
 public:
  // Requires a current OpenGL >= 3.3 context.
  static Expected<WindowImage> Create();
  WindowImage(WindowImage&&) noexcept;
  WindowImage& operator=(WindowImage&&) noexcept;
  ~WindowImage();
  // Uploads `bgr` (8-bit, 3 channels; the texture follows its size) and
  // draws it into the default framebuffer of `width` x `height` pixels
  // (top row of the image at the top). The caller swaps buffers.
  Status Show(const cv::Mat& bgr, int width, int height);

 private:
  struct Impl;
  explicit WindowImage(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace padface::synth
