// The OpenMP wait policy of the programs that run LibTorch (mvpd, mvpctl-model).
//
// LibTorch's CPU kernels run on libgomp. By default its threads spin at every barrier, which is
// fast on an idle machine and a collapse on a busy one: a spinning thread holds the core that the
// thread it waits for needs (the demo bench went from 150 ms to 520 ms beside one busy process,
// and to 3.2 s during a fuzzing run). A capture service never has the machine to itself, so our
// programs run libgomp with OMP_WAIT_POLICY=PASSIVE (threads sleep at barriers) unless the user
// set OMP_WAIT_POLICY. libgomp reads the variable once, when it is loaded (before main), so
// setting it in-process is too late: the program re-executes itself once with it set.
// docs/performance.md has the measurements, quiet and under contention.
#pragma once

namespace mvpd::cli {

// The policy our programs use when the user set none.
inline constexpr const char* kDefaultOmpWaitPolicy = "PASSIVE";

// Sets OMP_WAIT_POLICY to kDefaultOmpWaitPolicy in this process's environment if it is unset
// or empty,
// so that programs it executes (mvpctl's siblings) start with it. Returns whether it set it.
// Main thread, before other threads exist (setenv is not thread-safe). Never fails.
bool default_omp_wait_policy();

// For programs linked with LibTorch: when OMP_WAIT_POLICY is unset, sets it and re-executes
// /proc/self/exe with the same arguments (does not return on success). When it is set (by the
// user, or by the re-execution), returns at once. If the re-execution fails, logs one warning
// and returns (the program then runs with libgomp's default, active waiting).
// Call first in main(), before any thread exists.
void reexec_with_omp_wait_policy(char** argv);

}  // namespace mvpd::cli
