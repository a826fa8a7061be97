// Counts every heap allocation of the program that includes it: replaces the global operator
// new/delete with malloc/free plus a relaxed counter. Include it in exactly ONE translation unit
// of a test or benchmark binary (the replacements are program-wide definitions), then compare
// allocation_count() before and after the code under test. Thread-safe.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace mvpd_test {
inline std::atomic<long> g_allocation_count{0};
inline long allocation_count() {
  return g_allocation_count.load(std::memory_order_relaxed);
}
}  // namespace mvpd_test

void* operator new(std::size_t n) {
  mvpd_test::g_allocation_count.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  return operator new(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
