#include "mvpd/capture/v4l2.hpp"

#include "mvpd/capture/jpeg.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include <spdlog/spdlog.h>

namespace mvpd::capture {

namespace {

class RealSyscalls final : public V4l2Syscalls {
 public:
  int open(const char* path, int flags) override { return ::open(path, flags | O_CLOEXEC); }
  int close(int fd) override { return ::close(fd); }
  int ioctl(int fd, unsigned long request, void* arg) override {
    int r;
    do {
      r = ::ioctl(fd, request, arg);
    } while (r == -1 && errno == EINTR);
    return r;
  }
  void* mmap(void* addr, std::size_t length, int prot, int flags, int fd, off_t offset) override {
    return ::mmap(addr, length, prot, flags, fd, offset);
  }
  int munmap(void* addr, std::size_t length) override { return ::munmap(addr, length); }
  int poll(struct pollfd* fds, nfds_t nfds, int timeout_ms) override {
    return ::poll(fds, nfds, timeout_ms);
  }
  ssize_t read(int fd, void* buffer, std::size_t count) override {
    return ::read(fd, buffer, count);
  }
};

int xioctl(V4l2Syscalls& sys, int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = sys.ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

}  // namespace

V4l2Syscalls& real_v4l2_syscalls() {
  static RealSyscalls sys;
  return sys;
}

PixelFormat pixel_format_from_fourcc(std::uint32_t fourcc) {
  switch (fourcc) {
    case V4L2_PIX_FMT_YUYV:
      return PixelFormat::kYuyv;
    case V4L2_PIX_FMT_MJPEG:
      return PixelFormat::kMjpeg;
    case V4L2_PIX_FMT_JPEG:
      return PixelFormat::kMjpeg;
    case V4L2_PIX_FMT_GREY:
      return PixelFormat::kGray8;
    case V4L2_PIX_FMT_RGB24:
      return PixelFormat::kRgb8;
    case V4L2_PIX_FMT_BGR24:
      return PixelFormat::kBgr8;
    case V4L2_PIX_FMT_NV12:
      return PixelFormat::kNv12;
    default:
      return PixelFormat::kUnknown;
  }
}

std::uint32_t fourcc_from_pixel_format(PixelFormat format) {
  switch (format) {
    case PixelFormat::kYuyv:
      return V4L2_PIX_FMT_YUYV;
    case PixelFormat::kMjpeg:
      return V4L2_PIX_FMT_MJPEG;
    case PixelFormat::kGray8:
      return V4L2_PIX_FMT_GREY;
    case PixelFormat::kRgb8:
      return V4L2_PIX_FMT_RGB24;
    case PixelFormat::kBgr8:
      return V4L2_PIX_FMT_BGR24;
    case PixelFormat::kNv12:
      return V4L2_PIX_FMT_NV12;
    default:
      return 0;
  }
}

std::string fourcc_to_string(std::uint32_t f) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    char c = static_cast<char>((f >> (8 * i)) & 0xFF);
    s += (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

V4l2Source::V4l2Source(std::string name, int camera_index, const SourceOptions& config,
                       V4l2Syscalls& sys)
    : Source(std::move(name), camera_index),
      config_(config),
      device_(config.v4l2() != nullptr ? config.v4l2()->device : std::string()),
      sys_(sys) {}

V4l2Source::~V4l2Source() {
  close();
}

Error V4l2Source::errno_error(const char* what, int err) const {
  ErrorCode code = ErrorCode::kIo;
  if (err == ENODEV || err == ENXIO || err == EBUSY) code = ErrorCode::kUnavailable;
  if (err == ENOENT) code = ErrorCode::kNotFound;
  return error(code, device_ + ": " + what + ": " + std::strerror(err));
}

Status V4l2Source::do_open() {
  PixelFormat want = PixelFormat::kYuyv;
  if (!config_.pixel_format.empty()) {
    auto f = parse_pixel_format(config_.pixel_format);
    if (!f.ok()) return error(ErrorCode::kInvalidInput, f.error().message);
    want = *f;
  }
  const std::uint32_t want_fourcc = fourcc_from_pixel_format(want);
  if (want_fourcc == 0) {
    return error(ErrorCode::kInvalidInput, std::string("pixel format ") + to_string(want) +
                                               " is not a V4L2 format (use yuyv, mjpeg, grey, "
                                               "rgb24 or nv12)");
  }

  const int fd = sys_.open(device_.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) return errno_error("cannot open", errno);
  fd_ = SeamFd(fd, SeamFdCloser{&sys_});

  v4l2_capability cap{};
  if (xioctl(sys_, fd_.get(), VIDIOC_QUERYCAP, &cap) < 0)
    return errno_error("VIDIOC_QUERYCAP", errno);
  const std::uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
    return error(ErrorCode::kInvalidInput, device_ + " is not a video capture device");
  }
  if (!(caps & V4L2_CAP_STREAMING)) {
    return error(ErrorCode::kInvalidInput, device_ + " does not support mmap streaming");
  }

  // The formats the device lists, for a useful message if ours is not among them.
  std::string listed;
  bool supported = false;
  for (std::uint32_t i = 0; i < 64; ++i) {
    v4l2_fmtdesc desc{};
    desc.index = i;
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(sys_, fd_.get(), VIDIOC_ENUM_FMT, &desc) < 0) break;
    if (!listed.empty()) listed += ", ";
    listed += fourcc_to_string(desc.pixelformat);
    supported = supported || desc.pixelformat == want_fourcc;
  }
  if (!supported) {
    return error(ErrorCode::kInvalidInput, device_ + " does not offer pixel format " +
                                               fourcc_to_string(want_fourcc) +
                                               " (it offers: " + listed + ")");
  }

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<std::uint32_t>(config_.width);
  fmt.fmt.pix.height = static_cast<std::uint32_t>(config_.height);
  fmt.fmt.pix.pixelformat = want_fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(sys_, fd_.get(), VIDIOC_S_FMT, &fmt) < 0) return errno_error("VIDIOC_S_FMT", errno);
  // S_FMT adjusts what it cannot do instead of failing: check what we got.
  if (fmt.fmt.pix.pixelformat != want_fourcc) {
    return error(ErrorCode::kInvalidInput, device_ + " refused pixel format " +
                                               fourcc_to_string(want_fourcc) + " (driver chose " +
                                               fourcc_to_string(fmt.fmt.pix.pixelformat) + ")");
  }
  if ((config_.width > 0 && static_cast<int>(fmt.fmt.pix.width) != config_.width) ||
      (config_.height > 0 && static_cast<int>(fmt.fmt.pix.height) != config_.height)) {
    return error(ErrorCode::kInvalidInput,
                 device_ + " cannot capture " + std::to_string(config_.width) + "x" +
                     std::to_string(config_.height) + " in " + fourcc_to_string(want_fourcc) +
                     " (nearest: " + std::to_string(fmt.fmt.pix.width) + "x" +
                     std::to_string(fmt.fmt.pix.height) + ")");
  }
  fourcc_ = fmt.fmt.pix.pixelformat;
  bytesperline_ = fmt.fmt.pix.bytesperline;
  sizeimage_ = fmt.fmt.pix.sizeimage;
  geometry_.width = static_cast<int>(fmt.fmt.pix.width);
  geometry_.height = static_cast<int>(fmt.fmt.pix.height);
  geometry_.format = want == PixelFormat::kGray8 ? PixelFormat::kGray8 : PixelFormat::kBgr8;

