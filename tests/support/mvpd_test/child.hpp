// A child process running in the background (daemons, publishers): started with extra
// environment, its stdout/stderr going to files, waited for with a timeout, signalled, and
// always killed and reaped by the destructor so a failing test leaves nothing running.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace mvpd_test {

class Child {
 public:
  Child(const std::vector<std::string>& argv, const std::string& log_prefix,
        const std::vector<std::string>& extra_env = {})
      : out_path_(log_prefix + ".out"), err_path_(log_prefix + ".err") {
    pid_ = fork();
    if (pid_ == 0) {
      FILE* out = std::fopen(out_path_.c_str(), "w");
      FILE* err = std::fopen(err_path_.c_str(), "w");
      if (out) dup2(fileno(out), 1);
      if (err) dup2(fileno(err), 2);
      for (const auto& kv : extra_env) putenv(const_cast<char*>(strdup(kv.c_str())));
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !exit_code_) {
      kill(pid_, SIGKILL);
      int status;
      waitpid(pid_, &status, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  void signal(int sig) const { kill(pid_, sig); }

  // Exit code (128 + signal when killed) once the child ended within `timeout`, else nullopt.
  // Waits by polling waitpid every 10 ms: fine for tests, where a child has no fd to watch.
  std::optional<int> wait_for(std::chrono::milliseconds timeout) {
    if (exit_code_) return exit_code_;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      int status = 0;
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return exit_code_;
      }
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  bool running() { return !wait_for(std::chrono::milliseconds(0)).has_value(); }

  std::string out() const { return slurp(out_path_); }
  std::string err() const { return slurp(err_path_); }

 private:
  static std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
  std::string out_path_, err_path_;
};

}  // namespace mvpd_test
