#include "mvpd/capture/testing/v4l2_emulator.hpp"

#include <fcntl.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include "mvpd/capture/jpeg.hpp"

namespace mvpd::capture::testing {

namespace {

constexpr std::uint32_t kOffsetStride = 1u << 20;  // mmap cookie per buffer

int fail(int err) {
  errno = err;
  return -1;
}

std::uint32_t bytes_per_line(std::uint32_t fourcc, std::uint32_t width) {
  switch (fourcc) {
    case V4L2_PIX_FMT_YUYV:
      return width * 2;
    case V4L2_PIX_FMT_RGB24:
    case V4L2_PIX_FMT_BGR24:
      return width * 3;
    case V4L2_PIX_FMT_MJPEG:
      return 0;
    default:
      return width;  // GREY, NV12 (luma plane)
  }
}

std::uint32_t size_image(std::uint32_t fourcc, std::uint32_t width, std::uint32_t height) {
  switch (fourcc) {
    case V4L2_PIX_FMT_NV12:
      return width * height * 3 / 2;
    case V4L2_PIX_FMT_MJPEG:
      return width * height * 2 + 4096;  // worst-case JPEG
    default:
      return bytes_per_line(fourcc, width) * height;
  }
}

}  // namespace

V4l2Emulator::V4l2Emulator(V4l2EmulatorOptions options) : options_(std::move(options)) {
  const EmulatedFormat& f = options_.formats.front();
  format_.width = static_cast<std::uint32_t>(f.width);
  format_.height = static_cast<std::uint32_t>(f.height);
  format_.pixelformat = f.fourcc;
  format_.field = V4L2_FIELD_NONE;
  format_.bytesperline = bytes_per_line(f.fourcc, format_.width);
  format_.sizeimage = size_image(f.fourcc, format_.width, format_.height);
  format_.colorspace = V4L2_COLORSPACE_SRGB;
  timeperframe_ = {1000, static_cast<std::uint32_t>(std::lround(options_.default_fps * 1000))};
  auto add = [&](std::uint32_t id, const char* name, std::uint32_t type, int min, int max,
                 int def) {
    Control c;
    c.query.id = id;
    c.query.type = type;
    std::snprintf(reinterpret_cast<char*>(c.query.name), sizeof(c.query.name), "%s", name);
    c.query.minimum = min;
    c.query.maximum = max;
    c.query.step = 1;
    c.query.default_value = def;
    c.value = def;
    controls_[id] = c;
  };
  if (options_.has_exposure) {
    add(V4L2_CID_EXPOSURE_AUTO, "Auto Exposure", V4L2_CTRL_TYPE_MENU, 0, 3,
        V4L2_EXPOSURE_APERTURE_PRIORITY);
    add(V4L2_CID_EXPOSURE_ABSOLUTE, "Exposure Time, Absolute", V4L2_CTRL_TYPE_INTEGER, 1, 5000,
        156);
  }
  if (options_.has_gain) {
    add(V4L2_CID_AUTOGAIN, "Gain, Automatic", V4L2_CTRL_TYPE_BOOLEAN, 0, 1, 1);
    add(V4L2_CID_GAIN, "Gain", V4L2_CTRL_TYPE_INTEGER, 0, 100, 0);
  }
}

V4l2Emulator::~V4l2Emulator() = default;

std::uint8_t V4l2Emulator::pattern(std::uint32_t sequence, int x, int y) {
  return static_cast<std::uint8_t>((x * 3 + y * 5 + sequence * 7) & 0xFF);
}

int V4l2Emulator::open(const char* path, int flags) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (options_.path != path || !present_) return fail(ENOENT);
  const int fd = next_fd_++;
  fds_[fd] = flags;
  return fd;
}

int V4l2Emulator::close(int fd) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = fds_.find(fd);
  if (it == fds_.end()) return fail(EBADF);
  fds_.erase(it);
  if (fd == owner_fd_) {  // closing the streaming fd stops streaming and frees the buffers
    streaming_ = false;
    if (mapped_ == 0) buffers_.clear();
    owner_fd_ = -1;
  }
  cv_.notify_all();
  return 0;
}

