#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "capture_util.hpp"
#include "mvpd/capture/pipeline.hpp"

namespace {

using namespace mvpd::capture;

// The stress case: 8 synthetic cameras at 30 fps into a consumer that takes 100 ms
// per set (3x too slow), latest policy.
// Catches: drops not counted exactly (every set the synchronizer emitted is popped, overwritten
// or still in the ring), frame buffers leaking (each camera's fixed pool must get back every
// buffer that is not held by a set still in the ring or a frame still queued), the newest set
// getting stale.
TEST(Stress, EightCamerasIntoSlowConsumer) {
  auto rig = capture_test::synthetic_rig(8, 64, 48, 30, 3);
  rig.sync.ring_size = 4;
  rig.sync.ring_policy = mvpd::capture::RingPolicy::kKeepNewest;
  auto p = CapturePipeline::create(rig);
  ASSERT_TRUE(p.ok()) << p.error().message;
  CapturePipeline& pipe = **p;
  ASSERT_TRUE(pipe.start().ok());
  // The pools, kept alive past the sources' close() so that they can be audited after stop().
  std::vector<std::shared_ptr<const BufferPool>> pools;
  for (int c = 0; c < pipe.num_cameras(); ++c) pools.push_back(pipe.source(c).buffer_pool());
  FrameSet set;
  int consumed = 0;
  std::int64_t worst_age_ns = 0;
  std::vector<std::size_t> in_flight;  // frames out of all pools, sampled per set
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(4);
  while (std::chrono::steady_clock::now() < end) {
    if (!pipe.pop(set, 1000)) continue;
    ++consumed;
    // Age of the newest set when the consumer gets it.
    if (consumed > 3)
      worst_age_ns = std::max(worst_age_ns, mvpd::monotonic_ns() - set.timestamp_ns);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the slow consumer
  }
  pipe.stop();
  const auto ring = pipe.ring().stats();
  const auto sync = pipe.synchronizer().stats();
  EXPECT_GT(consumed, 20);
  EXPECT_EQ(ring.popped, static_cast<std::uint64_t>(consumed));
  EXPECT_EQ(ring.pushed, sync.sets_emitted);
  EXPECT_EQ(ring.pushed, ring.popped + ring.overwritten + ring.size) << "a set vanished uncounted";
  EXPECT_GT(ring.overwritten, ring.popped) << "the consumer was not slower than the cameras?";
  for (const auto& c : sync.cameras) {
    EXPECT_EQ(c.pushed, c.matched + c.unmatched + c.expired + c.overflow + c.pending);
  }
  // Latency of the newest set stays bounded: one consumer period plus one frame interval, with
  // slack for a loaded machine and sanitizers.
  EXPECT_LT(worst_age_ns, 400'000'000) << "newest set was " << worst_age_ns / 1e6 << " ms old";
  // Memory stays flat: the frame pools are fixed, and once the consumer's set is released every
  // buffer is back except those of the set still in the ring and the frames still queued in the
  // synchronizer. A buffer held anywhere else (a leaked frame) shows here.
  set.clear();
  for (int c = 0; c < pipe.num_cameras(); ++c) {
    ASSERT_NE(pools[c], nullptr);
    const std::size_t held = ring.size + sync.cameras[c].pending;
    EXPECT_EQ(pools[c]->available(), pools[c]->count() - held) << "camera " << c;
  }
}

}  // namespace
