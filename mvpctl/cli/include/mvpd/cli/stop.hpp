// Turning SIGINT/SIGTERM into a clean stop, the one way every mvpd program does it: the signals
// are blocked in every thread and read synchronously from a signalfd, so no code ever runs in
// signal context and a signal cannot land on a DDS, camera or LibTorch thread.
//
//   SignalSet   owns the signalfd (UniqueFd). mvpd's main loop reads it directly (it also
//               handles SIGHUP and a second SIGTERM).
//   StopToken   a thread-safe "stop requested" flag that can be waited on and that runs the
//               registered StopCallbacks once, like C++20's std::stop_token.
//   SignalStop  a SignalSet plus the one thread that feeds it into a StopToken: what the tools
//               (record, fake-gige, echo, pub, stats) use.
//
// Blocking signals only works if it happens before other threads start (they inherit the mask):
// open a SignalSet or start a SignalStop on the main thread before creating any DDS entity,
// capture pipeline or thread pool. The mask stays blocked for the rest of the process: a second
// Ctrl-C during shutdown then stays pending instead of killing the process half-way.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/base/unique_fd.hpp"

namespace mvpd::cli {

class SignalSet {
 public:
  // Blocks `signals` in the calling thread and opens a signalfd for them.
  // Errors: kInternal (the mask cannot be set), kIo (signalfd failed).
  static Result<SignalSet> open(std::initializer_list<int> signals);

  // Waits up to `timeout` (negative: forever) for one of the signals; returns its number, or
  // nullopt on timeout. Blocking; call from one thread at a time.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  // The signalfd, readable while a signal is pending (for a poll() of several fds).
  int fd() const noexcept { return fd_.get(); }

 private:
  explicit SignalSet(UniqueFd fd) : fd_(std::move(fd)) {}
  UniqueFd fd_;
};

class StopCallback;

// Thread-safe: any thread may request a stop, query it or wait for it.
class StopToken {
 public:
  StopToken() = default;
  StopToken(const StopToken&) = delete;
  StopToken& operator=(const StopToken&) = delete;

  // Sets the flag, wakes every waiter, then runs the registered callbacks on this thread,
  // outside the token's lock. Only the first call does anything. Non-blocking apart from the
  // callbacks themselves.
  void request_stop();
  bool stop_requested() const;
  // Blocks until `deadline` or a stop request; true when a stop was requested.
  bool wait_until(std::chrono::steady_clock::time_point deadline);
  // Blocks until a stop request.
  void wait();

 private:
  friend class StopCallback;
  mutable std::mutex mutex_;
  std::condition_variable stopped_cv_;  // waiters for the flag
  std::condition_variable done_cv_;     // ~StopCallback waiting for its running callback
  bool stopped_ = false;
  std::vector<StopCallback*> callbacks_;  // registered, not yet run
  const StopCallback* running_ = nullptr;
};

// Runs `fn` once when `token` is asked to stop, for as long as this object lives; at once, on
// the constructing thread, when the stop was requested already. The destructor unregisters and
// waits for a running `fn` to return, so `fn` may use objects declared before this one (declare
// the callback after the reader it interrupts). Keep `fn` short and non-blocking: it runs on
// whichever thread requested the stop. Not movable.
class StopCallback {
 public:
  StopCallback(StopToken& token, std::function<void()> fn);
  ~StopCallback();
  StopCallback(const StopCallback&) = delete;
  StopCallback& operator=(const StopCallback&) = delete;

 private:
  friend class StopToken;
  StopToken& token_;
  std::function<void()> fn_;
};

// SIGINT and SIGTERM as a StopToken: blocks both (on the constructing thread, before any other
// thread starts) and owns the thread that waits on the signalfd and requests the stop. The
// destructor wakes that thread (an eventfd, no signal of its own) and joins it.
class SignalStop {
 public:
  // Errors: those of SignalSet::open, kIo when the eventfd or the thread cannot be created.
  static Result<std::unique_ptr<SignalStop>> start();
  ~SignalStop();
  SignalStop(const SignalStop&) = delete;
  SignalStop& operator=(const SignalStop&) = delete;

  StopToken& token() noexcept { return token_; }

 private:
  SignalStop(SignalSet signals, UniqueFd wake);
  void run();

  SignalSet signals_;
  UniqueFd wake_;  // eventfd: written by the destructor to end run()
  StopToken token_;
  std::thread thread_;
};

}  // namespace mvpd::cli
