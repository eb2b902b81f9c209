// EGL surfaceless and GLFW context providers.
#include "padface/synth/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <cstdlib>
#include <mutex>

#include "gl_handles.h"

namespace padface::synth {

namespace {

std::string GlStrings() {
  const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const char* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return std::string(r ? r : "?") + ", " + (v ? v : "?");
}

std::string EglErrorText(const char* what) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s failed (EGL error 0x%04x)", what, eglGetError());
  return buf;
}

class EglContext final : public GlContext {
 public:
  EglContext(EGLDisplay d, EGLContext c) : display_(d), context_(c) {}
  ~EglContext() override {
    if (eglGetCurrentContext() == context_)
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    // The display is shared by every context of the process: not terminated.
  }
  Status MakeCurrent() override {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      return Error{EglErrorText("eglMakeCurrent")};
    return Status::Ok();
  }
  std::string Describe() const override { return "EGL surfaceless: " + GlStrings(); }

 private:
  EGLDisplay display_;
  EGLContext context_;
};

}  // namespace

Expected<std::unique_ptr<GlContext>> CreateHeadlessContext() {
  EGLDisplay dpy = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (dpy == EGL_NO_DISPLAY) return Error{EglErrorText("eglGetPlatformDisplay(surfaceless)")};
  EGLint major = 0, minor = 0;
  if (!eglInitialize(dpy, &major, &minor)) return Error{EglErrorText("eglInitialize")};
  if (!eglBindAPI(EGL_OPENGL_API)) return Error{EglErrorText("eglBindAPI(OpenGL)")};
  // Rendering goes to framebuffer objects; any config (the default asks for
  // window surfaces, which the surfaceless platform has none of).
  EGLConfig cfg = nullptr;
  EGLint n = 0;
  for (EGLint surface : {EGL_PBUFFER_BIT, 0}) {
    const EGLint cfg_attr[] = {EGL_SURFACE_TYPE, surface, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                               EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
    if (eglChooseConfig(dpy, cfg_attr, &cfg, 1, &n) && n >= 1) break;
  }
  if (n < 1) return Error{EglErrorText("eglChooseConfig (no OpenGL config)")};
  const EGLint ctx_attr[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                             EGL_CONTEXT_OPENGL_PROFILE_MASK,
                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, ctx_attr);
  if (ctx == EGL_NO_CONTEXT) return Error{EglErrorText("eglCreateContext(GL 3.3 core)")};
  auto out = std::make_unique<EglContext>(dpy, ctx);
  Status s = out->MakeCurrent();
  if (!s) return s.error();
  return std::unique_ptr<GlContext>(std::move(out));
}

namespace {
std::mutex g_glfw_mutex;
int g_glfw_users = 0;
}  // namespace

Expected<std::unique_ptr<GlfwWindow>> GlfwWindow::Create(const WindowOptions& o) {
  if (o.width < 16 || o.height < 16) return Error{"window size must be at least 16x16"};
  {
    std::lock_guard<std::mutex> lock(g_glfw_mutex);
    if (g_glfw_users == 0 && !glfwInit()) {
      const char* msg = nullptr;
      glfwGetError(&msg);
      return Error{std::string("glfwInit failed: ") + (msg ? msg : "unknown") +
                   " (is there a display? try xvfb-run)"};
    }
    ++g_glfw_users;
  }
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, o.visible ? GLFW_TRUE : GLFW_FALSE);
  GLFWwindow* w = glfwCreateWindow(o.width, o.height, o.title.c_str(), nullptr, nullptr);
  if (!w) {
    const char* msg = nullptr;
    glfwGetError(&msg);
    std::lock_guard<std::mutex> lock(g_glfw_mutex);
    if (--g_glfw_users == 0) glfwTerminate();
    return Error{std::string("glfwCreateWindow (GL 3.3 core) failed: ") + (msg ? msg : "unknown")};
  }
  std::unique_ptr<GlfwWindow> out(new GlfwWindow());
  out->window_ = w;
  glfwSetWindowUserPointer(w, out.get());
  glfwSetKeyCallback(w, [](GLFWwindow* win, int key, int, int action, int) {
    if (action != GLFW_PRESS) return;
    auto* self = static_cast<GlfwWindow*>(glfwGetWindowUserPointer(win));
    self->last_key_ = key;
  });
  glfwMakeContextCurrent(w);
  glfwSwapInterval(o.vsync ? 1 : 0);
  return out;
}

GlfwWindow::~GlfwWindow() {
  if (window_) glfwDestroyWindow(static_cast<GLFWwindow*>(window_));
  std::lock_guard<std::mutex> lock(g_glfw_mutex);
  if (--g_glfw_users == 0) glfwTerminate();
}

Status GlfwWindow::MakeCurrent() {
  glfwMakeContextCurrent(static_cast<GLFWwindow*>(window_));
  return Status::Ok();
}
std::string GlfwWindow::Describe() const { return "GLFW window: " + GlStrings(); }
bool GlfwWindow::ShouldClose() const {
  return glfwWindowShouldClose(static_cast<GLFWwindow*>(window_));
}
void GlfwWindow::RequestClose() { glfwSetWindowShouldClose(static_cast<GLFWwindow*>(window_), 1); }
void GlfwWindow::SwapBuffers() { glfwSwapBuffers(static_cast<GLFWwindow*>(window_)); }
void GlfwWindow::PollEvents() { glfwPollEvents(); }
int GlfwWindow::framebuffer_width() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(static_cast<GLFWwindow*>(window_), &w, &h);
  return w;
}
int GlfwWindow::framebuffer_height() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(static_cast<GLFWwindow*>(window_), &w, &h);
  return h;
}
int GlfwWindow::TakeKey() { return std::exchange(last_key_, 0); }

}  // namespace padface::synth
