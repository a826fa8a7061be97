#include "mvpd/cli/output.hpp"

#include <iostream>

#include "mvpd/base/atomic_file.hpp"
#include "mvpd/cli/exit.hpp"

namespace mvpd::cli {

void write_output(const std::string& path, std::string_view text, const std::string& flag) {
  if (path == "-") {
    std::cout << text << std::flush;
    return;
  }
  if (Status s = write_file_atomically(path, text); !s.ok()) fail(s.error(), flag);
}

}  // namespace mvpd::cli
