// Synchronous signal handling for the daemon: SIGTERM, SIGINT and SIGHUP are blocked in every
// thread and read from a signalfd by the main thread, so no code runs in signal context.
// Construct before starting any thread (threads inherit the blocked mask). Move-only RAII.
#pragma once

#include <chrono>
#include <optional>

#include "mvpd/base/result.hpp"

namespace mvpd::service {

class SignalSet {
 public:
  // Blocks SIGTERM, SIGINT, SIGHUP (and SIGPIPE, which is ignored) and opens the signalfd.
  static Result<SignalSet> open();
  SignalSet(SignalSet&& other) noexcept;
  SignalSet& operator=(SignalSet&& other) noexcept;
  SignalSet(const SignalSet&) = delete;
  SignalSet& operator=(const SignalSet&) = delete;
  ~SignalSet();

  // Waits up to `timeout` for a signal; returns its number, or nullopt on timeout.
  // Blocking; call from one thread.
  std::optional<int> wait(std::chrono::milliseconds timeout);

 private:
  explicit SignalSet(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace mvpd::service
