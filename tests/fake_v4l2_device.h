#pragma once
// A fake V4L2 capture device behind padface's V4l2Io interface, for tests:
// this machine has no camera and no V4L2 in its kernel. It implements the
// ioctls a capture client uses (QUERYCAP, ENUM_FMT, ENUM_FRAMESIZES,
// ENUM_FRAMEINTERVALS, S_FMT, S_PARM, REQBUFS, QUERYBUF, QBUF, DQBUF,
// STREAMON, STREAMOFF) with the kernel's errno conventions, serves mmap
// buffers filled with a test pattern encoded as MJPEG or YUYV, and can
// simulate a missing or busy device, dropped frames and an unplug.

#include <chrono>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "padface/capture/v4l2_io.h"

namespace padface::test {

struct FakeFormat {
  uint32_t fourcc = 0;
  std::vector<std::pair<int, int>> sizes;  // discrete sizes
  std::vector<double> fps;                 // discrete rates, for every size
};

struct FakeDeviceSpec {
  std::string card = "padface fake camera";
  std::string driver = "fakecam";
  std::string bus_info = "fake:usb-1";
  uint32_t capabilities = 0x04000001u /* STREAMING | VIDEO_CAPTURE */;
  bool is_v4l2 = true;             // false: QUERYCAP fails with ENOTTY
  std::vector<FakeFormat> formats;
  int open_errno = 0;              // non-zero: open fails with it
  bool busy = false;               // REQBUFS fails with EBUSY (another streamer)
  int unplug_after_frames = -1;    // >= 0: DQBUF/poll fail with ENODEV after this many
  std::set<uint32_t> dropped_sequences;  // the driver skips these sequence numbers
  double start_timestamp_s = 1000.0;
  bool corrupt_frames = false;     // MJPEG buffers hold garbage
  bool real_time = false;          // poll waits for each frame's time (at the format's fps)
};

// The test pattern of frame `sequence`: a colour that changes per frame.
cv::Scalar FakePatternColor(uint32_t sequence);

class FakeV4l2Device final : public capture::V4l2Io {
 public:
  void Add(const std::string& path, FakeDeviceSpec spec) { devices_[path] = std::move(spec); }
  int frames_served() const { return frames_served_; }
  int open_fds() const { return static_cast<int>(fds_.size()); }

  int Open(const std::string& path, int flags) override;
  int Close(int fd) override;
  int Ioctl(int fd, unsigned long request, void* arg) override;
  void* Mmap(size_t length, int prot, int flags, int fd, int64_t offset) override;
  int Munmap(void* address, size_t length) override;
  int Poll(int fd, int timeout_ms) override;

 private:
  struct Open_ {
    std::string path;
    uint32_t fourcc = 0;
    int width = 0, height = 0;
    double fps = 30;
    std::vector<std::vector<uint8_t>> buffers;
    std::vector<uint32_t> bytesused;
    std::vector<bool> queued;
    bool streaming = false;
    uint32_t next_sequence = 0;
    int delivered = 0;
    std::chrono::steady_clock::time_point streaming_since;
  };
  bool Gone(const Open_& o) const;
  void Fill(Open_& o, uint32_t index, uint32_t sequence);

  std::map<std::string, FakeDeviceSpec> devices_;
  std::map<int, Open_> fds_;
  int next_fd_ = 100;
  int frames_served_ = 0;
};

}  // namespace padface::test