  // Frame rate. Drivers without S_PARM support run at their default rate: warn, go on.
  geometry_.fps = config_.fps;
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (config_.fps > 0) {
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator =
        static_cast<std::uint32_t>(std::lround(config_.fps * 1000.0));
    if (xioctl(sys_, fd_.get(), VIDIOC_S_PARM, &parm) < 0) {
      spdlog::warn("camera '{}': {}: VIDIOC_S_PARM failed ({}); using the driver's rate", name(),
                   device_, std::strerror(errno));
    } else if (parm.parm.capture.timeperframe.numerator > 0) {
      geometry_.fps = static_cast<double>(parm.parm.capture.timeperframe.denominator) /
                      parm.parm.capture.timeperframe.numerator;
      if (std::fabs(geometry_.fps - config_.fps) > 0.01) {
        spdlog::warn("camera '{}': {} runs at {:.2f} fps, not the requested {:.2f}", name(),
                     device_, geometry_.fps, config_.fps);
      }
    }
  }

  MVPD_TRY(set_controls());

  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(std::max(4, config_.buffers));
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(sys_, fd_.get(), VIDIOC_REQBUFS, &req) < 0)
    return errno_error("VIDIOC_REQBUFS", errno);
  if (req.count < 2) {
    return error(ErrorCode::kUnavailable,
                 device_ + " granted only " + std::to_string(req.count) + " buffers");
  }
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = i;
    if (xioctl(sys_, fd_.get(), VIDIOC_QUERYBUF, &buf) < 0)
      return errno_error("VIDIOC_QUERYBUF", errno);
    void* p = sys_.mmap(nullptr, buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_.get(),
                        static_cast<off_t>(buf.m.offset));
    if (p == MAP_FAILED) return errno_error("mmap", errno);
    mappings_.emplace_back(sys_, p, buf.length);
  }

  const std::size_t frame_bytes = static_cast<std::size_t>(geometry_.width) * geometry_.height *
                                  static_cast<std::size_t>(bytes_per_pixel(geometry_.format));
  pool_ = BufferPool::create(pool_size_, frame_bytes);
  spdlog::info("camera '{}': {} {}x{} {} at {:.2f} fps, {} buffers", name(), device_,
               geometry_.width, geometry_.height, fourcc_to_string(fourcc_), geometry_.fps,
               mappings_.size());
  return {};
}

