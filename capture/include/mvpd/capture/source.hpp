// One camera of the rig. Every source (V4L2, GigE, synthetic, replay) implements the same
// interface and the same explicit state machine, checked at each public entry:
//
//   kClosed --open()--> kOpened --start()--> kStreaming --stop()--> kOpened
//   kStreaming --next() reports the device lost--> kLost
//   any --close()--> kClosed          (a lost camera is closed, then opened again)
//
// A call in the wrong state returns ErrorCode::kInternal naming the camera, the call and the
// state; it never touches the device. Threading: open/start/next/stop/close are called by the
// one camera thread that owns the source (CameraRunner); state(), counters(), name() and
// interrupt() may be called from any thread.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "mvpd/base/result.hpp"
#include "mvpd/capture/frame.hpp"

namespace mvpd::capture {

enum class CameraState { kClosed, kOpened, kStreaming, kLost };
const char* to_string(CameraState state);

// What a source delivers once opened.
struct FrameGeometry {
  int width = 0;
  int height = 0;
  PixelFormat format = PixelFormat::kUnknown;  // kGray8 or kBgr8
  double fps = 0;
};

class Source {
 public:
  explicit Source(std::string name, int camera_index)
      : name_(std::move(name)), camera_index_(camera_index) {}
  virtual ~Source() = default;
  Source(const Source&) = delete;
  Source& operator=(const Source&) = delete;

  // kClosed -> kOpened. Opens the device, negotiates format, rate and controls, allocates the
  // buffer pool. Blocking (device I/O). Errors: kNotFound (no such device), kInvalidInput (a
  // setting the device refuses, e.g. an unsupported pixel format), kUnavailable, kIo.
  Status open();
  // kOpened -> kStreaming. Errors as open().
  Status start();
  // kStreaming only. Blocks up to timeout_ms for the next frame. Errors: kTimeout (no frame in
  // time; counted), kIo (one bad frame, counted as a decode error or drop; streaming goes on),
  // kUnavailable (device lost: state becomes kLost; close() and open() again to recover),
  // kNotFound (end of a non-looping replay).
  Result<Frame> next(int timeout_ms);
  // kStreaming -> kOpened.
  Status stop();
  // Any state -> kClosed; releases the device. Never fails.
  void close();
  // Makes a blocked next() (or an open() that waits for its device) return soon (used when
  // stopping). Any thread.
  virtual void interrupt() {}
  // The longest pause (ms) the pipeline leaves between two failed re-opens of a lost camera:
  // it starts at 100 ms and doubles up to this. A device that cannot say when it is back (a
  // V4L2 node, a GigE camera) is retried at most every 2 s, so that a camera that stays away
  // costs next to nothing. A source whose open() itself blocks until the device is back (for a
  // bounded time, woken by interrupt()) returns 0: it is re-opened at once and recovers the
  // moment its frames flow again. Any thread.
  virtual int reopen_backoff_max_ms() const { return 2000; }
  // Software-triggered cameras (trigger: software): the pipeline's trigger thread fires all of
  // them together once per frame interval. Any thread; thread-safe with the camera thread.
  // Errors: kUnavailable while the camera is not streaming.
  virtual bool software_triggered() const { return false; }
  virtual Status software_trigger() {
    return make_error(ErrorCode::kInvalidInput, "camera '" + name_ + "' has no software trigger");
  }

  CameraState state() const { return state_.load(std::memory_order_acquire); }
  const std::string& name() const { return name_; }
  int camera_index() const { return camera_index_; }
  const CameraCounters& counters() const { return counters_; }
  CameraCounters& counters() { return counters_; }
  // Valid after open().
  const FrameGeometry& geometry() const { return geometry_; }
  // Frames in the pool open() allocates: enough for the synchronizer queue, the ring and the
  // consumer's set (the pipeline sizes it). Call before open().
  void set_pool_size(std::size_t frames) { pool_size_ = frames; }
  // The pool the frames of this source come from (valid from open() to close(); null
  // otherwise), shared so that it can be inspected after the source closed: every buffer that
  // is not in a live Frame is available(). Call from the owning thread, or while streaming (the
  // camera thread replaces it only when it re-opens).
  std::shared_ptr<const BufferPool> buffer_pool() const { return pool_; }

 protected:
  virtual Status do_open() = 0;
  virtual Status do_start() = 0;
  virtual Result<Frame> do_next(int timeout_ms) = 0;
  virtual void do_stop() = 0;
  virtual void do_close() = 0;

  Error error(ErrorCode code, const std::string& message) const {
    return make_error(code, "camera '" + name_ + "': " + message);
  }

  FrameGeometry geometry_;
  CameraCounters counters_;
  std::size_t pool_size_ = 32;
  std::shared_ptr<BufferPool> pool_;  // allocated by do_open(), released by do_close()

 private:
  Error wrong_state(const char* call) const;
  std::string name_;
  int camera_index_;
  std::atomic<CameraState> state_{CameraState::kClosed};
};

}  // namespace mvpd::capture
