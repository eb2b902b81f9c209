#pragma once
// OpenGL context providers behind one interface.
//
// WHAT THIS REPRESENTS: a GlContext owns one OpenGL 3.3 core context.
//  - CreateHeadlessContext(): EGL with the Mesa surfaceless platform (no X
//    server, no GPU needed: llvmpipe renders). For renders, exports, tests.
//  - GlfwWindow: a window with its context, for live use (needs a display;
//    tests run it under xvfb-run).
// Rendering goes to the renderer's own framebuffer object in both cases; a
// window additionally shows it (Renderer::BlitToDefault + SwapBuffers).
// THREAD SAFETY: a context is current on one thread at a time; create, use
// and destroy it on the same thread. Objects that hold GL resources (the
// Renderer) must be destroyed while their context is current and before it.

#include <memory>
#include <string>

#include "padface/core/status.h"

namespace padface::synth {

class GlContext {
 public:
  virtual ~GlContext() = default;
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;
  // Makes this context current on the calling thread.
  virtual Status MakeCurrent() = 0;
  // "EGL surfaceless: Mesa llvmpipe (LLVM ...), 4.5 (Core Profile) Mesa ..."
  virtual std::string Describe() const = 0;

 protected:
  GlContext() = default;
};

// A current headless context, or an error saying what EGL refused.
Expected<std::unique_ptr<GlContext>> CreateHeadlessContext();

struct WindowOptions {
  int width = 640;            // client area, screen coordinates
  int height = 480;
  std::string title = "padface";
  bool visible = true;        // false: a hidden window (still needs a display)
  bool vsync = true;
};

class GlfwWindow final : public GlContext {
 public:
  // Opens a window with a current GL 3.3 core context; fails when there is no
  // display (DISPLAY unset) or GLFW cannot create the context.
  static Expected<std::unique_ptr<GlfwWindow>> Create(const WindowOptions& options);
  ~GlfwWindow() override;

  Status MakeCurrent() override;
  std::string Describe() const override;
  bool ShouldClose() const;
  void RequestClose();
  void SwapBuffers();
  void PollEvents();
  // Framebuffer size in pixels (may differ from the window size on HiDPI).
  int framebuffer_width() const;
  int framebuffer_height() const;
  // The last key pressed since the previous call (GLFW key code), 0 if none.
  int TakeKey();

 private:
  GlfwWindow() = default;
  void* window_ = nullptr;  // GLFWwindow*
  int last_key_ = 0;
};

}  // namespace padface::synth