Status V4l2Source::set_control(std::uint32_t id, std::int32_t value, const char* what,
                               bool required) {
  v4l2_queryctrl q{};
  q.id = id;
  if (xioctl(sys_, fd_.get(), VIDIOC_QUERYCTRL, &q) < 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) {
    if (required) {
      return error(ErrorCode::kInvalidInput,
                   device_ + " has no " + what + " control, but the rig sets one");
    }
    return {};
  }
  v4l2_control c{};
  c.id = id;
  c.value = std::clamp(value, q.minimum, q.maximum);
  if (c.value != value) {
    spdlog::warn("camera '{}': {} {} clamped to {} (range {}..{})", name(), what, value, c.value,
                 q.minimum, q.maximum);
  }
  if (xioctl(sys_, fd_.get(), VIDIOC_S_CTRL, &c) < 0) {
    return errno_error((std::string("setting ") + what).c_str(), errno);
  }
  return {};
}

Status V4l2Source::set_controls() {
  if (config_.exposure_us) {
    MVPD_TRY(set_control(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "exposure_auto", false));
    // V4L2_CID_EXPOSURE_ABSOLUTE counts in units of 100 us.
    MVPD_TRY(set_control(V4L2_CID_EXPOSURE_ABSOLUTE,
                         static_cast<std::int32_t>(std::lround(*config_.exposure_us / 100.0)),
                         "exposure_absolute", true));
  } else {
    MVPD_TRY(set_control(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_APERTURE_PRIORITY, "exposure_auto",
                         false));
  }
  if (config_.gain_db) {
    MVPD_TRY(set_control(V4L2_CID_AUTOGAIN, 0, "autogain", false));
    // V4L2 gain has driver units; the rig value is passed through (docs/capture.md).
    MVPD_TRY(set_control(V4L2_CID_GAIN, static_cast<std::int32_t>(std::lround(*config_.gain_db)),
                         "gain", true));
  } else {
    MVPD_TRY(set_control(V4L2_CID_AUTOGAIN, 1, "autogain", false));
  }
  return {};
}

