// Shared by the libFuzzer targets: readers that take a path get the input through a file in a
// private temporary directory (created once per process, removed at exit).
#pragma once

#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace mvpd_fuzz {

inline const std::string& temp_dir() {
  static const std::string dir = [] {
    char tmpl[] = "/tmp/mvpd-fuzz-XXXXXX";
    const char* d = ::mkdtemp(tmpl);
    std::string path = d ? d : "/tmp";
    static struct Cleanup {
      std::string path;
      ~Cleanup() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
      }
    } cleanup{path};
    return path;
  }();
  return dir;
}

// Writes `size` bytes to temp_dir()/name and returns the path.
inline std::string write_file(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = temp_dir() + "/" + name;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f != nullptr) {
    if (size > 0) std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  return path;
}

}  // namespace mvpd_fuzz