void V4l2Emulator::adjust_format(v4l2_pix_format& pix) const {
  // Drivers never fail S_FMT for an unknown format: they pick the nearest thing they can do.
  const EmulatedFormat* best = nullptr;
  long best_cost = 0;
  for (const auto& f : options_.formats) {
    long cost = std::labs(static_cast<long>(pix.width) - f.width) +
                std::labs(static_cast<long>(pix.height) - f.height);
    if (f.fourcc != pix.pixelformat) cost += 1000000;
    if (best == nullptr || cost < best_cost) {
      best = &f;
      best_cost = cost;
    }
  }
  pix.pixelformat = best->fourcc;
  pix.width = static_cast<std::uint32_t>(best->width);
  pix.height = static_cast<std::uint32_t>(best->height);
  pix.field = V4L2_FIELD_NONE;
  pix.bytesperline = bytes_per_line(pix.pixelformat, pix.width);
  pix.sizeimage = size_image(pix.pixelformat, pix.width, pix.height);
  pix.colorspace = V4L2_COLORSPACE_SRGB;
}

std::int64_t V4l2Emulator::period_ns() const {
  return static_cast<std::int64_t>(1e9 * timeperframe_.numerator / timeperframe_.denominator);
}

void V4l2Emulator::fill(Buffer& b, std::uint32_t seq) {
  const int w = static_cast<int>(format_.width), h = static_cast<int>(format_.height);
  std::uint8_t* p = b.memory.data();
  std::uint32_t used = format_.sizeimage;
  switch (format_.pixelformat) {
    case V4L2_PIX_FMT_YUYV:
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          p[(y * w + x) * 2] = pattern(seq, x, y);
          p[(y * w + x) * 2 + 1] = 128;  // U and V alternate; both neutral
        }
      break;
    case V4L2_PIX_FMT_NV12:
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) p[y * w + x] = pattern(seq, x, y);
      std::memset(p + w * h, 128, static_cast<std::size_t>(w * h / 2));
      break;
    case V4L2_PIX_FMT_RGB24:
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const std::uint8_t v = pattern(seq, x, y);
          p[(y * w + x) * 3] = v;
          p[(y * w + x) * 3 + 1] = static_cast<std::uint8_t>(v ^ 0x55);
          p[(y * w + x) * 3 + 2] = static_cast<std::uint8_t>(255 - v);
        }
      break;
    case V4L2_PIX_FMT_MJPEG: {
      scratch_.resize(static_cast<std::size_t>(w * h));
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          scratch_[static_cast<std::size_t>(y * w + x)] = pattern(seq, x, y);
      std::vector<std::uint8_t> jpeg;
      (void)encode_jpeg(scratch_.data(), w, h, w, PixelFormat::kGray8, 95, jpeg);
      if (corrupt_jpeg_ > 0) {
        --corrupt_jpeg_;
        for (std::size_t i = 2; i < jpeg.size(); ++i) jpeg[i] = static_cast<std::uint8_t>(i * 31);
      }
      used = static_cast<std::uint32_t>(std::min(jpeg.size(), b.memory.size()));
      std::memcpy(p, jpeg.data(), used);
      break;
    }
    default:
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) p[y * w + x] = pattern(seq, x, y);
  }
  b.info.bytesused = used;
}

