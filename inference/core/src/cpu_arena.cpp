#include "mvpd/inference/core/cpu_arena.hpp"

#include <c10/core/Allocator.h>
#include <torch/version.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <new>
#include <vector>

namespace mvpd::inference {
namespace {

// 64-byte alignment as LibTorch's own CPU allocator (AVX-512 loads); the header before a large
// block records its size so the deleter needs no lookup table.
constexpr std::size_t kAlign = 64;
constexpr std::size_t kGranule = std::size_t(64) << 10;  // large sizes round up to 64 KiB

void* aligned_alloc_or_throw(std::size_t bytes) {
  void* p = nullptr;
  if (posix_memalign(&p, kAlign, bytes == 0 ? kAlign : bytes) != 0) throw std::bad_alloc();
  return p;
}

class Arena {
 public:
  void* take(std::size_t bytes) {
    const std::size_t rounded = (bytes + kGranule - 1) / kGranule * kGranule;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      // The smallest cached block that fits, unless it wastes more than a quarter.
      auto it = free_.lower_bound(rounded);
      if (it != free_.end() && it->first <= rounded + rounded / 4) {
        char* base = static_cast<char*>(it->second);
        cached_ -= it->first;
        live_ += it->first;
        free_.erase(it);
        ++hits_;
        return base + kAlign;
      }
      ++misses_;
      live_ += rounded;
    }
    char* base = static_cast<char*>(aligned_alloc_or_throw(rounded + kAlign));
    std::memcpy(base, &rounded, sizeof rounded);
    return base + kAlign;
  }

  void give_back(void* user) {
    char* base = static_cast<char*>(user) - kAlign;
    std::size_t size = 0;
    std::memcpy(&size, base, sizeof size);
    std::vector<void*> to_free;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      live_ -= size;
      if (size > kArenaMaxCachedBytes) {
        to_free.push_back(base);
      } else {
        // Over the bound: drop the largest cached blocks first (they are the rarest sizes).
        while (cached_ + size > kArenaMaxCachedBytes && !free_.empty()) {
          auto last = std::prev(free_.end());
          cached_ -= last->first;
          to_free.push_back(last->second);
          free_.erase(last);
        }
        free_.emplace(size, base);
        cached_ += size;
      }
    }
    for (void* p : to_free) std::free(p);
  }

  // Small blocks are most of LibTorch's allocations: counted without the lock.
  void count_small() { small_.fetch_add(1, std::memory_order_relaxed); }

  CpuArenaStats stats() {
    std::lock_guard<std::mutex> lock(mutex_);
    CpuArenaStats s;
    s.installed = true;
    s.hits = hits_;
    s.misses = misses_;
    s.small = small_.load(std::memory_order_relaxed);
    s.cached_bytes = cached_;
    s.live_bytes = live_;
    return s;
  }

 private:
  std::mutex mutex_;
  std::multimap<std::size_t, void*> free_;  // block size (without header) -> header address
  std::size_t cached_ = 0, live_ = 0;
  std::uint64_t hits_ = 0, misses_ = 0;
  std::atomic<std::uint64_t> small_{0};
};

Arena& arena() {
  static Arena* a = new Arena();  // never destroyed: tensors may outlive static destructors
  return *a;
}

// One deleter for every block (LibTorch's raw_allocate/raw_deallocate need raw_deleter()): the
// header says whether the block is small (system allocator) or the arena's.
void release(void* user) {
  char* base = static_cast<char*>(user) - kAlign;
  std::size_t size = 0;
  std::memcpy(&size, base, sizeof size);
  if (size < kArenaMinBlock) {
    std::free(base);
  } else {
    arena().give_back(user);
  }
}

class ArenaAllocator final : public c10::Allocator {
 public:
#if TORCH_VERSION_MAJOR > 2 || (TORCH_VERSION_MAJOR == 2 && TORCH_VERSION_MINOR >= 3)
  c10::DataPtr allocate(size_t n) override {
    return make(n);
  }
  void copy_data(void* dest, const void* src, std::size_t count) const override {
    std::memcpy(dest, src, count);
  }
#else
  c10::DataPtr allocate(size_t n) const override {
    return make(n);
  }
#endif
  c10::DeleterFnPtr raw_deleter() const override {
    return &release;
  }

 private:
  static c10::DataPtr make(size_t n) {
    const c10::Device cpu(c10::DeviceType::CPU);
    void* p = nullptr;
    if (n < kArenaMinBlock) {
      arena().count_small();
      char* base = static_cast<char*>(aligned_alloc_or_throw(n + kAlign));
      std::memcpy(base, &n, sizeof n);
      p = base + kAlign;
    } else {
      p = arena().take(n);
    }
    return {p, p, &release, cpu};
  }
};

std::once_flag g_installed;
bool g_is_installed = false;

}  // namespace

void install_cpu_arena() {
  std::call_once(g_installed, [] {
    static ArenaAllocator* allocator = new ArenaAllocator();
    // Priority above LibTorch's default CPU allocator (registered at 0).
    c10::SetAllocator(c10::DeviceType::CPU, allocator, /*priority=*/10);
    g_is_installed = true;
  });
}

CpuArenaStats cpu_arena_stats() {
  if (!g_is_installed) return {};
  return arena().stats();
}

}  // namespace mvpd::inference
