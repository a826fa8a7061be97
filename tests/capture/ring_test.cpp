#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "capture_util.hpp"
#include "mvpd/capture/ring.hpp"

namespace {

using namespace mvpd::capture;
using mvpd::capture::RingPolicy;

FrameSet make_set(BufferPool& pool, int cams, std::uint64_t index) {
  FrameSet s;
  for (int c = 0; c < cams; ++c) s.frames.push_back(capture_test::make_frame(pool, c, index, 0));
  s.index = index;
  return s;
}

// Catches: the latest policy blocking or losing the newest set, the overwrite counter off by
// one, and ring_size pinning frame buffers under it (it is a one-slot mailbox whatever the
// size asked for).
TEST(Ring, LatestOverwritesOldestAndPopReturnsNewest) {
  auto pool = BufferPool::create(64, 1);
  FrameSetRing ring(3, 2, RingPolicy::kKeepNewest);
  EXPECT_EQ(ring.stats().capacity, 1u);
  for (std::uint64_t i = 0; i < 5; ++i) {
    FrameSet s = make_set(*pool, 2, i);
    ASSERT_TRUE(ring.push(s));
  }
  auto st = ring.stats();
  EXPECT_EQ(st.pushed, 5u);
  EXPECT_EQ(st.overwritten, 4u);  // sets 0 to 3 replaced by their successors
  EXPECT_EQ(st.size, 1u);
  // Only the waiting set holds buffers: overwritten sets gave theirs back.
  EXPECT_EQ(pool->available(), 62u);
  FrameSet out;
  ASSERT_TRUE(ring.pop(out, 0));
  EXPECT_EQ(out.index, 4u);  // the newest
  ASSERT_EQ(out.frames.size(), 2u);
  EXPECT_FALSE(out.frames[0].empty());
  st = ring.stats();
  EXPECT_EQ(st.overwritten, 4u);
  EXPECT_EQ(st.pushed, st.popped + st.overwritten + st.size);
  // Only the 2 frames in `out` are out of the pool.
  EXPECT_EQ(pool->available(), 62u);
}

// Catches: lossless push not blocking (or losing sets) when full; close() not waking producers.
TEST(Ring, LosslessBlocksProducerUntilConsumed) {
  auto pool = BufferPool::create(64, 1);
  FrameSetRing ring(2, 1, RingPolicy::kBlockProducer);
  std::atomic<int> pushed{0};
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < 6; ++i) {
      FrameSet s = make_set(*pool, 1, i);
      if (!ring.push(s)) break;
      ++pushed;
    }
  });
  // The producer fills the ring and blocks on the third set; the consumer takes all in order.
  FrameSet out;
  for (std::uint64_t i = 0; i < 6; ++i) {
    ASSERT_TRUE(ring.pop(out, 5000));
    EXPECT_EQ(out.index, i);
  }
  producer.join();
  EXPECT_EQ(pushed.load(), 6);
  EXPECT_EQ(ring.stats().overwritten, 0u);
  // close() releases a blocked producer with false.
  for (std::uint64_t i = 0; i < 2; ++i) {
    FrameSet s = make_set(*pool, 1, i);
    ASSERT_TRUE(ring.push(s));
  }
  std::thread blocked([&] {
    FrameSet s = make_set(*pool, 1, 99);
    EXPECT_FALSE(ring.push(s));
  });
  ring.close();
  blocked.join();
  EXPECT_EQ(ring.stats().rejected, 1u);
  // Closed rings drain what they hold, then report false.
  EXPECT_TRUE(ring.pop(out, 0));
  EXPECT_TRUE(ring.pop(out, 0));
  EXPECT_FALSE(ring.pop(out, 0));
}

// Catches: pop ignoring its timeout.
TEST(Ring, PopTimesOut) {
  FrameSetRing ring(2, 1, RingPolicy::kKeepNewest);
  FrameSet out;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(ring.pop(out, 30));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(25));
}

// Catches data races (run under TSan) and lost/duplicated sets with concurrent producers and a
// consumer: every set pushed is popped or counted as dropped, exactly.
TEST(Ring, ConcurrentProducersAndConsumerAccountExactly) {
  for (RingPolicy policy : {RingPolicy::kKeepNewest, RingPolicy::kBlockProducer}) {
    auto pool = BufferPool::create(256, 16);
    FrameSetRing ring(4, 2, policy);
    std::atomic<std::uint64_t> produced{0};
    std::vector<std::thread> producers;
    for (int p = 0; p < 3; ++p) {
      producers.emplace_back([&] {
        for (int i = 0; i < 2000; ++i) {
          FrameSet s = make_set(*pool, 2, static_cast<std::uint64_t>(i));
          if (ring.push(s)) ++produced;
        }
      });
    }
    std::uint64_t consumed = 0;
    std::thread consumer([&] {
      FrameSet out;
      while (ring.pop(out, 1000)) {
        ++consumed;
        EXPECT_EQ(out.frames.size(), 2u);
      }
    });
    for (auto& t : producers) t.join();
    ring.close();
    consumer.join();
    auto st = ring.stats();
    EXPECT_EQ(produced.load(), 6000u);
    EXPECT_EQ(st.pushed, 6000u);
    EXPECT_EQ(st.popped, consumed);
    EXPECT_EQ(st.pushed, st.popped + st.overwritten + st.size);
    if (policy == RingPolicy::kBlockProducer) EXPECT_EQ(st.overwritten, 0u);
    EXPECT_EQ(pool->available(), 256u) << "a frame buffer leaked";
  }
}

}  // namespace