void V4l2Emulator::advance(std::int64_t now_ns) {
  if (!streaming_ || !present_) return;
  const std::int64_t period = period_ns();
  if (now_ns - next_frame_ns_ > 2'000'000'000) {  // nobody looked for seconds: skip ahead
    const std::int64_t skipped = (now_ns - next_frame_ns_) / period;
    sequence_ += static_cast<std::uint32_t>(skipped);
    produced_ += static_cast<std::uint64_t>(skipped);
    next_frame_ns_ += skipped * period;
  }
  while (next_frame_ns_ <= now_ns) {
    const std::int64_t t = next_frame_ns_;
    next_frame_ns_ += period;
    if (stalled_) continue;
    const std::uint32_t seq = sequence_++;
    ++produced_;
    if (gap_ > 0) {
      --gap_;
      continue;
    }
    Buffer* target = nullptr;  // the oldest queued buffer (FIFO, like vb2)
    for (auto& b : buffers_) {
      if (b.queued && (target == nullptr || b.info.reserved < target->info.reserved)) target = &b;
    }
    if (target == nullptr) continue;  // no buffer queued: the frame is lost, the sequence shows it
    fill(*target, seq);
    target->queued = false;
    target->done = true;
    target->info.sequence = seq;
    target->info.timestamp.tv_sec = t / 1000000000;
    target->info.timestamp.tv_usec = (t % 1000000000) / 1000;
    target->info.flags =
        V4L2_BUF_FLAG_MAPPED | V4L2_BUF_FLAG_DONE | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    if (buffer_error_ > 0) {
      --buffer_error_;
      target->info.flags |= V4L2_BUF_FLAG_ERROR;
    }
    done_order_.push_back(target->info.index);
  }
}

bool V4l2Emulator::frame_ready() const {
  return !done_order_.empty();
}

int V4l2Emulator::ioctl(int fd, unsigned long request, void* arg) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto it = fds_.find(fd);
  if (it == fds_.end()) return fail(EBADF);
  if (!present_) return fail(ENODEV);
  return do_ioctl(request, arg, (it->second & O_NONBLOCK) != 0, lock);
}

