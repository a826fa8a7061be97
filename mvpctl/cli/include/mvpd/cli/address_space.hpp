// A refusal, before any library initialises, of an address-space limit (ulimit -v) too low for
// the start-up of a program linked with LibTorch. OpenBLAS (LibTorch's BLAS here) allocates its
// buffers from a library constructor, before main, and retries a failed mmap forever: under
// `ulimit -v 800000` mvpd spun at 100 % CPU with no output. The check runs from the executable's
// .preinit_array, which the dynamic loader calls after mapping every shared library and before
// any of their constructors, so what the libraries map is known and what their start-up still
// needs is compared with what the limit leaves.
//
//   MVPD_CLI_ADDRESS_SPACE_CHECK(mvpd);  // at namespace scope in the program's main.cpp
//
// Header-only on purpose: .preinit_array entries count only in the executable itself.
// Runs single-threaded before main; uses system calls and snprintf only.
#pragma once

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace mvpd::cli {

// Address space the start-up takes beyond what the shared libraries map before their
// constructors run: OpenBLAS's buffers, LibTorch's and the C++ runtime's first allocations, the
// malloc arenas. Measured with mvpd on Debian 12 (libraries: 538 MiB): `mvpd --version` needs
// 302 MiB more (below: OpenBLAS spins, or a static initialiser aborts), `mvpd --check` on the
// demo rig (27 MiB checkpoint) 586 MiB more (below: std::bad_alloc while parsing the rig);
// 640 MiB keeps a margin over the larger.
inline constexpr std::uint64_t kStartupAddressSpaceHeadroom = 640ull << 20;

// Bytes mapped now (VmSize), from /proc/self/statm; 0 when it cannot be read.
inline std::uint64_t mapped_bytes_now() {
  const int fd = ::open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  char text[128] = {0};
  const ssize_t n = ::read(fd, text, sizeof text - 1);
  ::close(fd);
  if (n <= 0) return 0;
  const unsigned long long pages = std::strtoull(text, nullptr, 10);
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(::getpagesize());
}

// Exits 1 with one sentence when RLIMIT_AS leaves less than kStartupAddressSpaceHeadroom above
// what is mapped now. `program` names the process in the message.
inline void check_address_space_for_startup(const char* program) {
  rlimit limit{};
  if (::getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return;
  const std::uint64_t mapped = mapped_bytes_now();
  if (mapped == 0) return;
  const std::uint64_t need = mapped + kStartupAddressSpaceHeadroom;
  const std::uint64_t have = static_cast<std::uint64_t>(limit.rlim_cur);
  if (have >= need) return;
  char message[512];
  const int len = std::snprintf(
      message, sizeof message,
      "%s: the address-space limit (ulimit -v %llu KiB) is too low to start: its libraries map "
      "%llu MiB and their start-up needs %llu MiB more (OpenBLAS would retry its allocation "
      "forever); raise it to at least %llu KiB or remove it\n",
      program, static_cast<unsigned long long>(have >> 10),
      static_cast<unsigned long long>(mapped >> 20),
      static_cast<unsigned long long>(kStartupAddressSpaceHeadroom >> 20),
      static_cast<unsigned long long>(need >> 10));
  if (len > 0) {
    const std::size_t size = static_cast<std::size_t>(len) < sizeof message
                                 ? static_cast<std::size_t>(len)
                                 : sizeof message - 1;
    ssize_t ignored = ::write(STDERR_FILENO, message, size);
    (void)ignored;
  }
  ::_exit(1);  // kExitFailure: a resource limit, not the configuration
}

}  // namespace mvpd::cli

// Registers the check in the executable's .preinit_array (before every library constructor).
#define MVPD_CLI_ADDRESS_SPACE_CHECK(program)                                           \
  namespace {                                                                           \
  void mvpd_preinit_address_space_check(int, char**, char**) {                          \
    mvpd::cli::check_address_space_for_startup(#program);                               \
  }                                                                                     \
  __attribute__((section(".preinit_array"), used)) void (*mvpd_preinit_address_space_)( \
      int, char**, char**) = &mvpd_preinit_address_space_check;                         \
  }                                                                                     \
  static_assert(true, "")
