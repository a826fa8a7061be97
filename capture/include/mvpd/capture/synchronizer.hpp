// Groups the frames of all cameras into frame sets (one frame per camera) and pushes them into a
// FrameSetRing. Sets are pushed OUTSIDE the synchronizer's lock (completed sets wait in a small
// outbox, and one camera thread at a time hands them to the ring in order), so a kBlockProducer
// ring that is full blocks the camera threads but never stats() or tick().
//
// Matching: in kTimestamp mode frames match when their timestamps (host receive time, or the
// device clock with use_device_timestamps) lie within tolerance_ms of each other; in kTrigger
// mode when their trigger index is equal: Frame::trigger_index where the source has a rig-wide
// one (synthetic scenes, remote cameras whose capture node sent one), else the sequence number
// counted from each camera's first frame. Remote cameras (`source: dds`) arrive with their
// timestamps already moved onto this host's clock by the estimated offset of their capture
// node (service/src/frame_link.hpp), so timestamp matching works across hosts as it does locally.
// Memory is bounded: each camera has a fixed queue of `queue_depth` frames.
//
// Where every frame goes (the tests check the sum exactly):
//   matched    part of an emitted set
//   unmatched  older than the other cameras' oldest frames by more than the tolerance: its
//              partners will never come (a faster camera, a dropped frame elsewhere)
//   expired    waited max_wait_ms for the missing views; the group it belonged to is counted
//              once in incomplete_sets (incomplete: drop; with incomplete: partial the group is
//              emitted without the missing views instead, its frames matched)
//   overflow   the camera's queue was full (all others stalled for longer than the queue);
//              with a kBlockProducer ring the camera thread waits for room instead (bounded
//              waits, expiry keeps running), so overflow happens only with kKeepNewest
//   pending    still queued
// Clock jumps (device timestamps): a frame whose device time goes backwards, or forwards by more
// than 1 s beyond the host time elapsed, re-bases that camera's timeline so that it continues
// from its previous frame; counted in clock_jumps.
// Missed triggers (kTrigger by sequence number): a camera that misses a trigger, or makes one
// frame of two triggers that came too close, has its sequence numbers one behind the others for
// good. Once every camera has delivered 8 frames, the synchronizer checks each set against the
// host receive times: each camera's offset to camera 0 is learnt from the matched sets (a fixed
// transfer delay is fine), and heads more than half a trigger period (the median interval of
// each camera's last frames) older than the newest, after that offset, are dropped as unmatched;
// heads aligned in time whose keys differ have their camera's keys moved onto the others'
// (counted in trigger_resyncs).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "mvpd/capture/frame.hpp"
#include "mvpd/capture/options/options.hpp"
#include "mvpd/capture/ring.hpp"

namespace mvpd::capture {

struct SyncCameraStats {
  std::uint64_t pushed = 0, matched = 0, unmatched = 0, expired = 0, overflow = 0, pending = 0;
  std::uint64_t absent = 0;  // incomplete: partial: sets emitted without this camera's view
  std::uint64_t clock_jumps = 0;
  std::uint64_t trigger_resyncs = 0;  // kTrigger: this camera's keys moved after a missed trigger
};

struct SyncStats {
  std::uint64_t sets_emitted = 0;
  std::uint64_t incomplete_sets = 0;
  std::uint64_t partial_sets = 0;   // incomplete: partial: emitted with at least one view absent
  std::uint64_t sets_rejected = 0;  // ring closed
  std::int64_t skew_last_ns = 0;
  std::int64_t skew_max_ns = 0;
  double skew_mean_ns = 0;
  std::vector<SyncCameraStats> cameras;
};

// The synchronizer's working settings: the rig's SyncOptions in nanoseconds plus what the
// pipeline decides (camera count, queue depth).
struct SynchronizerOptions {
  int num_cameras = 1;
  SyncMatch match = SyncMatch::kTimestamp;
  bool use_device_timestamps = false;
  IncompletePolicy incomplete = IncompletePolicy::kDrop;
  std::int64_t tolerance_ns = 5'000'000;
  std::int64_t max_wait_ns = 100'000'000;
  std::size_t queue_depth = 16;  // per camera
  static SynchronizerOptions from(const SyncOptions& sync, int num_cameras);
};

class Synchronizer {
 public:
  Synchronizer(const SynchronizerOptions& options, FrameSetRing& ring);

