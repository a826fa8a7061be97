#include "dispatch.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "commands.hpp"
#include "mvpd/cli/openmp.hpp"

namespace mvpd::cli {
namespace {

// The directory of the running executable (not of argv[0], which may be a bare name or a link).
std::string own_directory() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return {};
  std::string path(buf, static_cast<std::size_t>(n));
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

[[noreturn]] void cannot_run(const char* subcommand, const char* program, const std::string& path,
                             int error) {
  std::fprintf(stderr, "%s: '%s' is implemented by %s, which cannot be run from %s (%s)\n",
               program_name().c_str(), subcommand, program, path.c_str(), std::strerror(error));
  std::exit(kExitFailure);
}

}  // namespace

void exec_helper(const char* subcommand, char** argv) {
  const CommandInfo* c = find_command(subcommand);
  if (c == nullptr || std::string_view(c->program) == "mvpctl") {
    std::fprintf(stderr, "%s: internal error: no helper implements '%s'\n", program_name().c_str(),
                 subcommand);
    std::exit(kExitFailure);
  }
  exec_program(c->program, subcommand, argv);
}

void exec_program(const char* program, const char* what, char** argv) {
  const std::string dir = own_directory();
  const std::string path = (dir.empty() ? std::string(".") : dir) + "/" + program;
  if (::access(path.c_str(), X_OK) != 0) cannot_run(what, program, path, errno);
  // The LibTorch sibling would otherwise re-execute itself to set it (mvpd/cli/openmp.hpp).
  default_omp_wait_policy();
  std::fflush(nullptr);
  ::execv(path.c_str(), argv);
  cannot_run(what, program, path, errno);  // execv returns only on failure
}

void dispatch_to_helper(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--log-level") {
      ++i;  // its value
      continue;
    }
    if (arg.rfind("--log-level=", 0) == 0) continue;
    // --help, --version or a bad flag before any subcommand: mvpctl's own parser answers.
    if (!arg.empty() && arg.front() == '-') return;
    const CommandInfo* c = find_command(arg);
    if (c != nullptr && std::string_view(c->program) != "mvpctl") exec_helper(argv[i], argv);
    // A nested subcommand another program implements: the next argument that is not an option
    // (`mvpctl calib solve ...`; `mvpctl calib --help` stays here).
    for (int k = i + 1; c != nullptr && k < argc; ++k) {
      const std::string_view sub = argv[k];
      if (!sub.empty() && sub.front() == '-') break;
      if (const NestedCommandInfo* n = find_nested_command(arg, sub)) {
        const std::string what = std::string(arg) + " " + std::string(sub);
        exec_program(n->program, what.c_str(), argv);
      }
      break;
    }
    return;  // mvpctl's own subcommand, or an unknown word CLI11 will report
  }
}

}  // namespace mvpd::cli
