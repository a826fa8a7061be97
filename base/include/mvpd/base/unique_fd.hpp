// UniqueFd: sole owner of a file descriptor (after libcamera's UniqueFD). Move-only; the
// destructor closes. Every fd an mvpd library opens lives in one of these.
//
// BasicUniqueFd<Closer> is the same owner with another way to close: the V4L2 source's fds come
// through a system-call seam (an emulated device in tests), so they must be closed through that
// seam, not ::close (capture/v4l2.hpp: SeamFd). UniqueFd is the plain POSIX one.
// Thread safety: none (like a unique_ptr); hand it over by moving.
#pragma once

#include <unistd.h>

#include <utility>

namespace mvpd {

struct PosixFdCloser {
  // close() errors are ignored: POSIX leaves the fd state unspecified after EINTR, and retrying
  // could close a descriptor reused meanwhile by another thread.
  void operator()(int fd) const noexcept { ::close(fd); }
};

template <typename Closer>
class BasicUniqueFd {
 public:
  BasicUniqueFd() = default;
  // Takes ownership of `fd` (-1 = empty); `closer` releases it.
  explicit BasicUniqueFd(int fd, Closer closer = Closer()) noexcept
      : fd_(fd), closer_(std::move(closer)) {}
  BasicUniqueFd(BasicUniqueFd&& other) noexcept
      : fd_(other.release()), closer_(std::move(other.closer_)) {}
  BasicUniqueFd& operator=(BasicUniqueFd&& other) noexcept {
    if (this != &other) {
      reset();
      closer_ = std::move(other.closer_);
      fd_ = other.release();
    }
    return *this;
  }
  BasicUniqueFd(const BasicUniqueFd&) = delete;
  BasicUniqueFd& operator=(const BasicUniqueFd&) = delete;
  ~BasicUniqueFd() { reset(); }

  int get() const noexcept { return fd_; }
  bool valid() const noexcept { return fd_ >= 0; }
  explicit operator bool() const noexcept { return valid(); }

  // Gives up ownership without closing; the caller owns the returned fd.
  [[nodiscard]] int release() noexcept { return std::exchange(fd_, -1); }
  // Closes the owned fd (if any) and takes `fd`.
  void reset(int fd = -1) noexcept {
    if (fd_ >= 0 && fd_ != fd) closer_(fd_);
    fd_ = fd;
  }

 private:
  int fd_ = -1;
  Closer closer_{};
};

using UniqueFd = BasicUniqueFd<PosixFdCloser>;

}  // namespace mvpd
