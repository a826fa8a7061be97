#include "mvpd/cli/openmp.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace mvpd::cli {

bool default_omp_wait_policy() {
  const char* current = std::getenv("OMP_WAIT_POLICY");
  if (current != nullptr && current[0] != '\0') return false;  // the user's choice
  return ::setenv("OMP_WAIT_POLICY", kDefaultOmpWaitPolicy, 1) == 0;
}

void reexec_with_omp_wait_policy(char** argv) {
  if (!default_omp_wait_policy()) return;
  std::fflush(nullptr);
  ::execv("/proc/self/exe", argv);
  // Still running: /proc is not mounted or the binary is gone. Run on, with spinning barriers.
  std::fprintf(stderr,
               "warning: could not re-execute with OMP_WAIT_POLICY=%s (%s); OpenMP threads will "
               "spin at barriers\n",
               kDefaultOmpWaitPolicy, std::strerror(errno));
}

}  // namespace mvpd::cli
