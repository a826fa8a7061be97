#include "mvpd/base/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "mvpd/base/unique_fd.hpp"

namespace mvpd {
namespace {

Error io_error(const std::string& what, const std::string& path) {
  return make_error(ErrorCode::kIo, "cannot " + what + " '" + path + "': " + std::strerror(errno));
}

// The temporary's name carries the pid so that two processes writing one target do not share it.
std::string temporary_for(const std::string& path) {
  return path + ".tmp." + std::to_string(::getpid());
}

}  // namespace

Status replace_file_atomically(const std::string& path,
                               const std::function<Status(const std::string& tmp_path)>& write) {
  const std::string tmp = temporary_for(path);
  Status written = write(tmp);
  if (!written.ok()) {
    std::remove(tmp.c_str());
    return written;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    Error e = io_error("write", path);
    std::remove(tmp.c_str());
    return e;
  }
  return {};
}

Status write_file_atomically(const std::string& path, std::string_view contents) {
  return replace_file_atomically(path, [&](const std::string& tmp) -> Status {
    UniqueFd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (!fd) return io_error("create", tmp);
    const char* p = contents.data();
    std::size_t left = contents.size();
    while (left > 0) {
      const ssize_t n = ::write(fd.get(), p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        return io_error("write", tmp);
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    if (::fsync(fd.get()) != 0) return io_error("flush", tmp);
    if (::close(fd.release()) != 0) return io_error("close", tmp);
    return {};
  });
}

}  // namespace mvpd