Status V4l2Source::queue_buffer(std::uint32_t index) {
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  buf.index = index;
  if (xioctl(sys_, fd_.get(), VIDIOC_QBUF, &buf) < 0) return errno_error("VIDIOC_QBUF", errno);
  return {};
}

Status V4l2Source::do_start() {
  for (std::uint32_t i = 0; i < mappings_.size(); ++i) MVPD_TRY(queue_buffer(i));
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(sys_, fd_.get(), VIDIOC_STREAMON, &type) < 0)
    return errno_error("VIDIOC_STREAMON", errno);
  streaming_ = true;
  have_seq_ = false;
  return {};
}

Status V4l2Source::convert(const std::uint8_t* data, std::size_t bytes, Frame& frame) {
  const int w = geometry_.width, h = geometry_.height;
  const int out_type = geometry_.format == PixelFormat::kGray8 ? CV_8UC1 : CV_8UC3;
  cv::Mat out(h, w, out_type, frame.buffer.data());
  const std::size_t raw_needed = fourcc_ == V4L2_PIX_FMT_NV12
                                     ? static_cast<std::size_t>(bytesperline_) * h * 3 / 2
                                     : static_cast<std::size_t>(bytesperline_) * h;
  if (fourcc_ != V4L2_PIX_FMT_MJPEG && fourcc_ != V4L2_PIX_FMT_JPEG && bytes < raw_needed) {
    return error(ErrorCode::kIo, "short buffer: " + std::to_string(bytes) + " of " +
                                     std::to_string(raw_needed) + " bytes");
  }
  auto* src = const_cast<std::uint8_t*>(data);
  switch (fourcc_) {
    case V4L2_PIX_FMT_YUYV:
      cv::cvtColor(cv::Mat(h, w, CV_8UC2, src, bytesperline_), out, cv::COLOR_YUV2BGR_YUYV);
      break;
    case V4L2_PIX_FMT_NV12:
      cv::cvtColor(cv::Mat(h * 3 / 2, w, CV_8UC1, src, bytesperline_), out, cv::COLOR_YUV2BGR_NV12);
      break;
    case V4L2_PIX_FMT_RGB24:
      cv::cvtColor(cv::Mat(h, w, CV_8UC3, src, bytesperline_), out, cv::COLOR_RGB2BGR);
      break;
    case V4L2_PIX_FMT_BGR24:
    case V4L2_PIX_FMT_GREY:
      cv::Mat(h, w, out_type, src, bytesperline_).copyTo(out);
      break;
    case V4L2_PIX_FMT_MJPEG:
    case V4L2_PIX_FMT_JPEG: {
      Status st = decode_jpeg(data, bytes, w, h, geometry_.format, frame.buffer.data(),
                              w * bytes_per_pixel(geometry_.format));
      if (!st.ok()) return error(ErrorCode::kIo, "MJPEG frame " + st.error().message);
      break;
    }
    default:
      return error(ErrorCode::kInternal, "unhandled fourcc " + fourcc_to_string(fourcc_));
  }
  frame.width = w;
  frame.height = h;
  frame.stride = w * bytes_per_pixel(geometry_.format);
  frame.format = geometry_.format;
  return {};
}

