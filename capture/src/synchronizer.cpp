#include "mvpd/capture/synchronizer.hpp"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <limits>

namespace mvpd::capture {

namespace {
constexpr std::int64_t kJumpThresholdNs = 1'000'000'000;
}

SynchronizerOptions SynchronizerOptions::from(const SyncOptions& sync, int num_cameras) {
  SynchronizerOptions o;
  o.num_cameras = num_cameras;
  o.match = sync.match;
  o.use_device_timestamps = sync.use_device_timestamps;
  o.incomplete = sync.incomplete;
  o.tolerance_ns = static_cast<std::int64_t>(sync.tolerance_ms * 1e6);
  o.max_wait_ns = static_cast<std::int64_t>(sync.max_wait_ms * 1e6);
  return o;
}

Synchronizer::Synchronizer(const SynchronizerOptions& options, FrameSetRing& ring)
    : options_(options), ring_(ring) {
  const auto n = static_cast<std::size_t>(std::max(1, options_.num_cameras));
  queues_.resize(n);
  for (auto& q : queues_) q.entries.resize(std::max<std::size_t>(1, options_.queue_depth));
  timelines_.resize(n);
  last_arrival_.assign(n, 0);
  last_interval_.assign(n, 0);
  stats_.cameras.resize(n);
  // One completed set per concurrent push() at most waits in the outbox: reserving for one per
  // camera (plus slack for tick()) keeps the steady state allocation-free.
  outbox_.reserve(n + 2);
  spare_.reserve(n + 2);
  for (std::size_t i = 0; i < 2; ++i) {
    spare_.emplace_back();
    spare_.back().frames.resize(n);
  }
  emitting_.frames.resize(n);
}

FrameSet& Synchronizer::outbox_slot() {
  if (spare_.empty()) spare_.emplace_back();
  outbox_.push_back(std::move(spare_.back()));
  spare_.pop_back();
  FrameSet& set = outbox_.back();
  set.frames.resize(queues_.size());  // a no-op once the set has travelled once
  return set;
}

void Synchronizer::emit() {
  // One emitter at a time keeps the sets in order; a camera thread waiting here holds no lock
  // that stats() or the other cameras' matching need.
  std::lock_guard<std::mutex> order(emit_mutex_);
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (outbox_.empty()) return;
      std::swap(emitting_, outbox_.front());
      spare_.push_back(std::move(outbox_.front()));
      outbox_.erase(outbox_.begin());
    }
    const bool stored = ring_.push(emitting_);  // may block (kBlockProducer): no lock held
    if (!stored) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.sets_rejected;
    }
    space_.notify_all();
  }
}

std::int64_t Synchronizer::key_of(const Frame& frame, int camera) {
  Timeline& tl = timelines_[static_cast<std::size_t>(camera)];
  if (options_.match == SyncMatch::kTrigger) {
    // A rig-wide trigger index (synthetic scenes, remote cameras) is the same number for the same
    // instant on every camera and host: matched as it is. Otherwise the sequence number counted
    // from the camera's first frame (cameras triggered together from their start).
    if (frame.trigger_index >= 0) {
      tl.seq_keys = false;
      return frame.trigger_index;
    }
    if (!tl.started) {
      tl.started = true;
      tl.first_seq = frame.seq;
    } else if (frame.host_ts_ns > tl.last_push_host) {
      tl.intervals[tl.intervals_seen % kPeriodWindow] = frame.host_ts_ns - tl.last_push_host;
      ++tl.intervals_seen;
    }
    tl.seq_keys = true;
    tl.last_push_host = frame.host_ts_ns;
    return static_cast<std::int64_t>(frame.seq - tl.first_seq);
  }
  if (!options_.use_device_timestamps) return frame.host_ts_ns;
  if (tl.started) {
    const std::int64_t d_dev = frame.device_ts_ns - tl.last_device;
    const std::int64_t d_host = frame.host_ts_ns - tl.last_host;
    if (d_dev < 0 || d_dev > d_host + kJumpThresholdNs) {
      // Glue the new timeline onto the old one using the host time that passed (bounded so a
      // consumer stall does not move this camera away from the others).
      const std::int64_t step = std::clamp<std::int64_t>(d_host, 0, kJumpThresholdNs);
      tl.correction += step - d_dev;
      ++stats_.cameras[static_cast<std::size_t>(camera)].clock_jumps;
    }
  }
  tl.started = true;
  tl.last_device = frame.device_ts_ns;
  tl.last_host = frame.host_ts_ns;
  return frame.device_ts_ns + tl.correction;
}

void Synchronizer::push(Frame frame, std::int64_t now_ns) {
  {
    std::unique_lock<std::mutex> lock(mutex_);
    push_locked(lock, std::move(frame), now_ns);
  }
  emit();
}

