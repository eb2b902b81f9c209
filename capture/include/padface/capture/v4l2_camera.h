#pragma once
// A V4L2 camera: capabilities, modes, format negotiation, mmap streaming
// with driver timestamps, and unplug detection, all through V4l2Io.
//
// WHAT THIS REPRESENTS: one open capture device. Open() checks it is a
// streaming video-capture device and negotiates a mode (MJPEG or YUYV
// natively, else a BGR/RGB format that libv4l2 converts to); Start() maps the
// buffers and turns streaming on; Grab() waits for the next filled buffer,
// decodes it to BGR and hands it back with the driver's timestamp and
// sequence number (a gap in the sequence counts dropped frames). A device
// that disappears (ENODEV, EIO, poll error) moves the camera to kUnplugged
// for good: the caller closes it and reopens the path when it is back.
// THREAD SAFETY: one thread per camera. Move-only.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "padface/capture/v4l2_io.h"
#include "padface/core/status.h"

namespace padface::capture {

// "MJPG", "YUYV", ... from a V4L2 fourcc.
std::string FourccName(uint32_t fourcc);

struct CameraMode {
  uint32_t fourcc = 0;
  int width_px = 0;
  int height_px = 0;
  double fps = 0.0;        // 0: the driver did not say
  bool emulated = false;   // produced by libv4l2's conversion, not the driver
};

struct CameraDescription {
  std::string path;        // as opened
  std::string card;        // device name, e.g. "HD Pro Webcam C920"
  std::string driver;      // e.g. "uvcvideo"
  std::string bus_info;    // e.g. "usb-0000:00:14.0-1"
  std::vector<CameraMode> modes;
};

struct CameraOptions {
  int width_px = 640;      // wanted size; the nearest offered one is taken
  int height_px = 480;
  double fps = 30.0;       // wanted rate; the nearest offered one is taken
  int buffers = 4;         // mmap buffers requested from the driver
  int timeout_ms = 2000;   // Grab() waits at most this long
};

enum class GrabState { kFrame, kTimeout, kUnplugged };

struct CameraFrame {
  GrabState state = GrabState::kTimeout;
  cv::Mat image_bgr;          // kFrame only; owned
  double timestamp_s = 0.0;   // driver timestamp (monotonic clock), seconds
  uint32_t sequence = 0;      // driver's frame counter
  uint32_t dropped_before = 0;  // frames the driver skipped before this one
};

// Opens `path` read-only just long enough to describe it. Fails with a
// message that says what is wrong and what to try (missing, permission,
// busy, not a capture device).
Expected<CameraDescription> DescribeCamera(V4l2Io& io, const std::string& path);

class V4l2Camera {
 public:
  static Expected<std::unique_ptr<V4l2Camera>> Open(std::shared_ptr<V4l2Io> io,
                                                    const std::string& path,
                                                    const CameraOptions& options);
  ~V4l2Camera();
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  const CameraMode& mode() const { return mode_; }
  const CameraDescription& description() const { return description_; }
  // Maps buffers and starts streaming. Fails with a clear message (e.g. the
  // device is busy: another program streams from it).
  Status Start();
  // The next frame, a timeout, or kUnplugged. Errors for anything else
  // (a frame that does not decode is an error naming the sequence number).
  Expected<CameraFrame> Grab();
  bool unplugged() const { return unplugged_; }

 private:
  V4l2Camera(std::shared_ptr<V4l2Io> io, int fd, CameraDescription d, CameraMode m,
             CameraOptions o);
  void Release();

  std::shared_ptr<V4l2Io> io_;
  int fd_ = -1;
  CameraDescription description_;
  CameraMode mode_;
  CameraOptions options_;
  struct Buffer {
    void* start = nullptr;
    size_t length = 0;
  };
  std::vector<Buffer> buffers_;
  bool streaming_ = false;
  bool unplugged_ = false;
  std::optional<uint32_t> last_sequence_;
};

// Device nodes worth listing: /dev/video*, plus the stable names under
// /dev/v4l/by-id and /dev/v4l/by-path (each with the node it points to).
struct CameraPath {
  std::string path;    // as found
  std::string target;  // canonical node (/dev/videoN)
};
std::vector<CameraPath> ListCameraPaths(const std::string& dev_root = "/dev");

}  // namespace padface::capture
