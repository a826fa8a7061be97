#include "mvpd/cli/stop.hpp"

#include <poll.h>
#include <pthread.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <system_error>

namespace mvpd::cli {

Result<SignalSet> SignalSet::open(std::initializer_list<int> signals) {
  sigset_t mask;
  sigemptyset(&mask);
  for (int s : signals) sigaddset(&mask, s);
  if (pthread_sigmask(SIG_BLOCK, &mask, nullptr) != 0) {
    return make_error(ErrorCode::kInternal, "cannot block the termination signals");
  }
  UniqueFd fd(signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK));
  if (!fd) {
    return make_error(ErrorCode::kIo, std::string("signalfd failed: ") + std::strerror(errno));
  }
  return SignalSet(std::move(fd));
}

std::optional<int> SignalSet::wait(std::chrono::milliseconds timeout) {
  pollfd p{fd_.get(), POLLIN, 0};
  const int ms = timeout.count() < 0 ? -1 : static_cast<int>(timeout.count());
  if (::poll(&p, 1, ms) <= 0) return std::nullopt;  // timeout, or EINTR: the caller loops
  signalfd_siginfo info{};
  if (::read(fd_.get(), &info, sizeof info) != static_cast<ssize_t>(sizeof info)) {
    return std::nullopt;
  }
  return static_cast<int>(info.ssi_signo);
}

void StopToken::request_stop() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (stopped_) return;
  stopped_ = true;
  stopped_cv_.notify_all();
  // Each callback runs with the lock released (it may take locks of its own, e.g. a reader's);
  // running_ lets ~StopCallback wait for exactly the one in progress.
  while (!callbacks_.empty()) {
    StopCallback* cb = callbacks_.back();
    callbacks_.pop_back();
    running_ = cb;
    lock.unlock();
    cb->fn_();
    lock.lock();
    running_ = nullptr;
    done_cv_.notify_all();
  }
}

bool StopToken::stop_requested() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stopped_;
}

bool StopToken::wait_until(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mutex_);
  return stopped_cv_.wait_until(lock, deadline, [this] { return stopped_; });
}

void StopToken::wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  stopped_cv_.wait(lock, [this] { return stopped_; });
}

StopCallback::StopCallback(StopToken& token, std::function<void()> fn)
    : token_(token), fn_(std::move(fn)) {
  {
    std::lock_guard<std::mutex> lock(token_.mutex_);
    if (!token_.stopped_) {
      token_.callbacks_.push_back(this);
      return;
    }
  }
  fn_();  // stopped already: run now, on this thread
}

StopCallback::~StopCallback() {
  std::unique_lock<std::mutex> lock(token_.mutex_);
  auto& list = token_.callbacks_;
  list.erase(std::remove(list.begin(), list.end(), this), list.end());
  token_.done_cv_.wait(lock, [this] { return token_.running_ != this; });
}

Result<std::unique_ptr<SignalStop>> SignalStop::start() {
  MVPD_ASSIGN_OR_RETURN(SignalSet signals, SignalSet::open({SIGINT, SIGTERM}));
  UniqueFd wake(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!wake) {
    return make_error(ErrorCode::kIo, std::string("eventfd failed: ") + std::strerror(errno));
  }
  try {
    return std::unique_ptr<SignalStop>(new SignalStop(std::move(signals), std::move(wake)));
  } catch (const std::system_error& e) {
    return make_error(ErrorCode::kIo, std::string("cannot start the signal thread: ") + e.what());
  }
}

SignalStop::SignalStop(SignalSet signals, UniqueFd wake)
    : signals_(std::move(signals)), wake_(std::move(wake)), thread_([this] { run(); }) {}

SignalStop::~SignalStop() {
  const std::uint64_t one = 1;
  // An eventfd write of 1 cannot block or fail short here (the counter is far from overflow).
  [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof one);
  thread_.join();
}

void SignalStop::run() {
  pollfd fds[2] = {{signals_.fd(), POLLIN, 0}, {wake_.get(), POLLIN, 0}};
  while (true) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return;  // cannot wait any more; the command still ends by its own limits
    }
    if (fds[1].revents != 0) return;
    // Further signals after the first are read and dropped: the stop is already under way.
    if (fds[0].revents != 0 && signals_.wait(std::chrono::milliseconds(0))) token_.request_stop();
  }
}

}  // namespace mvpd::cli
