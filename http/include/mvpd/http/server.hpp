// mvpd::http — a small read-only HTTP server on Boost.Beast and Boost.Asio (Debian's Boost 1.74,
// header-only): GET (and HEAD) routes, static files from one asset folder, and Server-Sent
// Events streams to browsers. Beast parses every request; this module only decides what to
// answer and enforces the limits.
//
// Usage (e.g. the viewer):
//
//   mvpd::http::HttpOptions o;
//   o.listen = "127.0.0.1:8080";            // port 0: any free port, read it with port()
//   o.static_dir = "/usr/share/mvpd/viewer"; // "" = no static files
//   mvpd::http::HttpServer server(o);
//   server.get("/rig.json", [&](const mvpd::http::Request&) {
//     return mvpd::http::Response{200, "application/json", rig_json};
//   });
//   mvpd::http::EventStream& events = server.stream("/events");
//   events.retain("skeleton", skeleton_json);  // every client gets it first, on connect
//   if (auto s = server.start(); !s.ok()) { ... s.error() ... }
//   // any thread, e.g. a DDS reader's: enqueues for every client, never blocks on one
//   events.broadcast("pose", frame_json);
//   server.stop();                               // or the destructor
//
//   // browser: new EventSource("/events").addEventListener("pose", e => JSON.parse(e.data))
//
// Read-only: GET, and HEAD (the GET answer's status and headers, no body); every other method
// gets 405 at once, before any body is read. One request per connection. All I/O is
// asynchronous, so a slow or silent client holds a connection slot, never a thread. Limits
// (HttpOptions):
// - the request head must arrive whole within request_timeout_ms of the accept (progress does
//   not extend it: one header line per second is cut off like silence) and fit in
//   max_request_bytes (431 otherwise); malformed requests get 400;
// - a GET may carry a body of at most max_body_bytes (read within body_timeout_ms, ignored);
//   a larger declared one, or a chunked one, gets 413 at once;
// - at most max_connections connections are open at once. Overflow policy "evict oldest
//   unanswered": a new connection closes the oldest one that is still sending its request (or
//   lingering after its answer), silent ones (nothing has arrived from them yet) first;
//   when every open connection is being answered or streaming, the newcomer gets 503
//   and is closed. A newcomer that is still silent 20 ms after its handshake (it waited in a
//   deep backlog: a flood) is closed at once when the bound is reached ("shed"). All are
//   counted (ServerCounters). A health probe therefore gets a slot and a short queue: slow and
//   silent clients are the ones evicted;
// - a response must be written within request_timeout_ms per started MiB, a stream event batch
//   within request_timeout_ms; a client that reads slower is disconnected;
// - after its answer a connection is half-closed and what the client still sends (a refused
//   body) is drained for at most 1 s and 1 MiB, so the client reads the answer before the close.
//
// Threads: io_threads I/O threads (named http-io), started by start() and joined by stop(),
// with ordinary stacks. Route handlers run on them, several at once: they must be thread-safe
// and quick (a handler that blocks delays the other connections served by that thread). Stream
// clients cost no thread (at most max_stream_clients of them, so routes stay reachable).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mvpd/base/result.hpp"

