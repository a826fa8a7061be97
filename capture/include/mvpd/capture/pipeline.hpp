// The capture side of mvpd: one Source and one owned thread (CameraRunner) per camera, a
// Synchronizer assembling frame sets, and the FrameSetRing the consumer pops from.
//
//   camera threads --Frame--> Synchronizer --FrameSet--> FrameSetRing --pop()--> consumer
//
// A camera whose device is lost is closed and re-opened with exponential back-off (100 ms up to
// 2 s) by its own thread while the other cameras keep running; its partial sets are dropped and
// counted by the synchronizer meanwhile. Software-triggered cameras are fired together by one
// trigger thread at the highest fps among them.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "mvpd/capture/options/options.hpp"
#include "mvpd/capture/ring.hpp"
#include "mvpd/capture/source.hpp"
#include "mvpd/capture/synchronizer.hpp"
#include "mvpd/capture/synthetic.hpp"

namespace mvpd::capture {

class V4l2Syscalls;
class CharucoScene;

// Builds a source of a type capture does not know itself (`source: dds`: the frames of a remote
// capture node arrive through transport, which capture must not include). Called by
// make_source() on the creating thread; the source it returns is owned by the pipeline like any
// other. Errors are returned as they are (the daemon's message names the camera).
using ExternalSourceFactory =
    std::function<Result<std::unique_ptr<Source>>(const RigOptions& rig, int camera_index)>;

struct PipelineOptions {
  std::optional<RingPolicy> ring_policy;  // overrides sync.ring_policy (recording: lossless)
  V4l2Syscalls* v4l2 = nullptr;           // nullptr: the kernel
  int wait_timeout_ms = 200;              // camera thread wait per next() call
  std::size_t sync_queue_depth = 16;
  // `source: dds` cameras; empty: such a camera is refused (kInvalidInput) by make_source().
  ExternalSourceFactory external_sources;
  // Synthetic people scenes on the real-time grid (SyntheticScene's shared_clock): a capture
  // node (service.role: capture) sets it so that the synthetic cameras of several nodes agree.
  bool synthetic_shared_clock = false;
};

// Creates the source of one camera of the rig (not opened). Synthetic cameras with equal
// persons/seed/fps share `scenes` entries; charuco cameras with equal board/seed/fps share
// `charuco_scenes` entries (nullptr: a scene of its own). Errors: kInvalidInput for a source
// type this build lacks or a board file that does not load.
Result<std::unique_ptr<Source>> make_source(
    const RigOptions& rig, int camera_index, const PipelineOptions& options,
    std::vector<std::shared_ptr<SyntheticScene>>& scenes,
    std::vector<std::shared_ptr<CharucoScene>>* charuco_scenes = nullptr);

struct CameraStatus {
  std::string name;
  CameraState state = CameraState::kClosed;
  CameraCountersSnapshot counters;
  std::string last_error;
  // Monotonic time of the last frame the source could not deliver (corrupt, undecodable), 0
  // when none: a camera that streams bad frames is degraded, not running.
  std::int64_t last_bad_frame_ns = 0;
};

class CapturePipeline {
 public:
  // From a rig: one source per camera. Blocking: none (devices are opened by start()).
  static Result<std::unique_ptr<CapturePipeline>> create(const RigOptions& rig,
                                                         const PipelineOptions& options = {});
  // From ready-made sources (tests, benchmarks). sources[i] must have camera_index i.
  CapturePipeline(std::vector<std::unique_ptr<Source>> sources, const SynchronizerOptions& sync,
                  std::size_t ring_size, RingPolicy policy, const PipelineOptions& options = {});
  ~CapturePipeline();
  CapturePipeline(const CapturePipeline&) = delete;
  CapturePipeline& operator=(const CapturePipeline&) = delete;

  // Opens and starts every camera (blocking, device I/O), then starts the camera threads.
  // Errors: the first camera that cannot be opened (nothing is left running). Call once.
  Status start();
  // Closes the ring (waking the consumer and blocked producers), interrupts and joins the camera
  // threads, closes the cameras. Idempotent; called by the destructor.
  void stop();

  // Consumer side; see FrameSetRing::pop. Thread-safe with respect to the camera threads.
  bool pop(FrameSet& out, int timeout_ms) { return ring_->pop(out, timeout_ms); }
  FrameSetRing& ring() { return *ring_; }
  const Synchronizer& synchronizer() const { return *sync_; }
  int num_cameras() const { return static_cast<int>(runners_.size()); }
  const Source& source(int index) const {
    return *runners_[static_cast<std::size_t>(index)]->source;
  }
  // Every camera's state, counters and last error. A camera lost while streaming reads kLost
  // until it streams again (its source is closed between reconnection attempts); one that never
  // streamed reads its source's state. Any thread; takes each camera's error mutex briefly.
  std::vector<CameraStatus> camera_status() const;
  // True once every camera has reached the end of its stream (non-looping replays): nothing
  // more will come once the ring is drained. Any thread.
  bool finished() const;

 private:
  struct Runner {
    std::unique_ptr<Source> source;
    std::thread thread;
    mutable std::mutex error_mutex;
    std::string last_error;
    std::atomic<bool> finished{false};  // the source reached its end (non-looping replay)
    // Lost while streaming and not streaming again yet: between reconnection attempts the
    // source itself is closed, but the camera's status says lost (it is expected back).
    std::atomic<bool> reconnecting{false};
    std::atomic<std::int64_t> last_bad_frame_ns{0};
    // The camera thread's own: bad frames are logged at most once per kBadFrameLogPeriodNs.
    std::int64_t last_bad_frame_log_ns = 0;
    std::uint64_t bad_frames_unlogged = 0;
  };
  void run_camera(Runner& runner);
  void run_trigger(double fps);
  bool wait_backoff(int ms);

  PipelineOptions options_;
  std::vector<std::unique_ptr<Runner>> runners_;
  std::unique_ptr<FrameSetRing> ring_;
  std::unique_ptr<Synchronizer> sync_;
  std::vector<std::shared_ptr<SyntheticScene>> scenes_;
  std::vector<std::shared_ptr<CharucoScene>> charuco_scenes_;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  std::atomic<bool> stopping_{false};
  std::thread trigger_thread_;  // fires software-triggered cameras together
  bool started_ = false;
};

}  // namespace mvpd::capture
