// Allocation counter for a running process (LD_PRELOAD), used by scripts/alloc-count.sh to show
// which threads of the daemon allocate in steady state, and in whose code. Not part of any
// product: it interposes malloc and friends, forwards them to glibc's implementation, and during
// one window (MVPD_ALLOC_START_S seconds after the library loads, for MVPD_ALLOC_SECONDS) counts
// each allocation by the calling thread's name (pthread_setname_np, mvpd/base/thread_name.hpp)
// and by whose code asked for it: "libtorch" when a LibTorch object (libtorch*, libc10*,
// libgomp) is among the callers (the allocation happens inside a LibTorch call, also when it goes
// through mvpd's CPU arena, which is LibTorch's allocator), otherwise the shared object of the
// first caller outside the allocator itself (libc, libstdc++, libgcc and this library): "mvpd"
// (or mvpctl) is the executable, i.e. mvpd's own code with the standard library templates it
// inlines; libddsc is Cyclone's, libopencv_* OpenCV's, and so on.
// At the window's end it writes MVPD_ALLOC_OUT (default /tmp/mvpd-alloc-count.tsv):
//   # window_start_realtime_s <t0> window_end_realtime_s <t1>
//   <thread>\t<object>\t<count>
// The unwinding (glibc backtrace) is slow, so only the window pays for it; outside it each call
// costs one relaxed atomic load.
#include <dlfcn.h>
#include <execinfo.h>
#include <malloc.h>
#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {

constexpr int kMaxKeys = 512;
struct Key {
  char thread[16];
  char object[48];
  std::atomic<unsigned long> count;
};
Key g_keys[kMaxKeys];
std::atomic<int> g_used{0};
// Where in an executable's own code (the first caller in it), for the report's "site" lines:
// the offset from the object's load address, which addr2line resolves.
constexpr int kMaxSites = 4096;
struct Site {
  char thread[16];
  unsigned long offset;
  unsigned long count;
};
Site g_sites[kMaxSites];
int g_sites_used = 0;
char g_exe[48] = "";
pthread_mutex_t g_keys_mutex = PTHREAD_MUTEX_INITIALIZER;

std::atomic<int> g_state{-1};  // -1 until init() ran, 0 before the window, 1 in it, 2 after
double g_start_s = 20, g_length_s = 20;
double g_t0 = 0;                     // CLOCK_MONOTONIC at load
double g_real0 = 0;                  // CLOCK_REALTIME at the window's start
thread_local bool t_inside = false;  // the counter's own work (backtrace, dladdr) allocates

double now(clockid_t c) {
  timespec ts{};
  clock_gettime(c, &ts);
  return static_cast<double>(ts.tv_sec) + ts.tv_nsec * 1e-9;
}

bool allocator_object(const char* path) {
  const char* base = std::strrchr(path, '/');
  base = base ? base + 1 : path;
  return std::strncmp(base, "libc.so", 7) == 0 || std::strncmp(base, "libstdc++", 9) == 0 ||
         std::strncmp(base, "libgcc_s", 8) == 0 || std::strstr(base, "alloc_count") != nullptr;
}

void object_name(const char* path, char* out, std::size_t size) {
  const char* base = std::strrchr(path, '/');
  base = base ? base + 1 : path;
  std::size_t n = std::strcspn(base, ".");  // libtorch_cpu.so.1.13 -> libtorch_cpu
  if (n >= size) n = size - 1;
  std::memcpy(out, base, n);
  out[n] = '\0';
}

void write_report() {
  const char* path = std::getenv("MVPD_ALLOC_OUT");
  FILE* f = std::fopen(path && *path ? path : "/tmp/mvpd-alloc-count.tsv", "w");
  if (!f) return;
  std::fprintf(f, "# window_start_realtime_s %.3f window_end_realtime_s %.3f\n", g_real0,
               g_real0 + g_length_s);
  const int used = g_used.load();
  for (int i = 0; i < used; ++i)
    std::fprintf(f, "%s\t%s\t%lu\n", g_keys[i].thread, g_keys[i].object, g_keys[i].count.load());
  for (int i = 0; i < g_sites_used; ++i)
    std::fprintf(f, "site\t%s\t%s\t0x%lx\t%lu\n", g_sites[i].thread, g_exe, g_sites[i].offset,
                 g_sites[i].count);
  std::fclose(f);
}

// What a return address belongs to, cached by address (dladdr walks every loaded object's
// tables, far too slow for LibTorch's thousands of allocations per frame set). Under
// g_keys_mutex.
struct Resolved {
  enum Kind { kEmpty, kSkip, kLibTorch, kOther } kind = kEmpty;
  const void* addr = nullptr;
  char name[48];
  unsigned long offset = 0;
};
constexpr int kCacheSize = 1 << 16;
Resolved g_cache[kCacheSize];

