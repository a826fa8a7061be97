#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <thread>

#include "capture_util.hpp"
#include "mvpd/capture/synchronizer.hpp"

namespace {

using namespace mvpd::capture;
using capture_test::make_frame;
using mvpd::capture::RingPolicy;
using mvpd::capture::SyncMatch;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kPeriod = 33 * kMs;

struct Fixture {
  explicit Fixture(int cams, SyncMatch match = SyncMatch::kTimestamp, bool device = false,
                   std::size_t depth = 16, RingPolicy policy = RingPolicy::kKeepNewest,
                   IncompletePolicy incomplete = IncompletePolicy::kDrop)
      : pool(BufferPool::create(4096, 1)), ring(1024, cams, policy) {
    SynchronizerOptions o;
    o.incomplete = incomplete;
    o.num_cameras = cams;
    o.match = match;
    o.use_device_timestamps = device;
    o.tolerance_ns = 5 * kMs;
    o.max_wait_ns = 100 * kMs;
    o.queue_depth = depth;
    sync = std::make_unique<Synchronizer>(o, ring);
  }
  void push(int cam, std::uint64_t seq, std::int64_t ts, std::int64_t now) {
    sync->push(make_frame(*pool, cam, seq, ts), now);
  }
  void push_dev(int cam, std::uint64_t seq, std::int64_t dev, std::int64_t host) {
    Frame f = make_frame(*pool, cam, seq, dev);
    f.host_ts_ns = host;
    sync->push(std::move(f), host);
  }
  // Every frame pushed is matched, unmatched, expired, overflowed or pending: nothing vanishes.
  void expect_accounted() {
    auto s = sync->stats();
    for (const auto& c : s.cameras) {
      EXPECT_EQ(c.pushed, c.matched + c.unmatched + c.expired + c.overflow + c.pending);
      EXPECT_EQ(c.matched, s.sets_emitted);
    }
  }
  std::shared_ptr<BufferPool> pool;
  FrameSetRing ring;
  std::unique_ptr<Synchronizer> sync;
};

// incomplete: partial. Catches a lost camera that stops the stream (no set without it), one
// whose absent view is filled with another frame, a camera that is declared lost before
// max_wait_ms beyond two frame intervals of silence (sets without a view that was only late, or
// of a slow rig between its frames), and one whose return does not bring back complete sets.
TEST(Synchronizer, LostCameraSetsComeWithoutItUntilItReturns) {
  Fixture fx(3, SyncMatch::kTimestamp, false, 16, RingPolicy::kBlockProducer,
             IncompletePolicy::kPartial);
  FrameSet set;
  std::int64_t t = 1000 * kMs;
  for (int k = 0; k < 3; ++k, t += kPeriod)
    for (int c = 0; c < 3; ++c) fx.push(c, k, t, t);
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(fx.ring.pop(set, 0));
    for (const auto& f : set.frames) EXPECT_FALSE(f.empty());
  }
  // Camera 2 goes silent. Its partners wait for it max_wait (100 ms) beyond two frame intervals,
  // then go without it.
  const std::int64_t silent_from = t - kPeriod;
  int partial = 0;
  for (int k = 3; k < 23; ++k, t += kPeriod) {
    fx.push(0, k, t, t);
    fx.push(1, k, t, t);
    while (fx.ring.pop(set, 0)) {
      EXPECT_FALSE(set.frames[0].empty());
      EXPECT_FALSE(set.frames[1].empty());
      EXPECT_TRUE(set.frames[2].empty()) << "set " << set.index;
      // Its first missing frame was due a period after its last; that set waited max_wait.
      EXPECT_GT(t - silent_from, 100 * kMs + kPeriod) << "camera 2 declared lost too early";
      ++partial;
    }
  }
  EXPECT_GE(partial, 10);
  // It returns: complete sets again.
  for (int k = 23; k < 26; ++k, t += kPeriod)
    for (int c = 0; c < 3; ++c) fx.push(c, k, t, t);
  int complete = 0;
  while (fx.ring.pop(set, 0)) complete += set.frames[2].empty() ? 0 : 1;
  EXPECT_GE(complete, 2);
  const auto s = fx.sync->stats();
  EXPECT_EQ(s.partial_sets, static_cast<std::uint64_t>(s.cameras[2].absent));
  EXPECT_GE(s.partial_sets, 10u);
  for (const auto& c : s.cameras)
    EXPECT_EQ(c.pushed, c.matched + c.unmatched + c.expired + c.overflow + c.pending);
}

