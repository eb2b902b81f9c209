#include "fake_v4l2_device.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include <linux/videodev2.h>
#include <sys/mman.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace padface::test {

cv::Scalar FakePatternColor(uint32_t sequence) {
  return cv::Scalar(40 + (sequence * 37) % 180, 60 + (sequence * 53) % 160, 200 - (sequence * 29) % 150);
}

int FakeV4l2Device::Open(const std::string& path, int) {
  auto it = devices_.find(path);
  if (it == devices_.end()) {
    errno = ENOENT;
    return -1;
  }
  if (it->second.open_errno) {
    errno = it->second.open_errno;
    return -1;
  }
  const int fd = next_fd_++;
  fds_[fd].path = path;
  return fd;
}

int FakeV4l2Device::Close(int fd) {
  if (!fds_.erase(fd)) {
    errno = EBADF;
    return -1;
  }
  return 0;
}

bool FakeV4l2Device::Gone(const Open_& o) const {
  const FakeDeviceSpec& s = devices_.at(o.path);
  return s.unplug_after_frames >= 0 && o.delivered >= s.unplug_after_frames;
}

void FakeV4l2Device::Fill(Open_& o, uint32_t index, uint32_t sequence) {
  cv::Mat img(o.height, o.width, CV_8UC3, FakePatternColor(sequence));
  std::vector<uint8_t>& buf = o.buffers[index];
  if (o.fourcc == V4L2_PIX_FMT_MJPEG) {
    std::vector<uint8_t> jpg;
    cv::imencode(".jpg", img, jpg, {cv::IMWRITE_JPEG_QUALITY, 90});
    if (devices_.at(o.path).corrupt_frames) std::fill(jpg.begin(), jpg.end(), 0x5A);
    std::memcpy(buf.data(), jpg.data(), std::min(jpg.size(), buf.size()));
    o.bytesused[index] = static_cast<uint32_t>(std::min(jpg.size(), buf.size()));
  } else {  // YUYV: Y0 Cb Y1 Cr per pixel pair, BT.601 limited range as webcams send
    auto ycbcr = [](const cv::Vec3b& bgr, double* y, double* cb, double* cr) {
      const double b = bgr[0], g = bgr[1], r = bgr[2];
      *y = 16 + (65.481 * r + 128.553 * g + 24.966 * b) / 255;
      *cb = 128 + (-37.797 * r - 74.203 * g + 112.0 * b) / 255;
      *cr = 128 + (112.0 * r - 93.786 * g - 18.214 * b) / 255;
    };
    for (int y = 0; y < o.height; ++y) {
      for (int x = 0; x < o.width; x += 2) {
        double y0, cb0, cr0, y1, cb1, cr1;
        ycbcr(img.at<cv::Vec3b>(y, x), &y0, &cb0, &cr0);
        ycbcr(img.at<cv::Vec3b>(y, x + 1), &y1, &cb1, &cr1);
        uint8_t* p = &buf[(static_cast<size_t>(y) * o.width + x) * 2];
        p[0] = cv::saturate_cast<uint8_t>(y0);
        p[1] = cv::saturate_cast<uint8_t>((cb0 + cb1) / 2);
        p[2] = cv::saturate_cast<uint8_t>(y1);
        p[3] = cv::saturate_cast<uint8_t>((cr0 + cr1) / 2);
      }
    }
    o.bytesused[index] = static_cast<uint32_t>(buf.size());
  }
}

