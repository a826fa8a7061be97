#include "static_files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <memory>

#include "mvpd/base/unique_fd.hpp"

namespace mvpd::http::detail {
namespace {

Response plain(int status, std::string body) {
  Response r;
  r.status = status;
  r.body = std::move(body);
  r.body += "\n";
  return r;
}

// Checks the segments of a decoded path: the only shape allowed is /seg/seg/... with ordinary
// names. Everything a traversal needs ("..", encoded or not, "//", "\", a leftover "%") is
// refused here, before the file system is touched.
bool plain_relative_path(const std::string& path) {
  if (path.empty() || path[0] != '/') return false;
  std::size_t start = 1;
  while (start <= path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    const std::string segment = path.substr(start, end - start);
    if (segment.empty() || segment == "." || segment == "..") return false;
    for (const char c : segment) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 || u == 0x7f || c == '\\' || c == '%') return false;
    }
    start = end + 1;
  }
  return true;
}

}  // namespace

Response serve_static_file(const std::string& root, const std::string& decoded_path,
                           std::size_t max_bytes) {
  const std::string path = decoded_path == "/" ? std::string("/index.html") : decoded_path;
  if (!plain_relative_path(path)) return plain(400, "bad path");
  // realpath resolves every symlink; the result must still lie under the folder.
  const std::string joined = root + path;
  std::unique_ptr<char, decltype(&std::free)> real(::realpath(joined.c_str(), nullptr), &std::free);
  if (!real) return plain(404, "not found");
  const std::string canonical(real.get());
  if (canonical.size() <= root.size() || canonical.compare(0, root.size(), root) != 0 ||
      canonical[root.size()] != '/') {
    return plain(404, "not found");
  }
  // O_NOFOLLOW: the canonical path has no symlink left; one swapped in since is refused.
  UniqueFd fd(::open(canonical.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK));
  if (!fd) return plain(404, "not found");
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode)) return plain(404, "not found");
  if (static_cast<std::size_t>(st.st_size) > max_bytes) return plain(500, "file too large");
  Response r;
  r.content_type = std::string(content_type_for(canonical));
  r.body.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < r.body.size()) {
    const ssize_t n = ::read(fd.get(), r.body.data() + got, r.body.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return plain(500, "read failed");
    if (n == 0) break;  // the file shrank meanwhile: send what it has now
    got += static_cast<std::size_t>(n);
  }
  r.body.resize(got);
  r.headers.emplace_back("Cache-Control", "no-cache");
  return r;
}

}  // namespace mvpd::http::detail