// incomplete: partial on a 1 fps rig. Catches cameras declared lost between their frames (each
// camera is silent for a second; a set then lacks views that were only not due yet).
TEST(Synchronizer, SlowRigIsNotLostBetweenFrames) {
  Fixture fx(2, SyncMatch::kTimestamp, false, 16, RingPolicy::kBlockProducer,
             IncompletePolicy::kPartial);
  FrameSet set;
  std::int64_t t = 1000 * kMs;
  for (int k = 0; k < 6; ++k, t += 1000 * kMs) {
    fx.push(0, k, t, t);
    fx.push(1, k, t + 1 * kMs, t + 40 * kMs);  // arrives 40 ms after its partner
  }
  int sets = 0;
  while (fx.ring.pop(set, 0)) {
    ++sets;
    EXPECT_FALSE(set.frames[0].empty());
    EXPECT_FALSE(set.frames[1].empty()) << "set " << set.index;
  }
  EXPECT_EQ(sets, 6);
  EXPECT_EQ(fx.sync->stats().partial_sets, 0u);
}

// incomplete: drop (the default). Catches partial sets emitted without the rig asking for them.
TEST(Synchronizer, DropPolicyNeverEmitsAPartialSet) {
  Fixture fx(2, SyncMatch::kTimestamp, false, 16, RingPolicy::kBlockProducer);
  std::int64_t t = 1000 * kMs;
  for (int k = 0; k < 10; ++k, t += kPeriod) fx.push(0, k, t, t);
  FrameSet set;
  EXPECT_FALSE(fx.ring.pop(set, 0));
  EXPECT_EQ(fx.sync->stats().partial_sets, 0u);
}

// Catches: sets not emitted when all cameras agree, wrong skew, wrong frame order in the set.
TEST(Synchronizer, MatchesWithinToleranceAndRecordsSkew) {
  Fixture fx(3, SyncMatch::kTimestamp, false, 16, RingPolicy::kBlockProducer);
  for (int k = 0; k < 10; ++k) {
    const std::int64_t t = 1000 * kMs + k * kPeriod;
    fx.push(2, k, t + 2 * kMs, t);
    fx.push(0, k, t, t);
    fx.push(1, k, t + 1 * kMs, t);
  }
  auto s = fx.sync->stats();
  EXPECT_EQ(s.sets_emitted, 10u);
  EXPECT_EQ(s.incomplete_sets, 0u);
  EXPECT_EQ(s.skew_max_ns, 2 * kMs);
  FrameSet out;
  ASSERT_TRUE(fx.ring.pop(out, 0));
  for (int c = 0; c < 3; ++c) EXPECT_EQ(out.frames[c].camera, c);
  EXPECT_EQ(out.skew_ns, 2 * kMs);
  EXPECT_EQ(out.timestamp_ns, 1000 * kMs);
  fx.expect_accounted();
}

// Catches: a faster camera's extra frames blocking matching or growing memory (rate mismatch).
TEST(Synchronizer, RateMismatchDropsTheFasterCamerasExtraFrames) {
  Fixture fx(2);
  // cam0 at 30 fps, cam1 at 60 fps: every second cam1 frame has no partner.
  std::int64_t now = 0;
  for (int k = 0; k < 60; ++k) {
    const std::int64_t t0 = k * 2 * 16 * kMs;
    fx.push(1, 2 * k, t0, now = t0);
    fx.push(0, k, t0 + 1 * kMs, now = t0 + kMs);
    fx.push(1, 2 * k + 1, t0 + 16 * kMs, now = t0 + 16 * kMs);
  }
  auto s = fx.sync->stats();
  EXPECT_EQ(s.sets_emitted, 60u);
  EXPECT_GE(s.cameras[1].unmatched, 59u);
  EXPECT_LE(s.cameras[1].pending, 2u);
  fx.expect_accounted();
}

