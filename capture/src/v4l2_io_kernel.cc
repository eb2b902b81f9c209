// V4l2Io over libv4l2: the only place padface calls into the kernel's V4L2.
#include <cerrno>

#include <libv4l2.h>
#include <poll.h>
#include <sys/mman.h>

#include "padface/capture/v4l2_io.h"

namespace padface::capture {
namespace {

class KernelV4l2Io final : public V4l2Io {
 public:
  int Open(const std::string& path, int flags) override { return v4l2_open(path.c_str(), flags); }
  int Close(int fd) override { return v4l2_close(fd); }
  int Ioctl(int fd, unsigned long request, void* arg) override {
    int r;
    do {
      r = v4l2_ioctl(fd, request, arg);
    } while (r == -1 && errno == EINTR);
    return r;
  }
  void* Mmap(size_t length, int prot, int flags, int fd, int64_t offset) override {
    return v4l2_mmap(nullptr, length, prot, flags, fd, offset);
  }
  int Munmap(void* address, size_t length) override { return v4l2_munmap(address, length); }
  int Poll(int fd, int timeout_ms) override {
    pollfd p{fd, POLLIN, 0};
    int r;
    do {
      r = ::poll(&p, 1, timeout_ms);
    } while (r == -1 && errno == EINTR);
    if (r > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) && !(p.revents & POLLIN)) {
      errno = ENODEV;
      return -1;
    }
    return r;
  }
};

}  // namespace

std::shared_ptr<V4l2Io> MakeKernelV4l2Io() { return std::make_shared<KernelV4l2Io>(); }

}  // namespace padface::capture