namespace mvpd::http {

struct HttpOptions {
  // "HOST:PORT" with an IPv4 address. Port 0 binds any free port (tests).
  std::string listen = "127.0.0.1:0";
  // The one folder static files are served from ("" = none): GET /a/b.js serves
  // static_dir/a/b.js, GET / serves index.html. Dot segments, encoded or double-encoded
  // separators and dots, absolute paths, symlinks that lead out of the folder and anything but
  // regular files are refused.
  std::string static_dir;
  // Connections open at once, in every state (see the overflow policy above). Lowered at
  // start() to half the file descriptors the process has left, should its limit be tighter.
  int max_connections = 64;
  int max_stream_clients = 8;  // over all streams; must be below max_connections
  // Listen backlog: connections the kernel completes before they are accepted (it caps the
  // value at net.core.somaxconn). Large, so a burst of connects does not drop a probe's SYN
  // (a dropped SYN costs the client a 1 s retransmission).
  int accept_queue = 4096;
  int request_timeout_ms = 5000;           // whole request head from the accept; also bounds writes
  int body_timeout_ms = 5000;              // a declared request body, whole
  int max_request_bytes = 8192;            // request line + headers
  std::size_t max_body_bytes = 4096;       // declared request body a GET may carry (ignored)
  std::size_t max_file_bytes = 64u << 20;  // larger static files are refused (500)
  int io_threads = 2;                      // I/O threads running handlers, 1..64
};

struct Request {
  std::string path;   // percent-decoded, e.g. "/healthz"
  std::string query;  // raw, after '?' ("" when none)
};

struct Response {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  // extra response headers
};

// Called on an I/O thread, possibly on several at once, for GET and HEAD. Must not throw (an
// exception is answered with 500 and logged).
using Handler = std::function<Response(const Request&)>;

struct StreamOptions {
  // Per-client queue of events not yet written. When full the oldest event is dropped
  // (counted): a slow client sees gaps, never stale backlog, and never slows the producer.
  std::size_t queue_events = 64;
  // A comment line sent when nothing else was, so a vanished client is noticed and proxies keep
  // the connection open.
  int keepalive_ms = 15000;
};

struct StreamCounters {
  std::uint64_t clients = 0;           // connected now (gauge)
  std::uint64_t clients_accepted = 0;  // connections served so far
  std::uint64_t clients_refused = 0;   // refused with 503: max_stream_clients reached
  std::uint64_t clients_dropped = 0;   // a write failed or ran past request_timeout_ms
  std::uint64_t events_broadcast = 0;  // broadcast() calls
  std::uint64_t events_dropped = 0;    // queued events dropped (drop-oldest), over all clients
};

// One Server-Sent Events channel (text/event-stream) at one path. Created by
// HttpServer::stream(); lives as long as its server.
// Thread safety: broadcast(), retain(), counters() from any thread. broadcast() never waits for
// a client: it formats the event once and appends it to each client's bounded queue; an I/O
// thread writes it. A client whose writes stall for request_timeout_ms (it stopped reading) is
// disconnected and counted in clients_dropped.
class EventStream {
 public:
  ~EventStream();
  EventStream(const EventStream&) = delete;
  EventStream& operator=(const EventStream&) = delete;

  // Sends `data` as event `event` ("" = the default "message" event) to every connected client.
  // Newlines in data become several data: lines (the browser joins them back).
  void broadcast(std::string_view event, std::string_view data);
  // Like broadcast(), and also remembered: each client connecting later receives the latest
  // retained data of every retained event name first (e.g. the rig description, the skeleton).
  void retain(std::string_view event, std::string_view data);
  StreamCounters counters() const;

  struct State;  // internal (server.cpp)

 private:
  friend class HttpServer;
  explicit EventStream(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

struct ServerCounters {
  std::uint64_t requests = 0;              // requests answered by a route, a file or a stream
  std::uint64_t not_found = 0;             // 404
  std::uint64_t bad_requests = 0;          // other 4xx (400, 405, 413, 431, ...)
  std::uint64_t connections_open = 0;      // gauge, at most max_connections
  std::uint64_t connections_accepted = 0;  // accepted so far
  std::uint64_t connections_evicted = 0;   // closed unanswered to make room (overflow policy)
  std::uint64_t connections_refused = 0;   // 503 at once: no connection could be evicted
  std::uint64_t connections_shed =
      0;  // closed at accept: silent 20 ms after the handshake, bound reached
  std::uint64_t header_timeouts = 0;  // request head not whole within request_timeout_ms
  std::uint64_t body_timeouts = 0;    // request body not whole within body_timeout_ms
  std::uint64_t write_timeouts = 0;   // a response not written within its deadline
  std::uint64_t accept_errors = 0;    // accept() failed (e.g. out of file descriptors)
};

class HttpServer {
 public:
  // Nothing is bound until start().
  explicit HttpServer(HttpOptions options);
  ~HttpServer();  // stop()
  HttpServer(HttpServer&&) noexcept;
  HttpServer& operator=(HttpServer&&) noexcept;
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Routes and streams are fixed before start() (no locking when requests are dispatched).
  // `path` is matched exactly against the decoded request path, before static files.
  void get(std::string path, Handler handler);
  // The returned stream lives as long as this server (moving the server keeps it valid).
  EventStream& stream(std::string path, StreamOptions options = {});

  // Checks the options, binds and starts serving. Blocking: the bind only. Errors:
  // kInvalidInput for a bad listen address, static_dir that is not a folder, or inconsistent
  // limits; kUnavailable when the address cannot be bound (in use, not permitted, no such local
  // address); kInternal when called twice.
  Status start();
  // Closes the listening socket and every connection (stream clients included; a write to a
  // client is abandoned) and joins the I/O threads. Idempotent. Main/owning thread; never from
  // a handler.
  void stop();

  // The bound port after a successful start() (the real one when listen asked for port 0).
  int port() const;
  ServerCounters counters() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Splits "HOST:PORT" (IPv4 literal host, port 0-65535). Errors: kInvalidInput with a sentence
// naming `what` (e.g. "service.http.listen").
Result<std::pair<std::string, int>> parse_listen_address(const std::string& listen,
                                                         const std::string& what);

// The content type the static file server sends for a file name (by extension).
std::string_view content_type_for(std::string_view filename);

}  // namespace mvpd::http