// Catches: a stalled camera making the others queue without bound, or incomplete sets not
// counted; and recovery once it comes back.
TEST(Synchronizer, StalledCameraExpiresPartialSetsAndRecovers) {
  Fixture fx(3, SyncMatch::kTimestamp, false, 8);
  std::int64_t t = 0;
  for (int k = 0; k < 100; ++k) {  // cam2 stalls for frames 10..89
    t = k * kPeriod;
    fx.push(0, k, t, t);
    fx.push(1, k, t, t);
    if (k < 10 || k >= 90) fx.push(2, k, t, t);
  }
  auto s = fx.sync->stats();
  EXPECT_EQ(s.sets_emitted, 20u);
  // Each stalled instant either expired (one incomplete set) or overflowed the bounded queue.
  EXPECT_GE(s.incomplete_sets + s.cameras[0].overflow, 70u);
  for (const auto& c : s.cameras) EXPECT_LE(c.pending, 8u);
  fx.expect_accounted();
}

// Catches: a camera that starts late preventing sets forever, or the early frames piling up.
TEST(Synchronizer, LateStartingCamera) {
  Fixture fx(2);
  for (int k = 0; k < 50; ++k) {
    const std::int64_t t = k * kPeriod;
    fx.push(0, k, t, t);
    if (k >= 30) fx.push(1, k - 30, t + kMs, t + kMs);
  }
  auto s = fx.sync->stats();
  EXPECT_EQ(s.sets_emitted, 20u);
  EXPECT_EQ(s.cameras[0].expired, 30u - s.cameras[0].overflow - s.cameras[0].unmatched);
  fx.expect_accounted();
}

// Catches: a device clock that jumps (camera reboot) stopping all matching for that camera.
TEST(Synchronizer, DeviceClockJumpIsRebased) {
  Fixture fx(2, SyncMatch::kTimestamp, true);
  for (int k = 0; k < 40; ++k) {
    const std::int64_t host = 5000 * kMs + k * kPeriod;
    const std::int64_t dev = k * kPeriod;
    // cam1's clock jumps forward by an hour at k = 20.
    const std::int64_t dev1 = k < 20 ? dev + kMs : dev + kMs + 3600LL * 1000 * kMs;
    fx.push_dev(0, k, dev, host);
    fx.push_dev(1, k, dev1, host + kMs);
  }
  auto s = fx.sync->stats();
  EXPECT_EQ(s.cameras[1].clock_jumps, 1u);
  EXPECT_GE(s.sets_emitted, 38u);
  // And backwards.
  Fixture back(2, SyncMatch::kTimestamp, true);
  for (int k = 0; k < 40; ++k) {
    const std::int64_t host = 5000 * kMs + k * kPeriod;
    const std::int64_t dev = 1'000'000 * kMs + k * kPeriod;
    const std::int64_t dev1 = k < 20 ? dev : k * kPeriod;  // reset to near zero
    back.push_dev(0, k, dev, host);
    back.push_dev(1, k, dev1, host);
  }
  EXPECT_EQ(back.sync->stats().cameras[1].clock_jumps, 1u);
  EXPECT_GE(back.sync->stats().sets_emitted, 38u);
  fx.expect_accounted();
  back.expect_accounted();
}

// Catches: trigger mode matching by time instead of by trigger index.
TEST(Synchronizer, TriggerIndexMatching) {
  Fixture fx(2, SyncMatch::kTrigger);
  // Different first sequence numbers, timestamps 20 ms apart (beyond tolerance): still one set
  // per trigger. cam1 misses trigger 5.
  for (int k = 0; k < 10; ++k) {
    const std::int64_t t = k * kPeriod;
    fx.push(0, 100 + k, t, t);
    if (k != 5) fx.push(1, 7 + k, t + 20 * kMs, t);
  }
  auto s = fx.sync->stats();
  EXPECT_EQ(s.sets_emitted, 9u);
  fx.expect_accounted();
}

// Catches: a camera that misses a trigger without a gap in its sequence numbers (the GigE fake
// camera makes one frame of two triggers that land in one 40 ms slot; a real camera still
// exposing ignores one) staying one key behind for good, so that every later set pairs frames of
// two different triggers or none forms at all. cam1 receives 20 ms after cam0 (a fixed transfer
// delay, not a misalignment) and misses triggers 12 and 25.
TEST(Synchronizer, MissedTriggerWithoutSequenceGapIsResynchronised) {
  Fixture fx(2, SyncMatch::kTrigger, false, 16, RingPolicy::kBlockProducer);
  std::uint64_t seq1 = 40;
  for (int k = 0; k < 40; ++k) {
    const std::int64_t t = 1000 * kMs + k * kPeriod;
    fx.push(0, 100 + k, t, t);
    if (k != 12 && k != 25) fx.push(1, seq1++, t + 20 * kMs, t + 20 * kMs);
  }
  auto s = fx.sync->stats();
  EXPECT_EQ(s.sets_emitted, 38u);
  EXPECT_EQ(s.cameras[1].trigger_resyncs, 2u);
  EXPECT_EQ(s.cameras[0].unmatched, 2u);  // cam0's frames of triggers 12 and 25
  fx.expect_accounted();
  // Every set holds one trigger: cam1's frame 20 ms after cam0's, never a period off.
  FrameSet out;
  int sets = 0;
  while (fx.ring.pop(out, 0)) {
    EXPECT_EQ(out.frames[1].host_ts_ns - out.frames[0].host_ts_ns, 20 * kMs) << "set " << sets;
    ++sets;
  }
  EXPECT_EQ(sets, 38);
}

