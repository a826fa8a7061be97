// Camera frames over DDS: a capture node (mvpd with service.role: capture) publishes each frame
// of its cameras on the frames topic (Options::frames_topic, one keyed topic, key = (rig,
// camera)); an inference node receives the cameras it lists (`source: {type: dds, rig, camera}`)
// through one FrameSubscriber with a bounded FrameChannel per camera. Plain C++ types only
// (types.hpp: CameraFrame); the daemon's bridge (service/src/frame_link.hpp) turns them into
// capture frames and back.
//
// QoS (participant.cpp, TopicKind::kFrames): reliable, KEEP_LAST 2 per camera, volatile, on both
// sides. Reliable so that a lost fragment of a large sample is resent; KEEP_LAST so that Cyclone
// never makes the writer wait for a slow reader (the reader loses its oldest frames); the
// publish timeout bounds what waiting remains. Drops are counted on both sides: the publisher
// counts publish timeouts and failures, each channel counts sequence gaps and queue overflow.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd/transport/types.hpp"
#include "mvpd/transport/writer_identity.hpp"

namespace mvpd::transport {

// Estimates the offset between a remote clock and this host's (local minus remote) from pairs
// (send time on the remote clock, receive time here; FrameChannel gives each frame's publish_ns,
// stamped at the write, not its capture time, so the capture node's own processing is not
// taken for clock offset). Every pair over-estimates it by its one-way delay, which is
// positive, so the estimate is the minimum over a sliding window
// (between `window` and twice that long: two blocks, the older one dropped as a new one
// starts), which follows slow drift. Not thread-safe (one owner).
class ClockOffsetEstimator {
 public:
  explicit ClockOffsetEstimator(std::int64_t window_ns = 10'000'000'000) : window_ns_(window_ns) {}
  void add(std::int64_t send_ns, std::int64_t receive_ns);
  bool valid() const { return have_; }
  // Local minus remote, nanoseconds (includes the minimum one-way delay). 0 before add().
  std::int64_t offset_ns() const;
  void reset();

 private:
  std::int64_t window_ns_;
  bool have_ = false;
  std::int64_t block_start_ = 0;
  std::int64_t current_min_ = 0, previous_min_ = 0;
  bool have_previous_ = false;
};

struct FramePublisherCounters {
  std::uint64_t published = 0;
  std::uint64_t bytes = 0;     // data bytes of the published frames
  std::uint64_t timeouts = 0;  // publish() ran into publish_timeout_ms: the frame is lost
  std::uint64_t failures = 0;  // other refusals (out of resources, too large)
};

class FramePublisher {
 public:
  // A participant and one writer on options.frames_topic (QoS above) whose USER_DATA carries
  // `identity` (writer_identity.hpp); every sample carries it too. Blocking: participant
  // creation (tens of ms). Errors as PosePublisher::create().
  static Result<std::unique_ptr<FramePublisher>> create(const Options& options,
                                                        const WriterIdentity& identity);
  ~FramePublisher();
  FramePublisher(const FramePublisher&) = delete;
  FramePublisher& operator=(const FramePublisher&) = delete;

  // Publishes one frame (its writer fields are set from the identity; `borrowed` bytes are sent
  // without a copy). Thread-safe (serialised). Blocking: serialising and handing the fragments to
  // the socket, bounded waits as above. Errors: kInvalidInput for more than kMaxFrameBytes or no
  // rig/camera name (nothing sent, counted as a failure), kTimeout (counted), kResourceExhausted,
  // kInternal.
  Status publish(const CameraFrame& frame);
  // Test only: publish stamps are shifted by `shift_ns`, as a capture host whose monotonic clock
  // is that far ahead would stamp them (with the frames' host_ts_ns shifted alike by the caller).
  // Thread-safe.
  void set_test_clock_shift(std::int64_t shift_ns);

  int matched_subscribers() const;          // thread-safe
  FramePublisherCounters counters() const;  // thread-safe

  struct Impl;