const Resolved& resolve(const void* addr) {
  std::size_t h = (reinterpret_cast<std::uintptr_t>(addr) * 0x9E3779B97F4A7C15ULL) >> 48;
  static Resolved full;  // a full cache (never seen) counts the rest as unknown
  full.kind = Resolved::kSkip;
  for (int probes = 0; probes < kCacheSize; ++probes, h = (h + 1) & (kCacheSize - 1)) {
    Resolved& r = g_cache[h];
    if (r.kind != Resolved::kEmpty && r.addr != addr) continue;
    if (r.kind != Resolved::kEmpty) return r;
    r.addr = addr;
    Dl_info info{};
    if (dladdr(addr, &info) == 0 || info.dli_fname == nullptr || allocator_object(info.dli_fname)) {
      r.kind = Resolved::kSkip;
      return r;
    }
    object_name(info.dli_fname, r.name, sizeof r.name);
    r.offset =
        reinterpret_cast<std::uintptr_t>(addr) - reinterpret_cast<std::uintptr_t>(info.dli_fbase);
    const bool torch = std::strncmp(r.name, "libtorch", 8) == 0 ||
                       std::strncmp(r.name, "libc10", 6) == 0 ||
                       std::strncmp(r.name, "libgomp", 7) == 0;
    r.kind = torch ? Resolved::kLibTorch : Resolved::kOther;
    return r;
  }
  return full;
}

void count() {
  int state = g_state.load(std::memory_order_relaxed);
  if (state < 0 || state == 2 || t_inside) return;  // libc's and libstdc++'s start-up allocate
  t_inside = true;
  const double t = now(CLOCK_MONOTONIC) - g_t0;
  if (state == 0 && t >= g_start_s) {
    int expected = 0;
    if (g_state.compare_exchange_strong(expected, 1)) g_real0 = now(CLOCK_REALTIME);
    state = 1;
  }
  if (state == 1 && t >= g_start_s + g_length_s) {
    int expected = 1;
    if (g_state.compare_exchange_strong(expected, 2)) write_report();
    t_inside = false;
    return;
  }
  if (state != 1) {
    t_inside = false;
    return;
  }
  char thread[16] = "?";
  pthread_getname_np(pthread_self(), thread, sizeof thread);
  void* frames[24];
  const int n = backtrace(frames, 24);
  char object[48] = "?";
  bool first = true;
  unsigned long site = 0;
  pthread_mutex_lock(&g_keys_mutex);
  for (int i = 1; i < n; ++i) {
    const Resolved& r = resolve(frames[i]);
    if (r.kind == Resolved::kSkip) continue;
    if (r.kind == Resolved::kLibTorch) {
      std::strcpy(object, "libtorch");
      break;
    }
    if (first) {
      std::strcpy(object, r.name);
      if (std::strcmp(r.name, g_exe) == 0) site = r.offset;
    }
    first = false;
  }
  const int used = g_used.load();
  int k = 0;
  while (k < used &&
         (std::strcmp(g_keys[k].thread, thread) != 0 || std::strcmp(g_keys[k].object, object) != 0))
    ++k;
  if (k == used && used < kMaxKeys) {
    std::strcpy(g_keys[k].thread, thread);
    std::strcpy(g_keys[k].object, object);
    g_used.store(used + 1);
  }
  if (k < kMaxKeys) g_keys[k].count.fetch_add(1, std::memory_order_relaxed);
  if (site != 0 && std::strcmp(object, g_exe) == 0) {
    int j = 0;
    while (j < g_sites_used &&
           (g_sites[j].offset != site || std::strcmp(g_sites[j].thread, thread) != 0))
      ++j;
    if (j == g_sites_used && j < kMaxSites) {
      std::strcpy(g_sites[j].thread, thread);
      g_sites[j].offset = site;
      g_sites[j].count = 0;
      ++g_sites_used;
    }
    if (j < kMaxSites) ++g_sites[j].count;
  }
  pthread_mutex_unlock(&g_keys_mutex);
  t_inside = false;
}

__attribute__((destructor)) void fini() {
  t_inside = true;
  int expected = 1;
  if (g_state.compare_exchange_strong(expected, 2)) write_report();  // exit inside the window
}

__attribute__((constructor)) void init() {
  t_inside = true;
  if (const char* s = std::getenv("MVPD_ALLOC_START_S")) g_start_s = std::atof(s);
  if (const char* s = std::getenv("MVPD_ALLOC_SECONDS")) g_length_s = std::atof(s);
  g_t0 = now(CLOCK_MONOTONIC);
  // The executable's name as object_name() spells it (its "site" lines are resolvable).
  char exe[4096];
  const ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (len > 0) {
    exe[len] = '\0';
    object_name(exe, g_exe, sizeof g_exe);
  }
  void* warm[4];
  backtrace(warm, 4);  // loads libgcc_s now, not inside the first counted malloc
  g_state.store(0);
  t_inside = false;
}

}  // namespace

extern "C" {

void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  count();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void free(void* p) {
  __libc_free(p);
}
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  void* p = __libc_memalign(a, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(size_t n) {
  count();
  return __libc_memalign(static_cast<size_t>(sysconf(_SC_PAGESIZE)), n);
}

}  // extern "C"
