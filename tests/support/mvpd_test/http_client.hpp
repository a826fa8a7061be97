// HTTP on loopback for tests: well-formed GETs through civetweb's client (mg_download, which
// parses the response), and a raw socket for the malformed, slow and streaming cases where the
// test must control every byte. Header-only; a test that includes it links civetweb::civetweb.
#pragma once

#include <arpa/inet.h>
#include <civetweb.h>
#include <netinet/in.h>
#include <poll.h>
#include <strings.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

namespace mvpd_test {

struct HttpReply {
  int status = 0;  // 0: no connection or no response
  std::string content_type;
  std::string body;
  std::string error;  // civetweb's message when status is 0
};

// GET http://127.0.0.1:port<target> (target sent exactly as given). Reads the body to the end.
inline HttpReply http_get(int port, const std::string& target) {
  static std::once_flag once;
  std::call_once(once, [] { mg_init_library(0); });
  HttpReply reply;
  char error[256] = {0};
  const std::string request =
      "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  mg_connection* conn =
      mg_download("127.0.0.1", port, 0, error, sizeof error, "%s", request.c_str());
  if (conn == nullptr) {
    reply.error = error;
    return reply;
  }
  const mg_response_info* info = mg_get_response_info(conn);
  reply.status = info->status_code;
  for (int i = 0; i < info->num_headers; ++i) {
    if (strcasecmp(info->http_headers[i].name, "Content-Type") == 0)
      reply.content_type = info->http_headers[i].value;
  }
  char buf[16384];
  int n = 0;
  while ((n = mg_read(conn, buf, sizeof buf)) > 0)
    reply.body.append(buf, static_cast<std::size_t>(n));
  mg_close_connection(conn);
  return reply;
}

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
  }
  ~RawConnection() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return connected_; }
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
};

}  // namespace mvpd_test