void Synchronizer::push_locked(std::unique_lock<std::mutex>& lock, Frame frame,
                               std::int64_t now_ns) {
  const int cam = frame.camera;
  if (cam < 0 || cam >= static_cast<int>(queues_.size())) return;  // not ours: released
  auto& q = queues_[static_cast<std::size_t>(cam)];
  auto& cs = stats_.cameras[static_cast<std::size_t>(cam)];
  ++cs.pushed;
  if (ring_.policy() == RingPolicy::kBlockProducer) {
    // Lossless: a camera that runs ahead of the others (replay as fast as possible) waits for
    // them instead of losing frames. The wait is bounded so that expiry still runs when the
    // others have stalled; a closed ring ends it.
    while (q.size == q.entries.size() && !ring_.closed()) {
      space_.wait_for(lock, std::chrono::milliseconds(20));
      now_ns = std::max(now_ns, monotonic_ns());
      assemble(now_ns);
    }
  }
  if (q.size == q.entries.size()) {
    q.pop_front();
    ++cs.overflow;
  }
  const std::int64_t key = key_of(frame, cam);
  if (started_ns_ == 0) started_ns_ = now_ns;  // the callers' clock: the first frame's arrival
  if (last_arrival_[static_cast<std::size_t>(cam)] > 0)
    last_interval_[static_cast<std::size_t>(cam)] =
        now_ns - last_arrival_[static_cast<std::size_t>(cam)];
  last_arrival_[static_cast<std::size_t>(cam)] = now_ns;
  Entry& e = q.push_back();
  e.frame = std::move(frame);
  e.key = key;
  e.arrival = now_ns;
  assemble(now_ns);
}

void Synchronizer::tick(std::int64_t now_ns) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    assemble(now_ns);
  }
  emit();
}

bool Synchronizer::expire(std::int64_t now_ns) {
  // The oldest queued frame, if it waited too long for its partners, takes its group with it.
  std::size_t oldest = queues_.size();
  for (std::size_t c = 0; c < queues_.size(); ++c) {
    if (queues_[c].size == 0) continue;
    if (oldest == queues_.size() || queues_[c].front().key < queues_[oldest].front().key) {
      oldest = c;
    }
  }
  if (oldest == queues_.size()) return false;
  const Entry& o = queues_[oldest].front();
  if (now_ns - o.arrival <= options_.max_wait_ns) return false;
  const std::int64_t tol = options_.match == SyncMatch::kTrigger ? 0 : options_.tolerance_ns;
  const std::int64_t limit = o.key + tol;
  if (options_.incomplete == IncompletePolicy::kPartial) {
    take_set(limit);  // the views that came, rather than none
    return true;
  }
  for (std::size_t c = 0; c < queues_.size(); ++c) {
    auto& q = queues_[c];
    if (q.size > 0 && q.front().key <= limit) {
      q.pop_front();
      ++stats_.cameras[c].expired;
    }
  }
  ++stats_.incomplete_sets;
  space_.notify_all();
  return true;
}

std::int64_t Synchronizer::trigger_period_ns() const {
  if (options_.match != SyncMatch::kTrigger) return 0;
  std::int64_t period = 0;
  for (const Timeline& tl : timelines_) {
    if (!tl.seq_keys || tl.intervals_seen < kPeriodWindow) return 0;
    std::int64_t v[kPeriodWindow];
    std::copy(std::begin(tl.intervals), std::end(tl.intervals), v);
    // The median: a missed trigger's double interval is rare.
    std::nth_element(v, v + kPeriodWindow / 2, v + kPeriodWindow);
    period = period == 0 ? v[kPeriodWindow / 2] : std::min(period, v[kPeriodWindow / 2]);
  }
  return period;
}

bool Synchronizer::align_triggers(std::int64_t period) {
  // Host receive times after each camera's learnt offset; before any offset is known the first
  // set (cameras triggered together from their start) teaches it.
  std::int64_t newest = std::numeric_limits<std::int64_t>::min();
  for (std::size_t c = 0; c < queues_.size(); ++c) {
    if (!timelines_[c].offset_known) return false;
    newest = std::max(newest, queues_[c].front().frame.host_ts_ns - timelines_[c].host_offset);
  }
  bool changed = false;
  for (std::size_t c = 0; c < queues_.size(); ++c) {
    auto& q = queues_[c];
    if (q.front().frame.host_ts_ns - timelines_[c].host_offset < newest - period / 2) {
      q.pop_front();  // from a trigger another camera missed: its partners will never come
      ++stats_.cameras[c].unmatched;
      changed = true;
    }
  }
  if (changed) return true;
  std::int64_t kmax = std::numeric_limits<std::int64_t>::min();
  for (auto& q : queues_) kmax = std::max(kmax, q.front().key);
  for (std::size_t c = 0; c < queues_.size(); ++c) {
    auto& q = queues_[c];
    const std::int64_t delta = kmax - q.front().key;
    if (delta == 0) continue;
    // Same trigger, fewer frames so far: this camera missed (or merged) triggers. Its queued and
    // future keys move by the difference.
    for (std::size_t i = 0; i < q.size; ++i)
      q.entries[(q.head + i) % q.entries.size()].key += delta;
    timelines_[c].first_seq -= static_cast<std::uint64_t>(delta);
    ++stats_.cameras[c].trigger_resyncs;
  }
  return false;
}

