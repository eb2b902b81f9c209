#pragma once
// The OpenGL renderer of the avatar.
//
// WHAT THIS REPRESENTS: the GPU copy of an Avatar's meshes (static colours,
// per-frame positions and normals), one shader program with the avatar's
// materials (skin with wrap lighting, lips, hair and brows from vertex
// colours; procedural eyeballs with iris and pupil; teeth; dark mouth
// interior and back faces), and a multisampled offscreen framebuffer of the
// camera's size. Draw() renders one AvatarFrame; ReadImage() returns it.
// Lighting: a warm key light from the upper left, a cool fill from the
// right, a rim light from behind, hemispheric ambient; gamma-correct.
// THREAD SAFETY: needs its GL context current on the calling thread; the
// context must outlive the Renderer.

#include <memory>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "padface/core/status.h"
#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/gl_context.h"

namespace padface::synth {

struct RenderOptions {
  int samples = 4;  // MSAA samples (clamped to what the driver offers; 1 = off)
  Eigen::Vector3f background_top{0.78f, 0.82f, 0.87f};     // sRGB, vertical gradient
  Eigen::Vector3f background_bottom{0.52f, 0.57f, 0.64f};  // sRGB
  Eigen::Vector3f iris_colour{0.33f, 0.22f, 0.14f};         // sRGB (dark brown)
  // false: studio lights (warm key from the upper left, cool fill from the
  // right); true: left/right symmetric lights (for symmetry tests).
  bool symmetric_lights = false;
};

class Renderer {
 public:
  // Uploads `avatar` (which must outlive the renderer). Requires a current
  // OpenGL >= 3.3 core context.
  static Expected<Renderer> Create(const Avatar& avatar, const RenderOptions& options = {});
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  ~Renderer();

  // Renders `frame` seen by `camera` into the offscreen framebuffer (resized
  // to the camera's image size when needed).
  Status Draw(const AvatarFrame& frame, const Camera& camera);
  // The last Draw() as an 8-bit BGR image, top row first (OpenCV layout).
  Expected<cv::Mat> ReadImage() const;
  // Copies the last Draw() to the default framebuffer (a window), scaled.
  void BlitToDefault(int width, int height) const;
  // Reads the default framebuffer's back buffer (a window), BGR8.
  Expected<cv::Mat> ReadDefault(int width, int height) const;
  // GL_RENDERER / GL_VERSION of the current context.
  static std::string GlDescription();

 private:
  struct Impl;
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// A headless EGL context plus a renderer: the simple way to get images.
class HeadlessRenderer {
 public:
  static Expected<HeadlessRenderer> Create(const Avatar& avatar, const RenderOptions& options = {});
  // Renders and reads back (BGR8).
  Expected<cv::Mat> Render(const AvatarFrame& frame, const Camera& camera);
  // Deforms with `faps`, renders and reads back.
  Expected<cv::Mat> Render(const Faps& faps, const Camera& camera);
  const GlContext& context() const { return *context_; }

 private:
  HeadlessRenderer(const Avatar* avatar, std::unique_ptr<GlContext> ctx,
                   std::unique_ptr<Renderer> r)
      : avatar_(avatar), context_(std::move(ctx)), renderer_(std::move(r)),
        frame_(avatar->NeutralFrame()) {}
  const Avatar* avatar_;
  std::unique_ptr<GlContext> context_;   // declared first: destroyed last
  std::unique_ptr<Renderer> renderer_;
  AvatarFrame frame_;
};

}  // namespace padface::synth
