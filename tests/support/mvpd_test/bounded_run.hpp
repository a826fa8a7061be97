// Running a command that must end quickly: the hang checks of the input-hygiene tests (a FIFO or
// /dev/zero given as input must be refused at once, not read or waited on). Built on Child, so a
// command that hangs is killed and reaped when the test ends. Tests only.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "mvpd_test/child.hpp"
#include "mvpd_test/process.hpp"

namespace mvpd_test {

struct BoundedRun {
  std::optional<int> exit_code;  // nullopt: still running at the limit (killed)
  double seconds = 0;            // wall time until it ended (or the limit)
  std::string out, err;
};

// Runs `argv`, waiting at most `limit`; a generous limit, since the machine may be busy: the
// point is to catch a hang, not to time the command.
inline BoundedRun run_bounded(const std::vector<std::string>& argv, const TempDir& logs,
                              const std::string& name,
                              std::chrono::milliseconds limit = std::chrono::seconds(20),
                              const std::vector<std::string>& env = {}) {
  const auto start = std::chrono::steady_clock::now();
  Child child(argv, logs.file(name), env);
  BoundedRun r;
  r.exit_code = child.wait_for(limit);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.out = child.out();
  r.err = child.err();
  return r;
}

}  // namespace mvpd_test
