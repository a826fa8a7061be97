#include "mvpd/capture/source.hpp"

namespace mvpd::capture {

const char* to_string(CameraState state) {
  switch (state) {
    case CameraState::kClosed:
      return "closed";
    case CameraState::kOpened:
      return "opened";
    case CameraState::kStreaming:
      return "streaming";
    case CameraState::kLost:
      return "lost";
  }
  return "?";
}

Error Source::wrong_state(const char* call) const {
  return error(ErrorCode::kInternal,
               std::string(call) + "() called in state " + to_string(state()));
}

Status Source::open() {
  if (state() != CameraState::kClosed) return wrong_state("open");
  Status s = do_open();
  if (!s.ok()) {
    do_close();
    return s;
  }
  state_.store(CameraState::kOpened, std::memory_order_release);
  return {};
}

Status Source::start() {
  if (state() != CameraState::kOpened) return wrong_state("start");
  Status s = do_start();
  if (!s.ok()) return s;
  state_.store(CameraState::kStreaming, std::memory_order_release);
  return {};
}

Result<Frame> Source::next(int timeout_ms) {
  if (state() != CameraState::kStreaming) return wrong_state("next");
  Result<Frame> r = do_next(timeout_ms);
  if (r.ok()) {
    r.value().camera = camera_index_;
    counters_.frames.fetch_add(1, std::memory_order_relaxed);
  } else if (r.error().code == ErrorCode::kUnavailable) {
    state_.store(CameraState::kLost, std::memory_order_release);
  } else if (r.error().code == ErrorCode::kTimeout) {
    counters_.timeouts.fetch_add(1, std::memory_order_relaxed);
  }
  return r;
}

Status Source::stop() {
  if (state() != CameraState::kStreaming) return wrong_state("stop");
  do_stop();
  state_.store(CameraState::kOpened, std::memory_order_release);
  return {};
}

void Source::close() {
  if (state() == CameraState::kClosed) return;
  if (state() == CameraState::kStreaming) do_stop();
  do_close();
  state_.store(CameraState::kClosed, std::memory_order_release);
}

}  // namespace mvpd::capture
