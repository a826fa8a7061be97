// The caching CPU allocator (cpu_arena.hpp) that keeps frame-sized activations mapped.
#include "mvpd/inference/core/cpu_arena.hpp"

#include <ATen/ATen.h>
#include <c10/core/Allocator.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

namespace mvpd::inference {
namespace {

// Catches an arena that maps new memory for every frame: the second tensor of a size must come
// from the cache (a hit, no miss), and its memory must be usable and aligned.
TEST(CpuArena, ReusesFreedBlocksOfTheSameSize) {
  install_cpu_arena();
  const CpuArenaStats before = cpu_arena_stats();
  ASSERT_TRUE(before.installed);
  const int64_t n = 3 * 1000 * 1000;  // 12 MB of floats: above the arena's 1 MiB floor
  {
    auto a = at::empty({n}, at::kFloat);
    a.fill_(1.5f);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a.data_ptr()) % 64, 0u);
  }
  const CpuArenaStats mid = cpu_arena_stats();
  EXPECT_GE(mid.cached_bytes, std::size_t(n) * 4);
  {
    auto b = at::empty({n}, at::kFloat);
    b.fill_(2.0f);
    EXPECT_FLOAT_EQ(b.sum().item<float>(), 2.0f * n);
  }
  const CpuArenaStats after = cpu_arena_stats();
  EXPECT_EQ(after.misses - mid.misses, 0u) << "the same size mapped new memory again";
  EXPECT_GE(after.hits - mid.hits, 1u);
  EXPECT_EQ(after.live_bytes, before.live_bytes) << "a block was not given back";
}

// Catches small blocks and LibTorch's raw allocations (oneDNN scratch, caffe2 paths use
// raw_allocate/raw_deallocate, which need raw_deleter()) going wrong: they must round-trip.
TEST(CpuArena, SmallAndRawAllocationsRoundTrip) {
  install_cpu_arena();
  auto* alloc = c10::GetAllocator(c10::DeviceType::CPU);
  ASSERT_NE(alloc->raw_deleter(), nullptr);
  for (std::size_t bytes : {std::size_t(16), std::size_t(4096), std::size_t(5) << 20}) {
    void* p = alloc->raw_allocate(bytes);
    ASSERT_NE(p, nullptr);
    std::memset(p, 0xab, bytes);
    alloc->raw_deallocate(p);
  }
  auto small = at::ones({100}, at::kFloat);
  EXPECT_FLOAT_EQ(small.sum().item<float>(), 100.0f);
}

}  // namespace
}  // namespace mvpd::inference