 private:
  explicit FramePublisher(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct FrameChannelStats {
  std::uint64_t received = 0;        // frames delivered into the queue
  std::uint64_t overflow = 0;        // frames dropped because the consumer did not keep up
  std::uint64_t seq_gaps = 0;        // frames missing between two received sequence numbers
  std::uint64_t writers_gone = 0;    // times DDS reported the camera's writer gone
  std::int64_t last_receive_ns = 0;  // monotonic_ns() of the last frame; 0 = none yet
  bool writer_alive = false;         // a frame came and DDS has not reported the writer gone since
  WriterIdentity writer;             // of the last frame (host, pid, rig, start_unix_ns)
  bool clock_offset_valid = false;
  std::int64_t clock_offset_ns = 0;  // ClockOffsetEstimator over this camera's frames
};

// The receiving end of one remote camera: a bounded FIFO of `depth` frames, drop-oldest on
// overflow (counted). Written by the subscriber's thread, read by one consumer thread.
class FrameChannel {
 public:
  FrameChannel(std::string rig, std::string camera, std::size_t depth);
  FrameChannel(const FrameChannel&) = delete;
  FrameChannel& operator=(const FrameChannel&) = delete;

  // Moves the oldest frame into `out` (its old buffer is recycled: no allocation once warm) and
  // returns true; false after `timeout`, or at once when interrupt() was called since the last
  // pop. `receive_ns` (optional) gets the frame's monotonic_ns() at reception. One consumer.
  bool pop(CameraFrame& out, std::chrono::nanoseconds timeout, std::int64_t* receive_ns = nullptr);
  // Blocks until a frame is queued (true; it stays queued for pop()), `timeout` passes or
  // interrupt() is called (false; the interrupt is consumed as by pop()). One consumer.
  bool wait_for_frame(std::chrono::nanoseconds timeout);
  // Makes one blocked or next pop() or wait_for_frame() return false. Any thread.
  void interrupt();
  // Drops every queued frame (a camera that re-opens starts from fresh frames). Any thread.
  void clear();
  FrameChannelStats stats() const;  // any thread
  const std::string& rig() const { return rig_; }
  const std::string& camera() const { return camera_; }

  // Subscriber thread: takes `frame` (swapped with a recycled slot).
  void deliver(CameraFrame& frame, std::int64_t receive_ns);
  // Subscriber thread: DDS reports no alive writer for this camera.
  void writer_gone();

 private:
  struct Slot {
    CameraFrame frame;
    std::int64_t receive_ns = 0;
  };
  const std::string rig_, camera_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Slot> slots_;
  std::size_t head_ = 0, size_ = 0;
  bool interrupted_ = false;
  bool have_seq_ = false;
  std::uint64_t last_seq_ = 0;
  std::int64_t last_writer_start_ = 0;
  FrameChannelStats stats_;
  ClockOffsetEstimator offset_;
};

// One DDS reader of the frames topic and the thread that takes its samples, validates them and
// delivers each into the channel of its (rig, camera). Samples of cameras without a channel are
// ignored and counted (the first of each camera logged), never a crash; samples that fail
// validation are refused and counted.
class FrameSubscriber {
 public:
  // Blocking: participant creation. Errors as PoseReader::create().
  static Result<std::unique_ptr<FrameSubscriber>> create(const Options& options);
  ~FrameSubscriber();  // stop()
  FrameSubscriber(const FrameSubscriber&) = delete;
  FrameSubscriber& operator=(const FrameSubscriber&) = delete;

  // Registers a camera before start(); the channel lives as long as the subscriber. Errors:
  // kInvalidInput for a pair registered twice, kInternal after start().
  Result<FrameChannel*> add_camera(const std::string& rig, const std::string& camera,
                                   std::size_t depth = 2);
  // Starts the thread. Errors: kInternal when called twice.
  Status start();
  // Stops and joins the thread. Idempotent.
  void stop();

  std::uint64_t ignored() const;   // samples of cameras without a channel
  std::uint64_t rejected() const;  // samples from_wire() refused
  int matched_publishers() const;

  struct Impl;

 private:
  explicit FrameSubscriber(std::unique_ptr<Impl> impl);
  void run();
  std::unique_ptr<Impl> impl_;
};

}  // namespace mvpd::transport
