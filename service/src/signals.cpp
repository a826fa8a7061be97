#include "mvpd/service/signals.hpp"

#include <poll.h>
#include <pthread.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>

namespace mvpd::service {

Result<SignalSet> SignalSet::open() {
  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGTERM);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGHUP);
  if (pthread_sigmask(SIG_BLOCK, &mask, nullptr) != 0) {
    return make_error(ErrorCode::kInternal, "cannot block termination signals");
  }
  std::signal(SIGPIPE, SIG_IGN);
  const int fd = signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK);
  if (fd < 0) {
    return make_error(ErrorCode::kIo, std::string("signalfd failed: ") + std::strerror(errno));
  }
  return SignalSet(fd);
}

SignalSet::SignalSet(SignalSet&& other) noexcept : fd_(other.fd_) {
  other.fd_ = -1;
}

SignalSet& SignalSet::operator=(SignalSet&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

SignalSet::~SignalSet() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<int> SignalSet::wait(std::chrono::milliseconds timeout) {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, static_cast<int>(timeout.count()));
  if (r <= 0) return std::nullopt;
  signalfd_siginfo info;
  const ssize_t n = ::read(fd_, &info, sizeof info);
  if (n != static_cast<ssize_t>(sizeof info)) return std::nullopt;
  return static_cast<int>(info.ssi_signo);
}

}  // namespace mvpd::service
