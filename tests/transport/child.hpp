// A child process for cross-process transport tests: stdout read line by line through a pipe
// (with timeouts), stderr collected in a temp file, killed and reaped on destruction so a failing
// test never leaves a publisher running.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "mvpd/transport/options.hpp"

namespace mvpd_test {

class PipedChild {
 public:
  explicit PipedChild(const std::vector<std::string>& argv) {
    char err_path[] = "/tmp/mvpd-child-err-XXXXXX";
    const int err_fd = mkstemp(err_path);
    err_path_ = err_path;
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 1);
      dup2(err_fd, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    close(fds[1]);
    close(err_fd);
    out_fd_ = fds[0];
  }
  ~PipedChild() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) close(out_fd_);
    unlink(err_path_.c_str());
  }
  PipedChild(const PipedChild&) = delete;
  PipedChild& operator=(const PipedChild&) = delete;

  pid_t pid() const { return pid_; }
  void signal(int sig) const { kill(pid_, sig); }

  // Next stdout line (without '\n'); nullopt on timeout or end of output.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      if (eof_) return std::nullopt;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{out_fd_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[65536];
      const ssize_t n = read(out_fd_, chunk, sizeof chunk);
      if (n <= 0) {
        eof_ = true;
      } else {
        buffer_.append(chunk, static_cast<std::size_t>(n));
      }
    }
  }

  // Reads the rest of stdout and reaps the child; SIGKILLs it when it has not closed its
  // output within `timeout`. Returns the exit code, 128+signal, or -1 after a kill for timeout.
  int wait(std::chrono::milliseconds timeout, std::vector<std::string>* lines = nullptr) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    bool timed_out = false;
    while (!eof_) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        timed_out = true;
        break;
      }
      auto line = read_line(left);
      if (line && lines) lines->push_back(*line);
    }
    while (lines && !buffer_.empty()) {
      auto line = read_line(std::chrono::milliseconds(0));
      if (!line) break;
      lines->push_back(*line);
    }
    if (timed_out) kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    reaped_ = true;
    if (timed_out) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

  std::string stderr_text() const {
    std::ifstream in(err_path_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  bool eof_ = false;
  bool reaped_ = false;
  std::string buffer_;
  std::string err_path_;
};

// A topic prefix no other test (or concurrently running test binary) uses, so that tests can
// run in parallel on the same DDS domain without seeing each other's frames.
inline std::string unique_topic(const std::string& what) {
  static std::atomic<int> counter{0};
  return "test/p" + std::to_string(getpid()) + "_" + std::to_string(counter++) + "/" + what;
}

// Options for the test process's own participants: loopback only, unicast discovery.
inline mvpd::transport::Options loopback_options(const std::string& pose_topic, int domain = 0) {
  mvpd::transport::Options o;
  o.domain = domain;
  o.pose_topic = pose_topic;
  o.skeleton_topic = pose_topic + "_skeleton";
  o.status_topic = pose_topic + "_status";
  o.cyclonedds_xml = mvpd::transport::kLoopbackXml;
  return o;
}

}  // namespace mvpd_test
