#include "padface/capture/v4l2_camera.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <opencv2/imgproc.hpp>

#include "padface/capture/image_codec.h"

namespace padface::capture {
namespace {

std::string ErrnoText(int e) { return std::strerror(e); }

// Pixel formats padface decodes, best first. MJPEG and YUYV are what webcams
// offer natively; BGR24/RGB24 are what libv4l2 converts anything else to.
constexpr uint32_t kUsable[] = {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_BGR24,
                                V4L2_PIX_FMT_RGB24};

int FormatRank(uint32_t fourcc) {
  for (size_t i = 0; i < std::size(kUsable); ++i) {
    if (kUsable[i] == fourcc) return static_cast<int>(i);
  }
  return -1;
}

std::string OpenAdvice(const std::string& path, int e) {
  switch (e) {
    case ENOENT:
    case ENXIO:
    case ENODEV:
      return path + ": no such camera (" + ErrnoText(e) +
             "); run 'padface cameras' to list the devices, or check the cable";
    case EACCES:
    case EPERM:
      return path + ": permission denied; add yourself to the 'video' group or run with access "
                    "to the device";
    case ENOTTY:
    case EINVAL:
      return path + ": not a V4L2 device (" + ErrnoText(e) +
             "); run 'padface cameras' to list the cameras";
    case EBUSY:
      return path + ": the camera is busy: another program is using it; close that program and "
                    "try again";
    default:
      return path + ": cannot open: " + ErrnoText(e);
  }
}

int Xioctl(V4l2Io& io, int fd, unsigned long req, void* arg) { return io.Ioctl(fd, req, arg); }

bool IsGone(int e) { return e == ENODEV || e == EIO || e == ENXIO; }

std::vector<CameraMode> EnumerateModes(V4l2Io& io, int fd) {
  std::vector<CameraMode> modes;
  for (uint32_t fi = 0;; ++fi) {
    v4l2_fmtdesc fmt{};
    fmt.index = fi;
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (Xioctl(io, fd, VIDIOC_ENUM_FMT, &fmt) != 0) break;
    const bool emulated = fmt.flags & V4L2_FMT_FLAG_EMULATED;
    for (uint32_t si = 0;; ++si) {
      v4l2_frmsizeenum size{};
      size.index = si;
      size.pixel_format = fmt.pixelformat;
      if (Xioctl(io, fd, VIDIOC_ENUM_FRAMESIZES, &size) != 0) break;
      if (size.type != V4L2_FRMSIZE_TYPE_DISCRETE) {
        // Stepwise/continuous: offer the maximum and the common 640x480 if it fits.
        const auto& sw = size.stepwise;
        for (auto [w, h] : {std::pair<uint32_t, uint32_t>{sw.max_width, sw.max_height}, {640, 480}}) {
          if (w >= sw.min_width && w <= sw.max_width && h >= sw.min_height && h <= sw.max_height) {
            modes.push_back({fmt.pixelformat, static_cast<int>(w), static_cast<int>(h), 0.0, emulated});
          }
        }
        break;
      }
      const int w = static_cast<int>(size.discrete.width), h = static_cast<int>(size.discrete.height);
      bool any_rate = false;
      for (uint32_t ii = 0;; ++ii) {
        v4l2_frmivalenum iv{};
        iv.index = ii;
        iv.pixel_format = fmt.pixelformat;
        iv.width = size.discrete.width;
        iv.height = size.discrete.height;
        if (Xioctl(io, fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv) != 0) break;
        if (iv.type == V4L2_FRMIVAL_TYPE_DISCRETE && iv.discrete.numerator > 0) {
          modes.push_back({fmt.pixelformat, w, h,
                           static_cast<double>(iv.discrete.denominator) / iv.discrete.numerator,
                           emulated});
          any_rate = true;
        } else if (iv.type != V4L2_FRMIVAL_TYPE_DISCRETE) {
          if (iv.stepwise.min.numerator > 0) {
            modes.push_back({fmt.pixelformat, w, h,
                             static_cast<double>(iv.stepwise.min.denominator) /
                                 iv.stepwise.min.numerator,
                             emulated});
            any_rate = true;
          }
          break;
        }
      }
      if (!any_rate) modes.push_back({fmt.pixelformat, w, h, 0.0, emulated});
    }
  }
  return modes;
}

// Fills caps; fails with advice when the device cannot capture video.
Expected<CameraDescription> Describe(V4l2Io& io, int fd, const std::string& path) {
  v4l2_capability cap{};
  if (Xioctl(io, fd, VIDIOC_QUERYCAP, &cap) != 0) {
    const int e = errno;
    if (e == ENOTTY || e == EINVAL) {
      return Error{path + ": not a V4L2 device (VIDIOC_QUERYCAP: " + ErrnoText(e) +
                   "); run 'padface cameras' to list the cameras"};
    }
    return Error{path + ": cannot query the device: " + ErrnoText(e)};
  }
  CameraDescription d;
  d.path = path;
  d.card = reinterpret_cast<const char*>(cap.card);
  d.driver = reinterpret_cast<const char*>(cap.driver);
  d.bus_info = reinterpret_cast<const char*>(cap.bus_info);
  const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
    return Error{path + " (" + d.card + "): not a video capture device (it may be a metadata "
                 "or output node of the same camera; try the other /dev/video* nodes, see "
                 "'padface cameras')"};
  }
  if (!(caps & V4L2_CAP_STREAMING)) {
    return Error{path + " (" + d.card + "): the device does not support streaming I/O, which "
                 "padface needs"};
  }
  d.modes = EnumerateModes(io, fd);
  return d;
}

// Picks the usable mode nearest the wanted size, then rate, then format rank.
std::optional<CameraMode> ChooseMode(const std::vector<CameraMode>& modes, const CameraOptions& o) {
  std::optional<CameraMode> best;
  double best_cost = 0;
  for (const CameraMode& m : modes) {
    const int rank = FormatRank(m.fourcc);
    if (rank < 0) continue;
    const double size_cost = std::abs(std::log(static_cast<double>(m.width_px) * m.height_px /
                                               (static_cast<double>(o.width_px) * o.height_px)));
    const double fps_cost = m.fps > 0 ? std::abs(std::log(m.fps / o.fps)) : 1.0;
    const double cost = 4.0 * size_cost + fps_cost + 0.25 * rank + (m.emulated ? 0.5 : 0.0);
    if (!best || cost < best_cost) {
      best = m;
      best_cost = cost;
    }
  }
  return best;
}

}  // namespace

