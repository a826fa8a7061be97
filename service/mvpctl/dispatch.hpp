// Git-style dispatch: the subcommands that need LibTorch (mvpctl-model) or capture's OpenCV and
// Aravis (mvpctl-capture) live in helper executables installed beside mvpctl (the same directory
// as /proc/self/exe: build/service/ in the build tree, bindir when installed). mvpctl replaces
// itself with the helper (execv, same pid), passing every argument unchanged, argv[0] included,
// so exit status, stdout/stderr, signals and `--help` are the helper's own and its usage line
// reads "mvpctl infer ...".
//
// Thread context: main(), before any thread exists or any output is written.
#pragma once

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

}  // namespace mvpd::cli