bool Synchronizer::lost(std::size_t c, std::int64_t now_ns) const {
  if (options_.incomplete != IncompletePolicy::kPartial) return false;
  // Silent for max_wait beyond two frame intervals of the rig (the longest interval any camera
  // showed last): a 1 fps rig's cameras are silent for a second between frames, and not lost.
  std::int64_t interval = 0;
  for (std::int64_t i : last_interval_) interval = std::max(interval, i);
  const std::int64_t since = last_arrival_[c] > 0 ? last_arrival_[c] : started_ns_;
  return now_ns - since > options_.max_wait_ns + 2 * interval;
}

void Synchronizer::assemble(std::int64_t now_ns) {
  const std::int64_t tol = options_.match == SyncMatch::kTrigger ? 0 : options_.tolerance_ns;
  for (;;) {
    bool all = true, any = false, every = true;
    for (std::size_t c = 0; c < queues_.size(); ++c) {
      if (queues_[c].size > 0) {
        any = true;
      } else {
        every = false;
        if (!lost(c, now_ns)) all = false;  // still expected: wait for it
      }
    }
    if (!all || !any) {
      if (expire(now_ns)) continue;
      return;
    }
    // Trigger re-alignment compares every camera's head: only when no camera is lost.
    if (const std::int64_t period = every ? trigger_period_ns() : 0; period > 0) {
      if (align_triggers(period)) continue;
    }
    std::int64_t kmax = std::numeric_limits<std::int64_t>::min();
    for (auto& q : queues_)
      if (q.size > 0) kmax = std::max(kmax, q.front().key);
    bool dropped = false;
    for (std::size_t c = 0; c < queues_.size(); ++c) {
      auto& q = queues_[c];
      while (q.size > 0 && q.front().key < kmax - tol) {
        q.pop_front();
        ++stats_.cameras[c].unmatched;
        dropped = true;
      }
    }
    if (dropped) continue;  // some queue may be empty now, or hold a later head: re-evaluate
    // All heads lie in [kmax - tol, kmax] (lost cameras absent): a set, handed to the ring by
    // emit() once the lock is released.
    take_set(kmax);
  }
}

void Synchronizer::take_set(std::int64_t limit) {
  FrameSet& set = outbox_slot();
  std::int64_t tmin = std::numeric_limits<std::int64_t>::max();
  std::int64_t tmax = std::numeric_limits<std::int64_t>::min();
  std::size_t first = queues_.size();
  bool partial = false;
  for (std::size_t c = 0; c < queues_.size(); ++c) {
    auto& q = queues_[c];
    if (q.size == 0 || q.front().key > limit) {
      set.frames[c] = Frame{};  // absent
      ++stats_.cameras[c].absent;
      partial = true;
      continue;
    }
    Frame& f = q.front().frame;
    const std::int64_t ts =
        options_.use_device_timestamps ? f.device_ts_ns + timelines_[c].correction : f.host_ts_ns;
    tmin = std::min(tmin, ts);
    tmax = std::max(tmax, ts);
    set.frames[c] = std::move(f);
    q.pop_front();
    ++stats_.cameras[c].matched;
    if (first == queues_.size()) first = c;
  }
  if (options_.match == SyncMatch::kTrigger && !partial) {
    // Each camera's receive offset to camera 0 (a fixed transfer delay), learnt from the sets.
    const std::int64_t ref = set.frames[0].host_ts_ns;
    for (std::size_t c = 0; c < queues_.size(); ++c) {
      Timeline& tl = timelines_[c];
      const std::int64_t off = set.frames[c].host_ts_ns - ref;
      tl.host_offset = tl.offset_known ? tl.host_offset + (off - tl.host_offset) / 8 : off;
      tl.offset_known = true;
    }
  }
  set.index = stats_.sets_emitted;
  set.timestamp_ns = tmin;
  set.skew_ns = tmax - tmin;
  set.scene_index = first < queues_.size() ? set.frames[first].scene_index : -1;
  stats_.skew_last_ns = set.skew_ns;
  stats_.skew_max_ns = std::max(stats_.skew_max_ns, set.skew_ns);
  skew_sum_ += static_cast<double>(set.skew_ns);
  ++stats_.sets_emitted;
  if (partial) ++stats_.partial_sets;
  set.emitted_ns = monotonic_ns();
  space_.notify_all();
}

SyncStats Synchronizer::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  SyncStats s = stats_;
  s.skew_mean_ns = s.sets_emitted > 0 ? skew_sum_ / static_cast<double>(s.sets_emitted) : 0.0;
  for (std::size_t c = 0; c < queues_.size(); ++c) s.cameras[c].pending = queues_[c].size;
  return s;
}

}  // namespace mvpd::capture