std::string FourccName(uint32_t f) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((f >> (8 * i)) & 0xFF);
    s += (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

Expected<CameraDescription> DescribeCamera(V4l2Io& io, const std::string& path) {
  const int fd = io.Open(path, O_RDWR | O_NONBLOCK);
  if (fd < 0) return Error{OpenAdvice(path, errno)};
  auto d = Describe(io, fd, path);
  io.Close(fd);
  return d;
}

Expected<std::unique_ptr<V4l2Camera>> V4l2Camera::Open(std::shared_ptr<V4l2Io> io,
                                                       const std::string& path,
                                                       const CameraOptions& options) {
  PADFACE_CHECK(io != nullptr, "V4l2Camera::Open needs an io");
  PADFACE_CHECK(options.width_px > 0 && options.height_px > 0 && options.fps > 0 &&
                    options.buffers >= 2,
                "invalid CameraOptions");
  const int fd = io->Open(path, O_RDWR | O_NONBLOCK);
  if (fd < 0) return Error{OpenAdvice(path, errno)};
  auto desc = Describe(*io, fd, path);
  if (!desc) {
    io->Close(fd);
    return desc.error();
  }
  auto chosen = ChooseMode(desc->modes, options);
  if (!chosen) {
    std::string offered;
    for (const CameraMode& m : desc->modes) {
      if (offered.find(FourccName(m.fourcc)) == std::string::npos) offered += " " + FourccName(m.fourcc);
    }
    io->Close(fd);
    return Error{path + " (" + desc->card + "): offers no pixel format padface can decode "
                 "(offered:" + (offered.empty() ? std::string(" none") : offered) +
                 "; usable: MJPG YUYV BGR3 RGB3); make sure libv4l2 is installed so it can "
                 "convert"};
  }
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<uint32_t>(chosen->width_px);
  fmt.fmt.pix.height = static_cast<uint32_t>(chosen->height_px);
  fmt.fmt.pix.pixelformat = chosen->fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_ANY;
  if (Xioctl(*io, fd, VIDIOC_S_FMT, &fmt) != 0) {
    const int e = errno;
    io->Close(fd);
    if (e == EBUSY) return Error{OpenAdvice(path, EBUSY)};
    return Error{path + ": cannot set format " + FourccName(chosen->fourcc) + " " +
                 std::to_string(chosen->width_px) + "x" + std::to_string(chosen->height_px) +
                 ": " + ErrnoText(e)};
  }
  CameraMode mode = *chosen;  // what the driver actually set
  mode.fourcc = fmt.fmt.pix.pixelformat;
  mode.width_px = static_cast<int>(fmt.fmt.pix.width);
  mode.height_px = static_cast<int>(fmt.fmt.pix.height);
  if (FormatRank(mode.fourcc) < 0) {
    io->Close(fd);
    return Error{path + ": the driver substituted format " + FourccName(mode.fourcc) +
                 ", which padface cannot decode"};
  }
  if (chosen->fps > 0) {
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator = static_cast<uint32_t>(std::lround(chosen->fps * 1000));
    if (Xioctl(*io, fd, VIDIOC_S_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator > 0) {
      mode.fps = static_cast<double>(parm.parm.capture.timeperframe.denominator) /
                 parm.parm.capture.timeperframe.numerator;
    }
  }
  return std::unique_ptr<V4l2Camera>(new V4l2Camera(std::move(io), fd, std::move(*desc), mode, options));
}

V4l2Camera::V4l2Camera(std::shared_ptr<V4l2Io> io, int fd, CameraDescription d, CameraMode m,
                       CameraOptions o)
    : io_(std::move(io)), fd_(fd), description_(std::move(d)), mode_(m), options_(o) {}

V4l2Camera::~V4l2Camera() { Release(); }

void V4l2Camera::Release() {
  if (fd_ < 0) return;
  if (streaming_ && !unplugged_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    Xioctl(*io_, fd_, VIDIOC_STREAMOFF, &type);
  }
  for (const Buffer& b : buffers_) {
    if (b.start) io_->Munmap(b.start, b.length);
  }
  buffers_.clear();
  io_->Close(fd_);
  fd_ = -1;
  streaming_ = false;
}

Status V4l2Camera::Start() {
  PADFACE_CHECK(fd_ >= 0 && !streaming_, "Start() on a closed or streaming camera");
  const std::string& path = description_.path;
  v4l2_requestbuffers req{};
  req.count = static_cast<uint32_t>(options_.buffers);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (Xioctl(*io_, fd_, VIDIOC_REQBUFS, &req) != 0) {
    const int e = errno;
    if (e == EBUSY) return Error{OpenAdvice(path, EBUSY)};
    return Error{path + ": cannot allocate capture buffers: " + ErrnoText(e)};
  }
  if (req.count < 2) return Error{path + ": the driver gave " + std::to_string(req.count) +
                                  " buffers; streaming needs at least 2"};
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = i;
    if (Xioctl(*io_, fd_, VIDIOC_QUERYBUF, &buf) != 0) {
      return Error{path + ": cannot query buffer " + std::to_string(i) + ": " + ErrnoText(errno)};
    }
    void* p = io_->Mmap(buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buf.m.offset);
    if (p == MAP_FAILED) return Error{path + ": cannot map buffer: " + ErrnoText(errno)};
    buffers_.push_back({p, buf.length});
    if (Xioctl(*io_, fd_, VIDIOC_QBUF, &buf) != 0) {
      return Error{path + ": cannot queue buffer: " + ErrnoText(errno)};
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Xioctl(*io_, fd_, VIDIOC_STREAMON, &type) != 0) {
    const int e = errno;
    if (e == EBUSY) return Error{OpenAdvice(path, EBUSY)};
    return Error{path + ": cannot start streaming: " + ErrnoText(e)};
  }
  streaming_ = true;
  return Status::Ok();
}

Expected<CameraFrame> V4l2Camera::Grab() {
  PADFACE_CHECK(streaming_, "Grab() before Start()");
  CameraFrame out;
  if (unplugged_) {
    out.state = GrabState::kUnplugged;
    return out;
  }
  const int ready = io_->Poll(fd_, options_.timeout_ms);
  if (ready == 0) return out;  // timeout
  if (ready < 0) {
    const int e = errno;
    if (IsGone(e)) {
      unplugged_ = true;
      out.state = GrabState::kUnplugged;
      return out;
    }
    return Error{description_.path + ": waiting for a frame failed: " + ErrnoText(e)};
  }
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  if (Xioctl(*io_, fd_, VIDIOC_DQBUF, &buf) != 0) {
    const int e = errno;
    if (e == EAGAIN) return out;  // spurious wake-up: treat as timeout
    if (IsGone(e)) {
      unplugged_ = true;
      out.state = GrabState::kUnplugged;
      return out;
    }
    return Error{description_.path + ": cannot take a frame: " + ErrnoText(e)};
  }
  PADFACE_CHECK(buf.index < buffers_.size(), "driver returned an unknown buffer");
  const Buffer& b = buffers_[buf.index];
  const size_t used = std::min<size_t>(buf.bytesused ? buf.bytesused : b.length, b.length);
  const uint8_t* data = static_cast<const uint8_t*>(b.start);
  const int w = mode_.width_px, h = mode_.height_px;
  cv::Mat bgr;
  switch (mode_.fourcc) {
    case V4L2_PIX_FMT_MJPEG:
      if (auto decoded = DecodeJpegBgr(data, used)) bgr = std::move(*decoded);
      break;
    case V4L2_PIX_FMT_YUYV:
      if (used >= static_cast<size_t>(w) * h * 2) {
        cv::cvtColor(cv::Mat(h, w, CV_8UC2, const_cast<uint8_t*>(data)), bgr, cv::COLOR_YUV2BGR_YUYV);
      }
      break;
    case V4L2_PIX_FMT_BGR24:
      if (used >= static_cast<size_t>(w) * h * 3) bgr = cv::Mat(h, w, CV_8UC3, const_cast<uint8_t*>(data)).clone();
      break;
    case V4L2_PIX_FMT_RGB24:
      if (used >= static_cast<size_t>(w) * h * 3) {
        cv::cvtColor(cv::Mat(h, w, CV_8UC3, const_cast<uint8_t*>(data)), bgr, cv::COLOR_RGB2BGR);
      }
      break;
    default:
      break;
  }
  out.sequence = buf.sequence;
  out.timestamp_s = static_cast<double>(buf.timestamp.tv_sec) + buf.timestamp.tv_usec * 1e-6;
  out.dropped_before = last_sequence_ && buf.sequence > *last_sequence_ + 1
                           ? buf.sequence - *last_sequence_ - 1
                           : 0;
  last_sequence_ = buf.sequence;
  // Give the buffer back before anything else can fail.
  if (Xioctl(*io_, fd_, VIDIOC_QBUF, &buf) != 0 && IsGone(errno)) unplugged_ = true;
  if (bgr.empty() || bgr.cols != w || bgr.rows != h) {
    return Error{description_.path + ": frame " + std::to_string(out.sequence) + " (" +
                 FourccName(mode_.fourcc) + ", " + std::to_string(used) +
                 " bytes) does not decode to a " + std::to_string(w) + "x" + std::to_string(h) +
                 " image"};
  }
  out.image_bgr = std::move(bgr);
  out.state = GrabState::kFrame;
  return out;
}

std::vector<CameraPath> ListCameraPaths(const std::string& dev_root) {
  namespace fs = std::filesystem;
  std::vector<CameraPath> out;
  std::error_code ec;
  auto add = [&](const fs::path& p) {
    std::error_code e2;
    const fs::path target = fs::weakly_canonical(p, e2);
    out.push_back({p.string(), e2 ? p.string() : target.string()});
  };
  std::vector<fs::path> nodes;
  for (const auto& e : fs::directory_iterator(dev_root, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("video", 0) == 0) nodes.push_back(e.path());
  }
  std::sort(nodes.begin(), nodes.end());
  for (const auto& n : nodes) add(n);
  for (const char* sub : {"v4l/by-id", "v4l/by-path"}) {
    std::vector<fs::path> links;
    for (const auto& e : fs::directory_iterator(fs::path(dev_root) / sub, ec)) links.push_back(e.path());
    std::sort(links.begin(), links.end());
    for (const auto& l : links) add(l);
  }
  return out;
}

}  // namespace padface::capture
