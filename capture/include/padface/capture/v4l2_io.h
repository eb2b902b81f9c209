#pragma once
// V4l2Io: the one thin door between padface and the kernel's V4L2 API.
//
// WHAT THIS REPRESENTS: the five system calls a V4L2 capture client needs
// (open, close, ioctl, mmap/munmap, poll), with the kernel's contract: -1
// (or MAP_FAILED) and errno on failure. The real implementation goes through
// libv4l2 (v4l2_open and friends), which adds software conversion for pixel
// formats the driver does not offer natively; tests put a fake device behind
// the same interface (tests/fake_v4l2_device.h), since there is no camera
// and no V4L2 in this machine's kernel. Everything above this interface
// (capability checks, format negotiation, buffers, streaming, timestamps,
// unplug handling) is the real code.
// THREAD SAFETY: implementations must allow calls on different fds from
// different threads; one fd is used by one thread.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace padface::capture {

class V4l2Io {
 public:
  virtual ~V4l2Io() = default;
  virtual int Open(const std::string& path, int flags) = 0;
  virtual int Close(int fd) = 0;
  virtual int Ioctl(int fd, unsigned long request, void* arg) = 0;
  virtual void* Mmap(size_t length, int prot, int flags, int fd, int64_t offset) = 0;
  virtual int Munmap(void* address, size_t length) = 0;
  // > 0: a buffer is ready, 0: timeout, -1: error (errno).
  virtual int Poll(int fd, int timeout_ms) = 0;
};

// The real kernel interface, through libv4l2.
std::shared_ptr<V4l2Io> MakeKernelV4l2Io();

}  // namespace padface::capture
