#include "dispatch.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "commands.hpp"
#include "mvpd/cli/openmp.hpp"
#include "mvpd/base/unique_fd.hpp"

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

Result<HelperRun> run_helper(const std::string& program, const std::vector<std::string>& args,
                             std::chrono::milliseconds timeout) {
  const std::string dir = own_directory();
  const std::string path = (dir.empty() ? std::string(".") : dir) + "/" + program;
  if (::access(path.c_str(), X_OK) != 0) {
    return make_error(ErrorCode::kNotFound, path + " cannot be run (" + std::strerror(errno) + ")");
  }
  std::vector<std::string> argv_text = {"mvpctl"};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);

  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    return make_error(ErrorCode::kInternal, std::string("pipe: ") + std::strerror(errno));
  }
  UniqueFd read_end(fds[0]), write_end(fds[1]);
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0)
    return make_error(ErrorCode::kInternal, std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    // Child: only async-signal-safe calls until execv.
    ::dup2(write_end.get(), STDOUT_FILENO);
    ::dup2(write_end.get(), STDERR_FILENO);
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    ::execv(path.c_str(), argv.data());
    ::_exit(127);
  }
  write_end.reset();
  HelperRun run;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  constexpr std::size_t kMaxOutput = 64 * 1024;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      run.timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    pollfd p{read_end.get(), POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left.count()));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;  // timeout: handled at the top
    char buf[4096];
    const ssize_t n = ::read(read_end.get(), buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // EOF: the child closed its output (exited)
    if (run.output.size() < kMaxOutput)
      run.output.append(buf, std::min(static_cast<std::size_t>(n), kMaxOutput - run.output.size()));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  run.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return run;
}

}  // namespace mvpd::cli
