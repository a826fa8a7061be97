// How an mvpd command-line program ends: one line on stderr and an exit status taken from base's
// one table (mvpd/base/exit_code.hpp: bad input 2, runtime failure 1, cancelled 0), and the main()
// the three mvpctl programs share.
//
// Thread context: the main thread. fail() and exit_with() throw to the CLI11 parser that runs the
// subcommand callback (run_main), so call them only from a callback or a function it calls.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "mvpd/base/exit_code.hpp"
#include "mvpd/base/result.hpp"

namespace mvpd::cli {

// The prefix of every error line ("mvpctl", "mvpd"). Set once at the start of main(); the
// helper executables mvpctl runs say "mvpctl" too, since that is what the user typed.
void set_program_name(std::string name);
const std::string& program_name();

// Prints "<program>: <message>" to stderr and ends the subcommand with exit status `status`.
[[noreturn]] void fail(int status, const std::string& message);

// The same for an Error: its message (after `context`, when given) and exit_status(error), so the
// caller decides nothing by hand. A kCancelled error ends with status 0.
[[noreturn]] void fail(const Error& error, const std::string& context = "");

// Ends the subcommand with `status` without printing: for callers that have reported already
// (load_rig_or_fail prints every diagnostic of the file).
[[noreturn]] void exit_with(int status);

// The main() of the mvpctl programs: adds --version ("<program> <version>") and --log-level
// (default warn; applied when parsing completes, before any subcommand runs), allows at most one
// subcommand, parses argv and runs the chosen subcommand's callback. Returns the process's exit
// status: the status passed to fail()/exit_with(), 0 on success, 2 for a usage error (CLI11's own
// codes are not ours), and 2 with the help text when no subcommand was given.
// Blocking for as long as the subcommand runs.
int run_main(CLI::App& app, int argc, char** argv, const std::string& version);

}  // namespace mvpd::cli
