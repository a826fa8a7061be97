// Test helpers shared by every module's tests: running a binary and capturing its output, temp
// directories, fixture paths. Header-only; tests only.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace mvpd_test {

struct RunResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs `argv` (no shell) and waits for it; stdout/stderr captured through temp files so large
// outputs never deadlock on a pipe.
inline RunResult run(const std::vector<std::string>& argv) {
  char out_path[] = "/tmp/mvpd-test-out-XXXXXX";
  char err_path[] = "/tmp/mvpd-test-err-XXXXXX";
  const int out_fd = mkstemp(out_path);
  const int err_fd = mkstemp(err_path);
  RunResult result;
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out_fd, 1);
    dup2(err_fd, 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  auto slurp = [](const char* p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  close(out_fd);
  close(err_fd);
  result.out = slurp(out_path);
  result.err = slurp(err_path);
  unlink(out_path);
  unlink(err_path);
  return result;
}

// A fresh directory removed (with its contents) at scope exit.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/mvpd-test-XXXXXX";
    path_ = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& content) const {
    std::ofstream out(file(name), std::ios::binary);
    out << content;
    return file(name);
  }

 private:
  std::filesystem::path path_;
};

#ifdef MVPD_SHARED_DIR
inline std::filesystem::path shared_dir() {
  if (const char* env = std::getenv("MVPD_SHARED_DIR")) return env;
  return MVPD_SHARED_DIR;
}
inline std::filesystem::path fixture(const std::string& relative) {
  return shared_dir() / "fixtures" / relative;
}
#endif

}  // namespace mvpd_test
