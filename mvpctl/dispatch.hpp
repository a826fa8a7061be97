// Git-style dispatch: the subcommands that need LibTorch (mvpctl-model) or capture's OpenCV and
// Aravis (mvpctl-capture) live in helper executables installed beside mvpctl (the same directory
// as /proc/self/exe: build/mvpctl/ in the build tree, bindir when installed). mvpctl replaces
// itself with the helper (execv, same pid), passing every argument unchanged, argv[0] included,
// so exit status, stdout/stderr, signals and `--help` are the helper's own and its usage line
// reads "mvpctl infer ...".
//
// Thread context: main(), before any thread exists or any output is written.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"

namespace mvpd::cli {

// When the first non-option argument (after mvpctl's own --log-level) names a subcommand of a
// helper, or it and the next non-option argument name a nested one (`calib solve`), execs the
// helper and does not return; otherwise returns and mvpctl parses argv itself.
// A missing or unrunnable helper: one sentence on stderr and exit status 1.
void dispatch_to_helper(int argc, char** argv);

// Execs the helper implementing `subcommand` with argv; never returns (exit 1 when it cannot).
[[noreturn]] void exec_helper(const char* subcommand, char** argv);

// The same for a nested subcommand of kNestedCommands (`calib solve`): `what` names it in
// messages.
[[noreturn]] void exec_program(const char* program, const char* what, char** argv);

// What a helper run as a child process said and how it ended.
struct HelperRun {
  int exit_status = 0;  // the child's exit status (128 + signal when killed)
  bool timed_out = false;
  std::string output;  // stdout and stderr interleaved, at most 64 KiB (the rest dropped)
};

// Runs the helper executable `program` (beside mvpctl, e.g. "mvpctl-model") as a child with
// argv {"mvpctl", args...}, capturing its output; kills it (SIGKILL) when it runs past `timeout`.
// For checks the light mvpctl cannot do itself (config check's checkpoint verification needs
// LibTorch). Blocking up to `timeout`. Thread context: a single-threaded process (fork).
// Errors: kNotFound when the helper is not installed, kInternal when fork/pipe fail.
Result<HelperRun> run_helper(const std::string& program, const std::vector<std::string>& args,
                             std::chrono::milliseconds timeout);

}  // namespace mvpd::cli
