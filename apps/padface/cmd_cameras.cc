// padface cameras: the V4L2 devices with their modes.
#include <iostream>
#include <memory>
#include <set>
#include <string>

#include <fmt/core.h>

#include "commands.h"
#include "padface/capture/v4l2_camera.h"

namespace padface::app {
namespace {

using namespace padface::capture;  // the V4L2 camera's names

int RunCameras(const std::string& dev_root) {
  const auto paths = ListCameraPaths(dev_root);
  if (paths.empty()) {
    std::cout << "no cameras found: no " << dev_root << "/video* device nodes (is a webcam "
              << "plugged in, and does this kernel have V4L2?)\n";
    return kExitOk;
  }
  auto io = MakeKernelV4l2Io();
  std::set<std::string> described;
  int usable = 0;
  for (const CameraPath& p : paths) {
    if (p.target != p.path) {
      std::cout << p.path << " -> " << p.target << "\n";
      continue;
    }
    if (!described.insert(p.target).second) continue;
    auto d = DescribeCamera(*io, p.path);
    if (!d) {
      std::cout << d.error().message << "\n";
      continue;
    }
    ++usable;
    std::cout << fmt::format("{}: {} (driver {}, {})\n", p.path, d->card, d->driver, d->bus_info);
    for (const CameraMode& m : d->modes) {
      std::cout << fmt::format("    {} {:>4}x{:<4} {:>6.2f} fps{}\n", FourccName(m.fourcc),
                               m.width_px, m.height_px, m.fps, m.emulated ? "  (converted by libv4l2)" : "");
    }
  }
  if (usable == 0) std::cout << "no usable capture device among them\n";
  return kExitOk;
}

}  // namespace

void AddCamerasCommand(CLI::App& app, int* rc) {
  auto root = std::make_shared<std::string>("/dev");
  CLI::App* sub = app.add_subcommand("cameras", "list the V4L2 cameras with their formats, sizes and rates");
  sub->add_option("--dev-root", *root, "where the device nodes are")->capture_default_str();
  sub->callback([root, rc] { *rc = RunCameras(*root); });
}

}  // namespace padface::app