int V4l2Emulator::do_ioctl(unsigned long request, void* arg, bool nonblocking,
                           std::unique_lock<std::mutex>& lock) {
  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto* cap = static_cast<v4l2_capability*>(arg);
      std::memset(cap, 0, sizeof(*cap));
      std::snprintf(reinterpret_cast<char*>(cap->driver), sizeof(cap->driver), "mvpd-emu");
      std::snprintf(reinterpret_cast<char*>(cap->card), sizeof(cap->card), "%s",
                    options_.card.c_str());
      std::snprintf(reinterpret_cast<char*>(cap->bus_info), sizeof(cap->bus_info), "emulated");
      cap->version = 0x060100;
      cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
      cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      auto* d = static_cast<v4l2_fmtdesc*>(arg);
      if (d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
      std::vector<std::uint32_t> unique;
      for (const auto& f : options_.formats) {
        if (std::find(unique.begin(), unique.end(), f.fourcc) == unique.end())
          unique.push_back(f.fourcc);
      }
      if (d->index >= unique.size()) return fail(EINVAL);
      d->pixelformat = unique[d->index];
      d->flags = d->pixelformat == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
      std::snprintf(reinterpret_cast<char*>(d->description), sizeof(d->description), "%s",
                    fourcc_to_string(d->pixelformat).c_str());
      return 0;
    }
    case VIDIOC_G_FMT: {
      auto* f = static_cast<v4l2_format*>(arg);
      if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
      f->fmt.pix = format_;
      return 0;
    }
    case VIDIOC_TRY_FMT:
    case VIDIOC_S_FMT: {
      auto* f = static_cast<v4l2_format*>(arg);
      if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
      if (request == VIDIOC_S_FMT && !buffers_.empty()) return fail(EBUSY);
      adjust_format(f->fmt.pix);
      if (request == VIDIOC_S_FMT) format_ = f->fmt.pix;
      return 0;
    }
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM: {
      auto* p = static_cast<v4l2_streamparm*>(arg);
      if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
      if (request == VIDIOC_S_PARM) {
        v4l2_fract t = p->parm.capture.timeperframe;
        if (t.numerator == 0 || t.denominator == 0) t = {1, 30};
        const double fps = static_cast<double>(t.denominator) / t.numerator;
        if (fps > options_.max_fps) t = {1000, static_cast<std::uint32_t>(options_.max_fps * 1000)};
        if (fps < 1) t = {1, 1};
        timeperframe_ = t;
      }
      std::memset(&p->parm, 0, sizeof(p->parm));
      p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
      p->parm.capture.timeperframe = timeperframe_;
      return 0;
    }
    case VIDIOC_QUERYCTRL: {
      auto* q = static_cast<v4l2_queryctrl*>(arg);
      auto c = controls_.find(q->id);
      if (c == controls_.end()) return fail(EINVAL);
      *q = c->second.query;
      return 0;
    }
    case VIDIOC_G_CTRL:
    case VIDIOC_S_CTRL: {
      auto* ctl = static_cast<v4l2_control*>(arg);
      auto c = controls_.find(ctl->id);
      if (c == controls_.end()) return fail(EINVAL);
      if (request == VIDIOC_G_CTRL) {
        ctl->value = c->second.value;
        return 0;
      }
      if (ctl->value < c->second.query.minimum || ctl->value > c->second.query.maximum) {
        return fail(ERANGE);
      }
      c->second.value = ctl->value;
      return 0;
    }
    case VIDIOC_REQBUFS: {
      auto* r = static_cast<v4l2_requestbuffers*>(arg);
      if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP)
        return fail(EINVAL);
      if (streaming_) return fail(EBUSY);
      if (r->count == 0) {
        if (mapped_ > 0) return fail(EBUSY);  // vb2: buffers still mapped
        buffers_.clear();
        done_order_.clear();
        return 0;
      }
      if (mapped_ > 0) return fail(EBUSY);
      r->count = std::min(r->count, options_.max_buffers);
      buffers_.clear();
      buffers_.resize(r->count);
      for (std::uint32_t i = 0; i < r->count; ++i) {
        Buffer& b = buffers_[i];
        b.memory.assign(format_.sizeimage, 0);
        b.info = {};
        b.info.index = i;
        b.info.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.info.memory = V4L2_MEMORY_MMAP;
        b.info.length = format_.sizeimage;
        b.info.m.offset = i * kOffsetStride;
      }
      done_order_.clear();
      return 0;
    }
    case VIDIOC_QUERYBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (b->index >= buffers_.size()) return fail(EINVAL);
      *b = buffers_[b->index].info;
      return 0;
    }
    case VIDIOC_QBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (b->index >= buffers_.size() || b->memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
      Buffer& buf = buffers_[b->index];
      if (buf.queued || buf.done) return fail(EINVAL);  // already owned by the driver
      buf.queued = true;
      buf.info.reserved = ++queue_order_;  // FIFO order of queued buffers
      return 0;
    }
    case VIDIOC_DQBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (!streaming_) return fail(EINVAL);
      for (;;) {
        advance(monotonic_ns());
        if (!present_) return fail(ENODEV);
        if (eio_ > 0) {
          --eio_;
          return fail(EIO);
        }
        if (frame_ready()) {
          if (eagain_ > 0) {
            --eagain_;
            return fail(EAGAIN);
          }
          break;
        }
        if (nonblocking) return fail(EAGAIN);
        cv_.wait_until(
            lock, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(next_frame_ns_)));
        if (!streaming_) return fail(EINVAL);
      }
      const std::uint32_t index = done_order_.front();
      done_order_.erase(done_order_.begin());
      Buffer& buf = buffers_[index];
      buf.done = false;
      *b = buf.info;
      b->flags &= ~static_cast<std::uint32_t>(V4L2_BUF_FLAG_DONE);
      return 0;
    }
    case VIDIOC_STREAMON: {
      if (buffers_.empty()) return fail(EINVAL);
      if (!streaming_) {
        streaming_ = true;
        next_frame_ns_ = monotonic_ns() + period_ns();
      }
      return 0;
    }
    case VIDIOC_STREAMOFF: {
      streaming_ = false;
      for (auto& b : buffers_) b.queued = b.done = false;  // all buffers back to the user
      done_order_.clear();
      cv_.notify_all();
      return 0;
    }
    default:
      return fail(ENOTTY);
  }
}

