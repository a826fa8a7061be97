// UniqueFd: sole owner of a POSIX file descriptor (after libcamera's UniqueFD). Move-only; the
// destructor closes. Every fd an mvpd library opens lives in one of these.
// Thread safety: none (like a unique_ptr); hand it over by moving.
#pragma once

#include <unistd.h>

#include <utility>

namespace mvpd {

class UniqueFd {
 public:
  UniqueFd() = default;
  // Takes ownership of `fd` (-1 = empty).
  explicit UniqueFd(int fd) noexcept : fd_(fd) {}
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    reset(other.release());
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd() { reset(); }

  int get() const noexcept { return fd_; }
  bool valid() const noexcept { return fd_ >= 0; }
  explicit operator bool() const noexcept { return valid(); }

  // Gives up ownership without closing; the caller owns the returned fd.
  [[nodiscard]] int release() noexcept { return std::exchange(fd_, -1); }
  // Closes the owned fd (if any) and takes `fd`. close() errors are ignored: POSIX leaves the
  // fd state unspecified after EINTR, and retrying could close a descriptor reused meanwhile.
  void reset(int fd = -1) noexcept {
    if (fd_ >= 0 && fd_ != fd) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_ = -1;
};

}  // namespace mvpd
