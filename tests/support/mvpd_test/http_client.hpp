// HTTP on loopback for tests: well-formed GETs (http_get, which parses the response: status,
// Content-Type, a body delimited by Content-Length, chunks or the close), and a raw socket for
// the malformed, slow and streaming cases where the test must control every byte. Header-only,
// sockets only (no HTTP library: the client must not share the server's parser).
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <strings.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

namespace mvpd_test {

struct HttpReply {
  int status = 0;  // 0: no connection or no response
  std::string content_type;
  std::string body;
  std::string error;  // why, when status is 0
};

// A TCP connection to 127.0.0.1:port, closed by the destructor. rcvbuf > 0 shrinks the receive
// buffer before connecting (a client that stops reading then fills up quickly).
class RawConnection {
 public:
  explicit RawConnection(int port, int rcvbuf = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    if (!connected_) errno_ = errno;
  }
  ~RawConnection() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return connected_; }
  int connect_errno() const { return errno_; }
  bool send(const std::string& bytes) {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }
  // Appends what arrives to `received` until the peer closes, `until` appears in what was read
  // (when not empty) or `timeout` passes. Returns true if the peer closed the connection.
  bool read(std::chrono::milliseconds timeout, const std::string& until = "") {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (!until.empty() && received.find(until) != std::string::npos) return false;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            deadline - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
      char buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return true;
      received.append(buf, static_cast<std::size_t>(n));
    }
  }
  // The status code of the response read so far (0 when there is no status line yet).
  int status() const {
    if (received.rfind("HTTP/1.", 0) != 0 || received.size() < 12) return 0;
    return std::atoi(received.substr(9, 3).c_str());
  }
  int fd() const { return fd_; }

  std::string received;

 private:
  int fd_ = -1;
  bool connected_ = false;
  int errno_ = 0;
};

// GET http://127.0.0.1:port<target> (target sent exactly as given, with Connection: close).
// Reads the answer to the end, at most `limit` in all (a server that never finishes is a failed
// request, not a hung test).
inline HttpReply http_get(int port, const std::string& target,
                          std::chrono::milliseconds limit = std::chrono::seconds(30)) {
  HttpReply reply;
  RawConnection c(port);
  if (!c.connected()) {
    reply.error = std::string("connect: ") + std::strerror(c.connect_errno());
    return reply;
  }
  if (!c.send("GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")) {
    reply.error = "send failed";
    return reply;
  }
  if (!c.read(limit)) {
    reply.error = "no complete answer within the limit";
    return reply;
  }
  const std::string& r = c.received;
  const std::size_t end = r.find("\r\n\r\n");
  if (r.rfind("HTTP/1.", 0) != 0 || r.size() < 12 || end == std::string::npos) {
    reply.error = "not an HTTP response: " + r.substr(0, 80);
    return reply;
  }
  reply.status = std::atoi(r.substr(9, 3).c_str());
  bool chunked = false;
  long long length = -1;
  std::size_t line = r.find("\r\n") + 2;
  while (line < end) {
    const std::size_t next = r.find("\r\n", line);
    const std::string header = r.substr(line, next - line);
    const std::size_t colon = header.find(':');
    if (colon != std::string::npos) {
      const std::string name = header.substr(0, colon);
      std::string value = header.substr(colon + 1);
      value.erase(0, value.find_first_not_of(" \t"));
      value.erase(value.find_last_not_of(" \t") + 1);
      if (strcasecmp(name.c_str(), "Content-Type") == 0) reply.content_type = value;
      if (strcasecmp(name.c_str(), "Content-Length") == 0) length = std::atoll(value.c_str());
      if (strcasecmp(name.c_str(), "Transfer-Encoding") == 0 &&
          strcasecmp(value.c_str(), "chunked") == 0)
        chunked = true;
    }
    line = next + 2;
  }
  std::string body = r.substr(end + 4);
  if (chunked) {
    std::string joined;
    std::size_t at = 0;
    while (true) {
      const std::size_t eol = body.find("\r\n", at);
      if (eol == std::string::npos) break;
      const unsigned long size = std::strtoul(body.substr(at, eol - at).c_str(), nullptr, 16);
      if (size == 0 || eol + 2 + size > body.size()) break;
      joined.append(body, eol + 2, size);
      at = eol + 2 + size + 2;
    }
    body = joined;
  } else if (length >= 0 && static_cast<std::size_t>(length) < body.size()) {
    body.resize(static_cast<std::size_t>(length));
  }
  reply.body = std::move(body);
  return reply;
}

}  // namespace mvpd_test