  // Called by camera threads (thread-safe). Takes the frame, emits every set that became
  // complete (pushing into the ring after releasing the lock), expires stale groups. Blocks
  // while a kBlockProducer ring is full (back-pressure on the camera threads). `now_ns` is the
  // arrival time used for expiry (CLOCK_MONOTONIC).
  void push(Frame frame, std::int64_t now_ns);
  // Expires stale partial groups without a new frame (a camera thread whose wait timed out).
  // May block like push() when it completes a set.
  void tick(std::int64_t now_ns);

  // Any thread; never waits for the ring or its consumer.
  SyncStats stats() const;

 private:
  struct Entry {
    Frame frame;
    std::int64_t key = 0;      // matching key: aligned timestamp or trigger index
    std::int64_t arrival = 0;  // now_ns at push, for expiry
  };
  struct Queue {
    std::vector<Entry> entries;  // fixed capacity ring
    std::size_t head = 0, size = 0;
    Entry& front() { return entries[head]; }
    void pop_front() {
      entries[head].frame = Frame{};
      head = (head + 1) % entries.size();
      --size;
    }
    Entry& push_back() {
      Entry& e = entries[(head + size) % entries.size()];
      ++size;
      return e;
    }
  };
  // kTrigger by sequence number: host intervals per camera whose median is the trigger period;
  // the resync starts once every camera has delivered this many.
  static constexpr int kPeriodWindow = 8;
  struct Timeline {
    bool started = false;
    std::uint64_t first_seq = 0;
    std::int64_t last_device = 0, last_host = 0, correction = 0;
    // kTrigger by sequence number: the last host intervals (median = the trigger period) and the
    // host receive offset to camera 0 learnt from matched sets.
    bool seq_keys = false;
    std::int64_t intervals[kPeriodWindow] = {};
    int intervals_seen = 0;
    std::int64_t last_push_host = 0;
    bool offset_known = false;
    std::int64_t host_offset = 0;
  };
  // kTrigger by sequence number with enough history: the trigger period (0 when not known yet).
  std::int64_t trigger_period_ns() const;
  // kTrigger by sequence number: drops heads from an earlier trigger and re-keys cameras whose
  // aligned heads carry other keys. True when it changed a queue (assemble() re-evaluates).
  bool align_triggers(std::int64_t period);

  void push_locked(std::unique_lock<std::mutex>& lock, Frame frame, std::int64_t now_ns);
  std::int64_t key_of(const Frame& frame, int camera);
  void assemble(std::int64_t now_ns);  // under mutex_
  bool expire(std::int64_t now_ns);    // under mutex_
  // kPartial, under mutex_: camera c has delivered nothing for max_wait_ns plus two frame
  // intervals of the rig (or never, for that long since the first frame of any camera): sets are
  // made without it.
  bool lost(std::size_t c, std::int64_t now_ns) const;
  // Under mutex_: the heads with key <= limit (of the non-empty queues) become one set in the
  // outbox; the cameras without such a head are absent from it.
  void take_set(std::int64_t limit);
  FrameSet& outbox_slot();  // under mutex_: an empty set appended to the outbox
  // Without mutex_: hands the outbox to the ring, in order, until it is empty. Serialised by
  // emit_mutex_, which is never taken while mutex_ is held.
  void emit();

  const SynchronizerOptions options_;
  FrameSetRing& ring_;
  mutable std::mutex mutex_;
  std::condition_variable space_;  // kBlockProducer: a queue has room again
  std::vector<Queue> queues_;
  std::vector<Timeline> timelines_;
  std::vector<std::int64_t> last_arrival_;   // per camera, now_ns of its last push (0: none yet)
  std::vector<std::int64_t> last_interval_;  // per camera, between its last two pushes
  std::int64_t started_ns_ = 0;              // now_ns of the first frame pushed (0: none yet)
  // Completed sets waiting for the ring (FIFO). Sets are recycled through spare_, so the steady
  // state allocates nothing; the outbox holds at most one set per camera thread in push().
  std::vector<FrameSet> outbox_;
  std::vector<FrameSet> spare_;
  std::mutex emit_mutex_;
  FrameSet emitting_;  // the set being pushed (emit_mutex_)
  SyncStats stats_;
  double skew_sum_ = 0;
};

}  // namespace mvpd::capture
