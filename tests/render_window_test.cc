// The GLFW window context provider (needs a display: CTest runs this under
// xvfb-run -a). Renders into a real window and reads its back buffer.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "padface/synth/avatar.h"
#include "padface/synth/camera.h"
#include "padface/synth/gl_context.h"
#include "padface/synth/renderer.h"

namespace padface {
using synth::Avatar;
using synth::AvatarFrame;
using synth::Camera;
using synth::CameraOptions;
using synth::GlfwWindow;
using synth::Renderer;
using synth::WindowOptions;
namespace {

TEST(RenderWindow, GlfwWindowShowsTheAvatar) {
  auto avatar = Avatar::Build();
  ASSERT_TRUE(avatar.ok());
  WindowOptions wo;
  wo.width = 320;
  wo.height = 240;
  wo.vsync = false;
  auto win = GlfwWindow::Create(wo);
  ASSERT_TRUE(win.ok()) << win.error().message;
  std::printf("[ measured ] %s\n", (*win)->Describe().c_str());
  {
    auto r = Renderer::Create(*avatar);
    ASSERT_TRUE(r.ok()) << r.error().message;
    CameraOptions co;
    co.width = 320;
    co.height = 240;
    AvatarFrame frame = avatar->NeutralFrame();
    Faps f;
    f[5] = -500;
    avatar->Deform(f, &frame);
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(r->Draw(frame, Camera(co)).ok());
      const int fw = (*win)->framebuffer_width(), fh = (*win)->framebuffer_height();
      ASSERT_GT(fw, 0);
      r->BlitToDefault(fw, fh);
      auto shown = r->ReadDefault(fw, fh);
      ASSERT_TRUE(shown.ok()) << shown.error().message;
      auto offscreen = r->ReadImage();
      ASSERT_TRUE(offscreen.ok());
      cv::Mat resized, diff;
      cv::resize(*shown, resized, offscreen->size());
      cv::absdiff(resized, *offscreen, diff);
      EXPECT_LT(cv::mean(diff.reshape(1))[0], 6.0) << "window shows what was rendered";
      cv::Mat gray;
      cv::cvtColor(*shown, gray, cv::COLOR_BGR2GRAY);
      cv::Scalar mean, sd;
      cv::meanStdDev(gray, mean, sd);
      EXPECT_GT(sd[0], 20.0) << "window not blank";
      (*win)->SwapBuffers();
      (*win)->PollEvents();
    }
    EXPECT_FALSE((*win)->ShouldClose());
    (*win)->RequestClose();
    EXPECT_TRUE((*win)->ShouldClose());
  }
}

}  // namespace
}  // namespace padface