void* V4l2Emulator::mmap(void*, std::size_t length, int, int flags, int fd, off_t offset) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fds_.find(fd) == fds_.end()) {
    errno = EBADF;
    return MAP_FAILED;
  }
  const std::uint32_t index = static_cast<std::uint32_t>(offset) / kOffsetStride;
  if (!(flags & MAP_SHARED) || index >= buffers_.size() ||
      static_cast<std::uint32_t>(offset) % kOffsetStride != 0 ||
      length > buffers_[index].memory.size() || buffers_[index].mapped) {
    errno = EINVAL;
    return MAP_FAILED;
  }
  owner_fd_ = fd;
  buffers_[index].mapped = true;
  ++mapped_;
  return buffers_[index].memory.data();
}

int V4l2Emulator::munmap(void* addr, std::size_t) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& b : buffers_) {
    if (b.mapped && b.memory.data() == addr) {
      b.mapped = false;
      --mapped_;
      if (mapped_ == 0 && owner_fd_ < 0) buffers_.clear();  // fd already closed
      return 0;
    }
  }
  return fail(EINVAL);
}

int V4l2Emulator::poll(struct pollfd* fds, nfds_t nfds, int timeout_ms) {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    advance(monotonic_ns());
    int ready = 0;
    for (nfds_t i = 0; i < nfds; ++i) {
      fds[i].revents = 0;
      if (fds_.find(fds[i].fd) == fds_.end()) {
        fds[i].revents = POLLNVAL;
      } else if (!present_) {
        fds[i].revents = POLLERR | POLLHUP;
      } else if (streaming_ && frame_ready() && (fds[i].events & POLLIN)) {
        fds[i].revents = POLLIN | POLLRDNORM;
      } else if (!streaming_ && (fds[i].events & POLLIN)) {
        fds[i].revents = POLLERR;  // vb2: polling a queue that is not streaming
      }
      if (fds[i].revents != 0) ++ready;
    }
    if (ready > 0) return ready;
    if (timeout_ms == 0 || std::chrono::steady_clock::now() >= deadline) return 0;
    auto wake = deadline;
    if (streaming_ && !stalled_) {
      wake = std::min(
          wake, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(next_frame_ns_)));
    }
    cv_.wait_until(lock, wake);
  }
}

ssize_t V4l2Emulator::read(int fd, void*, std::size_t) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fds_.find(fd) == fds_.end()) return fail(EBADF);
  return fail(EINVAL);  // no read() I/O: V4L2_CAP_READWRITE is not advertised
}

void V4l2Emulator::inject_eagain(int n) {
  std::lock_guard<std::mutex> lock(mutex_);
  eagain_ += n;
}
void V4l2Emulator::inject_dqbuf_eio(int n) {
  std::lock_guard<std::mutex> lock(mutex_);
  eio_ += n;
}
void V4l2Emulator::inject_buffer_error(int n) {
  std::lock_guard<std::mutex> lock(mutex_);
  buffer_error_ += n;
}
void V4l2Emulator::inject_corrupt_jpeg(int n) {
  std::lock_guard<std::mutex> lock(mutex_);
  corrupt_jpeg_ += n;
}
void V4l2Emulator::inject_sequence_gap(int n) {
  std::lock_guard<std::mutex> lock(mutex_);
  gap_ += n;
}
void V4l2Emulator::set_stalled(bool s) {
  std::lock_guard<std::mutex> lock(mutex_);
  stalled_ = s;
  cv_.notify_all();
}
void V4l2Emulator::unplug() {
  std::lock_guard<std::mutex> lock(mutex_);
  present_ = false;
  streaming_ = false;
  cv_.notify_all();
}
void V4l2Emulator::replug() {
  std::lock_guard<std::mutex> lock(mutex_);
  present_ = true;
}
int V4l2Emulator::open_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(fds_.size());
}
int V4l2Emulator::mapping_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return mapped_;
}
bool V4l2Emulator::streaming() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return streaming_;
}
std::uint32_t V4l2Emulator::current_fourcc() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return format_.pixelformat;
}
double V4l2Emulator::current_fps() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<double>(timeperframe_.denominator) / timeperframe_.numerator;
}
std::int32_t V4l2Emulator::control(std::uint32_t id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto c = controls_.find(id);
  return c == controls_.end() ? -1 : c->second.value;
}
std::uint64_t V4l2Emulator::frames_produced() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return produced_;
}

}  // namespace mvpd::capture::testing
