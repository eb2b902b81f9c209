#include "padface/synth/window_image.h"

#include <algorithm>

#include "gl_handles.h"

namespace padface::synth {
namespace {
void DeleteTexture(GLuint id) { glDeleteTextures(1, &id); }
void DeleteFramebuffer(GLuint id) { glDeleteFramebuffers(1, &id); }
}  // namespace

struct WindowImage::Impl {
  gl::Handle<DeleteTexture> texture;
  gl::Handle<DeleteFramebuffer> fbo;
  int width = 0, height = 0;
};

WindowImage::WindowImage(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WindowImage::WindowImage(WindowImage&&) noexcept = default;
WindowImage& WindowImage::operator=(WindowImage&&) noexcept = default;
WindowImage::~WindowImage() = default;

Expected<WindowImage> WindowImage::Create() {
  auto impl = std::make_unique<Impl>();
  GLuint id = 0;
  glGenTextures(1, &id);
  impl->texture = gl::Handle<DeleteTexture>(id);
  glGenFramebuffers(1, &id);
  impl->fbo = gl::Handle<DeleteFramebuffer>(id);
  if (!impl->texture || !impl->fbo || glGetError() != GL_NO_ERROR)
    return Error{"WindowImage: cannot create a texture and framebuffer (is a GL context current?)"};
  return WindowImage(std::move(impl));
}

Status WindowImage::Show(const cv::Mat& bgr, int width, int height) {
  if (bgr.empty() || bgr.type() != CV_8UC3) return Error{"WindowImage: needs a BGR8 image"};
  Impl& m = *impl_;
  cv::Mat img = bgr.isContinuous() ? bgr : bgr.clone();
  glBindTexture(GL_TEXTURE_2D, m.texture.get());
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (img.cols != m.width || img.rows != m.height) {
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, img.cols, img.rows, 0, GL_BGR, GL_UNSIGNED_BYTE,
                 img.data);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, m.fbo.get());
    glFramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                           m.texture.get(), 0);
    if (glCheckFramebufferStatus(GL_READ_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return Error{"WindowImage: framebuffer incomplete"};
    m.width = img.cols;
    m.height = img.rows;
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, img.cols, img.rows, GL_BGR, GL_UNSIGNED_BYTE, img.data);
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, m.fbo.get());
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glViewport(0, 0, width, height);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  const double s =
      std::min(static_cast<double>(width) / m.width, static_cast<double>(height) / m.height);
  const int w = static_cast<int>(m.width * s), h = static_cast<int>(m.height * s);
  const int x0 = (width - w) / 2, y0 = (height - h) / 2;
  // Row 0 of the texture is the image's top row: flip while blitting.
  glBlitFramebuffer(0, 0, m.width, m.height, x0, y0 + h, x0 + w, y0, GL_COLOR_BUFFER_BIT,
                    GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (glGetError() != GL_NO_ERROR) return Error{"WindowImage: drawing the image failed"};
  return Status::Ok();
}

}  // namespace padface::synth
