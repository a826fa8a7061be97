// V4L2 capture (`source: v4l2`): mmap streaming with poll, format/rate/control negotiation,
// driver timestamps, MJPEG decoding, device-loss detection.
//
// Every system call of this source goes through V4l2Syscalls, a seam with the kernel's calling
// convention (-1 and errno on failure). RealV4l2Syscalls forwards to the kernel;
// testing::V4l2Emulator (mvpd/capture/testing/v4l2_emulator.hpp, target mvpd::capture_testing)
// implements the V4L2 ioctl protocol in process so that the
// same source code is tested where no /dev/video exists.
#pragma once

#include <poll.h>
#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mvpd/base/unique_fd.hpp"
#include "mvpd/capture/options/options.hpp"
#include "mvpd/capture/source.hpp"

namespace mvpd::capture {

class V4l2Syscalls {
 public:
  virtual ~V4l2Syscalls() = default;
  virtual int open(const char* path, int flags) = 0;
  virtual int close(int fd) = 0;
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  virtual void* mmap(void* addr, std::size_t length, int prot, int flags, int fd, off_t offset) = 0;
  virtual int munmap(void* addr, std::size_t length) = 0;
  virtual int poll(struct pollfd* fds, nfds_t nfds, int timeout_ms) = 0;
  virtual ssize_t read(int fd, void* buffer, std::size_t count) = 0;
};

// The kernel. Thread-safe (stateless).
V4l2Syscalls& real_v4l2_syscalls();

// Maps a V4L2 fourcc to the capture PixelFormat (kUnknown if not one we decode), and back.
PixelFormat pixel_format_from_fourcc(std::uint32_t fourcc);
std::uint32_t fourcc_from_pixel_format(PixelFormat format);
std::string fourcc_to_string(std::uint32_t fourcc);

// RAII over the seam: a file descriptor (base's owner, closed through the seam) and a buffer
// mapping, each released exactly once.
struct SeamFdCloser {
  V4l2Syscalls* sys = nullptr;
  void operator()(int fd) const noexcept { sys->close(fd); }
};
using SeamFd = BasicUniqueFd<SeamFdCloser>;

class SeamMapping {
 public:
  SeamMapping(V4l2Syscalls& sys, void* data, std::size_t length)
      : sys_(&sys), data_(data), length_(length) {}
  SeamMapping(SeamMapping&& o) noexcept : sys_(o.sys_), data_(o.data_), length_(o.length_) {
    o.data_ = nullptr;
  }
  SeamMapping& operator=(SeamMapping&&) = delete;
  ~SeamMapping() {
    if (data_ != nullptr) sys_->munmap(data_, length_);
  }
  const std::uint8_t* data() const { return static_cast<const std::uint8_t*>(data_); }
  std::size_t length() const { return length_; }

 private:
  V4l2Syscalls* sys_;
  void* data_;
  std::size_t length_;
};

class V4l2Source final : public Source {
 public:
  // `sys` is borrowed and must outlive the source. config.pixel_format empty = YUYV.
  // `config` must hold V4l2Options (config.v4l2() != nullptr).
  V4l2Source(std::string name, int camera_index, const SourceOptions& config, V4l2Syscalls& sys);
  ~V4l2Source() override;

  // After open(): the fourcc, size and frame interval the driver agreed to.
  std::uint32_t negotiated_fourcc() const { return fourcc_; }
  double negotiated_fps() const { return geometry_.fps; }
  int buffer_count() const { return static_cast<int>(mappings_.size()); }

 protected:
  Status do_open() override;
  Status do_start() override;
  Result<Frame> do_next(int timeout_ms) override;
  void do_stop() override;
  void do_close() override;

 private:
  Status set_controls();
  Status set_control(std::uint32_t id, std::int32_t value, const char* what, bool required);
  Status queue_buffer(std::uint32_t index);
  Error errno_error(const char* what, int err) const;
  Status convert(const std::uint8_t* data, std::size_t bytes, Frame& frame);

  SourceOptions config_;
  std::string device_;  // config_'s device path
  V4l2Syscalls& sys_;
  SeamFd fd_;
  std::uint32_t fourcc_ = 0;
  std::uint32_t bytesperline_ = 0;
  std::uint32_t sizeimage_ = 0;
  std::vector<SeamMapping> mappings_;  // destroyed before fd_ (declared after it)
  bool streaming_ = false;
  bool have_seq_ = false;
  std::uint32_t last_seq_ = 0;
};

}  // namespace mvpd::capture
