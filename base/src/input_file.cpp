#include "mvpd/base/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace mvpd {
namespace {

constexpr std::uint64_t kKiB = 1024, kMiB = 1024 * kKiB, kGiB = 1024 * kMiB;

std::string size_text(std::uint64_t bytes) {
  if (bytes >= kGiB) return std::to_string(bytes / kGiB) + " GiB";
  if (bytes >= kMiB) return std::to_string(bytes / kMiB) + " MiB";
  return std::to_string(bytes) + " bytes";
}

// "a rig YAML", "an image": for messages.
std::string with_article(const char* noun) {
  const char c = noun[0];
  const bool vowel = c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u';
  return std::string(vowel ? "an " : "a ") + noun;
}

Error input_error(ErrorCode code, const std::string& path, const std::string& problem) {
  return make_error(code, path + ": " + problem);
}

}  // namespace

std::string describe_file_type(unsigned mode) {
  switch (mode & S_IFMT) {
    case S_IFREG:
      return "a regular file";
    case S_IFDIR:
      return "a directory";
    case S_IFIFO:
      return "a FIFO (named pipe)";
    case S_IFCHR:
      return "a character device";
    case S_IFBLK:
      return "a block device";
    case S_IFSOCK:
      return "a socket";
    default:
      return "not a regular file";
  }
}

Result<InputFile> open_input_file(const std::string& path, const InputLimits& limits) {
  const char* what = limits.name;
  if (path.empty())
    return make_error(ErrorCode::kInvalidInput, std::string("empty path for the ") + what);
  // O_NONBLOCK: opening a FIFO that has no writer returns at once instead of waiting for one;
  // the fstat below then refuses it. For a regular file the flag means nothing (cleared below
  // anyway so later reads are plain blocking reads).
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  if (!fd) {
    const int err = errno;
    if (err == ENOENT || err == ENOTDIR) {
      return input_error(ErrorCode::kNotFound, path, std::string("no such file (") + what + ")");
    }
    return input_error(ErrorCode::kInvalidInput, path,
                       std::string("cannot open the ") + what + ": " + std::strerror(err));
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    return input_error(ErrorCode::kInvalidInput, path,
                       std::string("cannot stat the ") + what + ": " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    return input_error(ErrorCode::kInvalidInput, path,
                       "is " + describe_file_type(st.st_mode) + ", not a regular file (expected " +
                           with_article(what) + ")");
  }
  const std::uint64_t size = static_cast<std::uint64_t>(st.st_size);
  const std::uint64_t limit = limits.max_bytes;
  if (size > limit) {
    return input_error(ErrorCode::kInvalidInput, path,
                       "is " + size_text(size) + ", more than the " + size_text(limit) + " " +
                           with_article(what) + " may have");
  }
  const int flags = ::fcntl(fd.get(), F_GETFL);
  if (flags >= 0) ::fcntl(fd.get(), F_SETFL, flags & ~O_NONBLOCK);
  return InputFile{std::move(fd), size};
}

Result<std::string> read_input_file(const std::string& path, const InputLimits& limits) {
  MVPD_ASSIGN_OR_RETURN(InputFile file, open_input_file(path, limits));
  const std::uint64_t limit = limits.max_bytes;
  std::string text;
  text.resize(static_cast<std::size_t>(file.size));
  std::size_t got = 0;
  for (;;) {
    if (got == text.size()) {
      // The file may have grown since fstat (or /proc-like files report 0): keep reading in
      // chunks, but never past the limit.
      if (got >= limit) {
        char probe;
        const ssize_t n = ::read(file.fd.get(), &probe, 1);
        if (n > 0) {
          return input_error(ErrorCode::kInvalidInput, path,
                             "grew past the " + size_text(limit) + " " + with_article(limits.name) +
                                 " may have while it was read");
        }
        break;
      }
      const std::uint64_t more = std::min<std::uint64_t>(limit - got, 64 * kKiB);
      text.resize(got + static_cast<std::size_t>(more));
    }
    const ssize_t n = ::read(file.fd.get(), text.data() + got, text.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      return input_error(
          ErrorCode::kInvalidInput, path,
          std::string("cannot read the ") + limits.name + ": " + std::strerror(errno));
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  text.resize(got);
  return text;
}

Status check_input_file(const std::string& path, const InputLimits& limits) {
  MVPD_ASSIGN_OR_RETURN(InputFile file, open_input_file(path, limits));
  (void)file;
  return {};
}

}  // namespace mvpd