int FakeV4l2Device::Ioctl(int fd, unsigned long request, void* arg) {
  auto it = fds_.find(fd);
  if (it == fds_.end()) {
    errno = EBADF;
    return -1;
  }
  Open_& o = it->second;
  const FakeDeviceSpec& spec = devices_.at(o.path);
  if (!spec.is_v4l2) {
    errno = ENOTTY;
    return -1;
  }
  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto* cap = static_cast<v4l2_capability*>(arg);
      std::memset(cap, 0, sizeof(*cap));
      std::strncpy(reinterpret_cast<char*>(cap->card), spec.card.c_str(), sizeof(cap->card) - 1);
      std::strncpy(reinterpret_cast<char*>(cap->driver), spec.driver.c_str(), sizeof(cap->driver) - 1);
      std::strncpy(reinterpret_cast<char*>(cap->bus_info), spec.bus_info.c_str(),
                   sizeof(cap->bus_info) - 1);
      cap->capabilities = spec.capabilities | V4L2_CAP_DEVICE_CAPS;
      cap->device_caps = spec.capabilities;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      auto* f = static_cast<v4l2_fmtdesc*>(arg);
      if (f->index >= spec.formats.size()) break;
      f->pixelformat = spec.formats[f->index].fourcc;
      f->flags = 0;
      return 0;
    }
    case VIDIOC_ENUM_FRAMESIZES: {
      auto* s = static_cast<v4l2_frmsizeenum*>(arg);
      for (const FakeFormat& f : spec.formats) {
        if (f.fourcc == s->pixel_format && s->index < f.sizes.size()) {
          s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
          s->discrete.width = static_cast<uint32_t>(f.sizes[s->index].first);
          s->discrete.height = static_cast<uint32_t>(f.sizes[s->index].second);
          return 0;
        }
      }
      break;
    }
    case VIDIOC_ENUM_FRAMEINTERVALS: {
      auto* iv = static_cast<v4l2_frmivalenum*>(arg);
      for (const FakeFormat& f : spec.formats) {
        if (f.fourcc == iv->pixel_format && iv->index < f.fps.size()) {
          iv->type = V4L2_FRMIVAL_TYPE_DISCRETE;
          iv->discrete.numerator = 1000;
          iv->discrete.denominator = static_cast<uint32_t>(std::lround(f.fps[iv->index] * 1000));
          return 0;
        }
      }
      break;
    }
    case VIDIOC_S_FMT: {
      auto* fmt = static_cast<v4l2_format*>(arg);
      const FakeFormat* chosen = nullptr;
      for (const FakeFormat& f : spec.formats) {
        if (f.fourcc == fmt->fmt.pix.pixelformat) chosen = &f;
      }
      if (!chosen) chosen = &spec.formats.front();  // drivers substitute, they do not fail
      // Nearest offered size.
      std::pair<int, int> best = chosen->sizes.front();
      for (const auto& sz : chosen->sizes) {
        if (std::abs(sz.first - static_cast<int>(fmt->fmt.pix.width)) <
            std::abs(best.first - static_cast<int>(fmt->fmt.pix.width))) {
          best = sz;
        }
      }
      o.fourcc = chosen->fourcc;
      o.width = best.first;
      o.height = best.second;
      fmt->fmt.pix.pixelformat = o.fourcc;
      fmt->fmt.pix.width = static_cast<uint32_t>(o.width);
      fmt->fmt.pix.height = static_cast<uint32_t>(o.height);
      return 0;
    }
    case VIDIOC_S_PARM: {
      auto* p = static_cast<v4l2_streamparm*>(arg);
      const auto& tpf = p->parm.capture.timeperframe;
      if (tpf.numerator > 0) o.fps = static_cast<double>(tpf.denominator) / tpf.numerator;
      return 0;
    }
    case VIDIOC_REQBUFS: {
      if (spec.busy) {
        errno = EBUSY;
        return -1;
      }
      auto* r = static_cast<v4l2_requestbuffers*>(arg);
      const size_t size = o.fourcc == V4L2_PIX_FMT_MJPEG ? static_cast<size_t>(o.width) * o.height * 3
                                                          : static_cast<size_t>(o.width) * o.height * 2;
      o.buffers.assign(r->count, std::vector<uint8_t>(size));
      o.bytesused.assign(r->count, 0);
      o.queued.assign(r->count, false);
      return 0;
    }
    case VIDIOC_QUERYBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (b->index >= o.buffers.size()) break;
      b->length = static_cast<uint32_t>(o.buffers[b->index].size());
      b->m.offset = b->index * 0x100000u;
      return 0;
    }
    case VIDIOC_QBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (b->index >= o.buffers.size()) break;
      if (Gone(o)) {
        errno = ENODEV;
        return -1;
      }
      o.queued[b->index] = true;
      return 0;
    }
    case VIDIOC_DQBUF: {
      if (!o.streaming) break;
      if (Gone(o)) {
        errno = ENODEV;
        return -1;
      }
      for (uint32_t i = 0; i < o.buffers.size(); ++i) {
        if (!o.queued[i]) continue;
        while (spec.dropped_sequences.count(o.next_sequence)) ++o.next_sequence;
        const uint32_t seq = o.next_sequence++;
        Fill(o, i, seq);
        o.queued[i] = false;
        auto* b = static_cast<v4l2_buffer*>(arg);
        b->index = i;
        b->sequence = seq;
        b->bytesused = o.bytesused[i];
        const double t = spec.start_timestamp_s + seq / o.fps;
        b->timestamp.tv_sec = static_cast<time_t>(std::floor(t));
        b->timestamp.tv_usec = static_cast<suseconds_t>(std::lround((t - std::floor(t)) * 1e6));
        ++o.delivered;
        ++frames_served_;
        return 0;
      }
      errno = EAGAIN;
      return -1;
    }
    case VIDIOC_STREAMON:
      o.streaming = true;
      o.streaming_since = std::chrono::steady_clock::now();
      return 0;
    case VIDIOC_STREAMOFF:
      o.streaming = false;
      return 0;
    default:
      errno = ENOTTY;
      return -1;
  }
  errno = EINVAL;
  return -1;
}

void* FakeV4l2Device::Mmap(size_t length, int, int, int fd, int64_t offset) {
  auto it = fds_.find(fd);
  if (it == fds_.end()) {
    errno = EBADF;
    return MAP_FAILED;
  }
  const size_t index = static_cast<size_t>(offset / 0x100000);
  if (index >= it->second.buffers.size() || it->second.buffers[index].size() != length) {
    errno = EINVAL;
    return MAP_FAILED;
  }
  return it->second.buffers[index].data();
}

int FakeV4l2Device::Munmap(void*, size_t) { return 0; }

int FakeV4l2Device::Poll(int fd, int) {
  auto it = fds_.find(fd);
  if (it == fds_.end()) {
    errno = EBADF;
    return -1;
  }
  if (Gone(it->second)) {
    errno = ENODEV;
    return -1;
  }
  const Open_& o = it->second;
  if (o.streaming && devices_.at(o.path).real_time) {
    // The next frame is due delivered / fps after streaming began.
    std::this_thread::sleep_until(
        o.streaming_since + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(o.delivered / o.fps)));
  }
  return o.streaming ? 1 : 0;
}

}  // namespace padface::test