// Catches: the queue growing beyond its depth when nothing can ever match.
TEST(Synchronizer, QueueDepthBoundsMemory) {
  Fixture fx(2, SyncMatch::kTimestamp, false, 4);
  for (int k = 0; k < 1000; ++k) fx.push(0, k, k * kPeriod, 0);  // now fixed: nothing expires
  auto s = fx.sync->stats();
  EXPECT_EQ(s.cameras[0].pending, 4u);
  EXPECT_EQ(s.cameras[0].overflow, 996u);
  EXPECT_EQ(fx.pool->available(), 4096u - 4u);
  fx.expect_accounted();
}

// Catches: a lossless (replay/recording) rig losing frames of a camera that runs ahead: it must
// wait for the others instead of overflowing its queue.
TEST(Synchronizer, LosslessAppliesBackPressureInsteadOfOverflow) {
  Fixture fx(2, SyncMatch::kTimestamp, false, 4, RingPolicy::kBlockProducer);
  const std::int64_t base = mvpd::monotonic_ns();
  std::thread ahead([&] {
    for (int k = 0; k < 20; ++k) fx.push(0, k, base + k * kPeriod, mvpd::monotonic_ns());
  });
  for (int k = 0; k < 20; ++k) fx.push(1, k, base + k * kPeriod, mvpd::monotonic_ns());
  ahead.join();
  auto s = fx.sync->stats();
  EXPECT_EQ(s.sets_emitted, 20u);
  EXPECT_EQ(s.cameras[0].overflow, 0u);
  fx.expect_accounted();
}

// Catches races between camera threads pushing concurrently (TSan).
TEST(Synchronizer, ConcurrentPushFromCameraThreads) {
  Fixture fx(4);
  std::vector<std::thread> threads;
  for (int c = 0; c < 4; ++c) {
    threads.emplace_back([&fx, c] {
      for (int k = 0; k < 300; ++k) fx.push(c, k, k * kPeriod, k * kPeriod);
    });
  }
  for (auto& t : threads) t.join();
  fx.expect_accounted();
  EXPECT_GT(fx.sync->stats().sets_emitted, 0u);
}

// Catches the synchronizer pushing into the ring while holding its own lock: with a lossless
// ring that is full, a camera thread blocks in the push, and stats() (the daemon's health
// line) must still answer instead of waiting behind the consumer.
TEST(Synchronizer, StatsAnswerWhileAProducerIsBlockedOnAFullLosslessRing) {
  auto pool = BufferPool::create(64, 1);
  FrameSetRing ring(1, 1, RingPolicy::kBlockProducer);
  SynchronizerOptions o;
  o.num_cameras = 1;
  Synchronizer sync(o, ring);
  std::thread camera([&] {
    for (int k = 0; k < 2; ++k) sync.push(make_frame(*pool, 0, k, k * kPeriod), k * kPeriod);
  });
  // The first set fills the ring; the second is emitted and its push blocks.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (ring.stats().size < 1 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // into the second, blocked push
  auto stats = std::async(std::launch::async, [&] { return sync.stats(); });
  const bool answered = stats.wait_for(std::chrono::seconds(2)) == std::future_status::ready;
  EXPECT_TRUE(answered) << "stats() waited for the ring's consumer";
  FrameSet out;
  ASSERT_TRUE(ring.pop(out, 5000));  // unblocks the producer (and a blocked stats())
  ASSERT_TRUE(ring.pop(out, 5000));
  camera.join();
  const SyncStats s = stats.get();
  EXPECT_EQ(s.sets_emitted, 2u) << "stats() answered before the second set was emitted";
  EXPECT_EQ(ring.stats().pushed, 2u);
}

}  // namespace