Result<Frame> V4l2Source::do_next(int timeout_ms) {
  pollfd pfd{};
  pfd.fd = fd_.get();
  pfd.events = POLLIN;
  const int pr = sys_.poll(&pfd, 1, timeout_ms);
  if (pr < 0) {
    if (errno == EINTR) return error(ErrorCode::kTimeout, "interrupted");
    return errno_error("poll", errno);
  }
  if (pr == 0) {
    // No frame: a stalled or unplugged device. Ask the driver, so that a lost device is noticed
    // within one poll timeout even when it does not raise POLLERR.
    v4l2_capability cap{};
    if (xioctl(sys_, fd_.get(), VIDIOC_QUERYCAP, &cap) < 0 && (errno == ENODEV || errno == ENXIO)) {
      return errno_error("device lost", errno);
    }
    return error(ErrorCode::kTimeout, "no frame within " + std::to_string(timeout_ms) + " ms");
  }
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  if (xioctl(sys_, fd_.get(), VIDIOC_DQBUF, &buf) < 0) {
    const int err = errno;
    if (err == EAGAIN) return error(ErrorCode::kTimeout, "spurious wake-up (EAGAIN)");
    if (err == EIO) {
      counters_.decode_errors.fetch_add(1, std::memory_order_relaxed);
      return errno_error("VIDIOC_DQBUF", err);
    }
    if (err == ENODEV || err == ENXIO || (pfd.revents & (POLLERR | POLLHUP))) {
      return error(ErrorCode::kUnavailable, device_ + ": device lost (" + std::strerror(err) + ")");
    }
    return errno_error("VIDIOC_DQBUF", err);
  }
  const std::int64_t host_ns = monotonic_ns();
  if (buf.index >= mappings_.size()) {
    return error(ErrorCode::kInternal, "driver returned buffer index " + std::to_string(buf.index));
  }
  if (have_seq_ && buf.sequence > last_seq_ + 1) {
    counters_.drops.fetch_add(buf.sequence - last_seq_ - 1, std::memory_order_relaxed);
  }
  have_seq_ = true;
  last_seq_ = buf.sequence;

  Frame frame;
  Status converted = {};
  if (buf.flags & V4L2_BUF_FLAG_ERROR) {
    counters_.decode_errors.fetch_add(1, std::memory_order_relaxed);
    converted = error(ErrorCode::kIo, "driver flagged buffer " + std::to_string(buf.sequence) +
                                          " as corrupt (V4L2_BUF_FLAG_ERROR)");
  } else {
    frame.buffer = pool_->acquire();
    if (!frame.buffer) {
      counters_.drops.fetch_add(1, std::memory_order_relaxed);
      converted = error(ErrorCode::kIo, "no free frame buffer (consumer too slow)");
    } else {
      converted = convert(mappings_[buf.index].data(), buf.bytesused, frame);
      if (!converted.ok()) counters_.decode_errors.fetch_add(1, std::memory_order_relaxed);
    }
  }
  // The pixels are converted (copied) above, so the driver gets its buffer back at once.
  Status requeued = queue_buffer(buf.index);
  if (!requeued.ok()) {
    if (requeued.error().code == ErrorCode::kUnavailable) return std::move(requeued).error();
    spdlog::warn("{}", requeued.error().message);
  }
  if (!converted.ok()) return std::move(converted).error();
  frame.seq = buf.sequence;
  frame.device_ts_ns = static_cast<std::int64_t>(buf.timestamp.tv_sec) * 1000000000LL +
                       static_cast<std::int64_t>(buf.timestamp.tv_usec) * 1000LL;
  frame.host_ts_ns = host_ns;
  return frame;
}

void V4l2Source::do_stop() {
  if (!streaming_) return;
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  xioctl(sys_, fd_.get(), VIDIOC_STREAMOFF,
         &type);  // fails with ENODEV after an unplug: nothing to do
  streaming_ = false;
}

void V4l2Source::do_close() {
  do_stop();
  mappings_.clear();
  if (fd_.get() >= 0) {
    // Release the driver's buffers before closing (a real driver does it on close too).
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    xioctl(sys_, fd_.get(), VIDIOC_REQBUFS, &req);
    fd_.reset();
  }
  pool_.reset();  // frames still out keep the pool alive until they are released
}

}  // namespace mvpd::capture
