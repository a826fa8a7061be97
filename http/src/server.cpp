#include "mvpd/http/server.hpp"

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <strings.h>
#include <algorithm>
#include <array>
#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http/error.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/read.hpp>
#include <boost/beast/http/status.hpp>
#include <boost/beast/http/string_body.hpp>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <limits>
#include <list>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "static_files.hpp"

namespace mvpd::http {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
using tcp = asio::ip::tcp;
using boost::system::error_code;
using Clock = std::chrono::steady_clock;

// One formatted event, shared by every client queue it was appended to (written for several
// clients, freed by the last).
using Event = std::shared_ptr<const std::string>;

std::string format_event(std::string_view event, std::string_view data) {
  std::string out;
  out.reserve(data.size() + event.size() + 16);
  if (!event.empty()) {
    out += "event: ";
    for (const char c : event) out += (c == '\n' || c == '\r') ? ' ' : c;
    out += '\n';
  }
  // Each line of data is one data: field; CR, LF and CRLF all end a line in SSE.
  std::size_t start = 0;
  while (true) {
    std::size_t end = data.find_first_of("\r\n", start);
    out += "data: ";
    out.append(data.substr(start, end == std::string_view::npos ? end : end - start));
    out += '\n';
    if (end == std::string_view::npos) break;
    if (data[end] == '\r' && end + 1 < data.size() && data[end + 1] == '\n') ++end;
    start = end + 1;
  }
  out += '\n';
  return out;
}

Response plain(int status, const std::string& text) {
  Response r;
  r.status = status;
  r.body = text + "\n";
  return r;
}

bool header_safe(const std::string& s) {
  return s.find_first_of("\r\n") == std::string::npos;
}

// Status line and headers. Every answer closes its connection (one request per connection: no
// idle keep-alive connection can hold a slot). A handler's header with CR or LF in it would
// split the response: it is left out and logged.
std::string response_head(const Response& r, std::size_t content_length) {
  std::string h = "HTTP/1.1 " + std::to_string(r.status) + " ";
  h += std::string(bhttp::obsolete_reason(bhttp::int_to_status(static_cast<unsigned>(r.status))));
  h += "\r\nContent-Type: ";
  h += header_safe(r.content_type) ? r.content_type : std::string("application/octet-stream");
  h += "\r\nContent-Length: " + std::to_string(content_length);
  h += "\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n";
  bool cache_control = false;
  for (const auto& [name, value] : r.headers) {
    if (name.empty() || !header_safe(name) || !header_safe(value) ||
        name.find(':') != std::string::npos) {
      spdlog::error("http: response header '{}' left out (CR, LF or ':' in it)", name);
      continue;
    }
    cache_control = cache_control || strcasecmp(name.c_str(), "Cache-Control") == 0;
    h += name + ": " + value + "\r\n";
  }
  if (!cache_control) h += "Cache-Control: no-store\r\n";
  h += "\r\n";
  return h;
}

// Percent-decodes a request path exactly once. A '%' without two hex digits stays as it is (the
// static file check refuses it); an encoded NUL fails.
bool decode_path(std::string_view raw, std::string& out) {
  const auto hex = [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return std::isdigit(u) ? c - '0' : std::tolower(u) - 'a' + 10;
  };
  out.clear();
  out.reserve(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] == '%' && i + 2 < raw.size() &&
        std::isxdigit(static_cast<unsigned char>(raw[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(raw[i + 2]))) {
      const char c = static_cast<char>(hex(raw[i + 1]) * 16 + hex(raw[i + 2]));
      if (c == '\0') return false;
      out += c;
      i += 2;
    } else {
      out += raw[i];
    }
  }
  return true;
}

// File descriptors the process may still open (its soft limit less those open now).
long free_file_descriptors() {
  rlimit rl{};
  if (::getrlimit(RLIMIT_NOFILE, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) return -1;
  long open = 0;
  if (DIR* d = ::opendir("/proc/self/fd")) {
    while (::readdir(d) != nullptr) ++open;
    ::closedir(d);
  }
  return static_cast<long>(rl.rlim_cur) - open;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// EventStream

namespace detail {

// One stream client's bounded queue and how to wake the connection that writes it.
struct StreamClient {
  std::deque<Event> queue;  // at most options.queue_events
  bool wake_pending = false;
  std::function<void()> wake;  // posts to the connection's strand; never runs user code
};

}  // namespace detail

struct EventStream::State {
  std::string path;
  StreamOptions options;

  mutable std::mutex mutex;
  std::vector<std::shared_ptr<detail::StreamClient>> clients;
  std::vector<std::pair<std::string, Event>> retained;
  // Set by stop() before the I/O context goes: nothing is posted to it afterwards.
  bool closed = false;
  StreamCounters counters;

  // Under `mutex`. The wake is a post to the client's strand, done while locked so that stop()
  // (which sets `closed` under the same lock) cannot destroy the I/O context in between; the
  // post only queues, it calls nothing back.
  void enqueue_locked(const Event& e) {
    if (closed) return;
    for (const auto& c : clients) {
      if (c->queue.size() >= options.queue_events) {
        c->queue.pop_front();
        ++counters.events_dropped;
      }
      c->queue.push_back(e);
      if (!c->wake_pending) {
        c->wake_pending = true;
        c->wake();
      }
    }
  }
};

EventStream::EventStream(std::unique_ptr<State> state) : state_(std::move(state)) {}
EventStream::~EventStream() = default;

void EventStream::broadcast(std::string_view event, std::string_view data) {
  auto e = std::make_shared<const std::string>(format_event(event, data));
  std::lock_guard<std::mutex> lock(state_->mutex);
  ++state_->counters.events_broadcast;
  state_->enqueue_locked(e);
}

void EventStream::retain(std::string_view event, std::string_view data) {
  auto e = std::make_shared<const std::string>(format_event(event, data));
  std::lock_guard<std::mutex> lock(state_->mutex);
  ++state_->counters.events_broadcast;
  bool replaced = false;
  for (auto& [name, value] : state_->retained) {
    if (name == event) {
      value = e;
      replaced = true;
    }
  }
  if (!replaced) state_->retained.emplace_back(std::string(event), e);
  state_->enqueue_locked(e);
}

StreamCounters EventStream::counters() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  StreamCounters c = state_->counters;
  c.clients = state_->clients.size();
  return c;
}

// ---------------------------------------------------------------------------------------------
// HttpServer

namespace {

struct Session;

// What a connection is doing; decides whether the overflow policy may evict it. Changed only
// under Impl::mutex.
enum class Phase {
  kHead,    // reading the request head (evictable)
  kBody,    // reading a small declared body (evictable)
  kBusy,    // handler running or response being written
  kStream,  // a Server-Sent Events client
  kLinger,  // answered; draining what the client still sends before closing (evictable)
  kClosed,  // closed or chosen for eviction
};

constexpr std::uint32_t kShedSilentMs = 20;

bool evictable(Phase p) {
  return p == Phase::kHead || p == Phase::kBody || p == Phase::kLinger;
}

}  // namespace

struct HttpServer::Impl {
  HttpOptions options;
  std::string root;  // canonical static_dir, "" when none
  std::map<std::string, Handler> routes;
  std::map<std::string, std::unique_ptr<EventStream>> streams;
  std::map<std::string, EventStream::State*> stream_states;
  bool started = false;
  int port = 0;
  int max_connections = 0;  // the effective bound (options', or lower for the fd limit)

  std::unique_ptr<asio::io_context> io;
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work;
  std::unique_ptr<tcp::acceptor> acceptor;
  std::unique_ptr<asio::steady_timer> accept_backoff;
  std::vector<std::thread> threads;

  // Open connections, oldest first (the eviction order).
  mutable std::mutex mutex;
  std::list<std::shared_ptr<Session>> sessions;
  bool stopping = false;

  std::atomic<int> stream_clients{0};
  std::atomic<std::uint64_t> requests{0}, not_found{0}, bad_requests{0};
  std::atomic<std::uint64_t> accepted{0}, evicted{0}, refused{0}, header_timeouts{0},
      body_timeouts{0}, write_timeouts{0}, accept_errors{0}, shed{0};

  void count_status(int status) {
    if (status == 404) {
      ++not_found;
    } else if (status >= 400 && status < 500) {
      ++bad_requests;
    } else {
      ++requests;
    }
  }
  void do_accept();
  void on_accept(const error_code& ec, tcp::socket socket);
  void admit(std::shared_ptr<Session> s, bool spoke);
  // Whether a new connection has sent anything (true, false), or nullopt when it is to be shed:
  // silent for kShedSilentMs since its handshake while the bound is reached.
  std::optional<bool> sort_out(int fd);
  // Sets a session's phase unless it was closed or chosen for eviction meanwhile (false then).
  bool set_phase(Session& s, Phase p);
  void unregister(Session& s);
  void stop();
};

namespace {

// One connection. All its handlers run on its own strand; the only state other threads touch
// is `phase` and `it` (under Impl::mutex) and the stream client (under the stream's mutex).
struct Session : std::enable_shared_from_this<Session> {
  Session(HttpServer::Impl& server, tcp::socket s)
      : server(server),
        socket(std::move(s)),
        deadline(socket.get_executor()),
        write_timer(socket.get_executor()),
        keepalive(socket.get_executor()),
        buffer(static_cast<std::size_t>(server.options.max_request_bytes) +
               server.options.max_body_bytes + 1024) {}

  HttpServer::Impl& server;
  tcp::socket socket;
  asio::steady_timer deadline;     // the current phase's deadline
  asio::steady_timer write_timer;  // a stream batch's write deadline
  asio::steady_timer keepalive;    // a stream's keep-alive tick
  beast::flat_buffer buffer;       // bounded: head + body + one read's slack
  std::optional<bhttp::request_parser<bhttp::string_body>> parser;
  std::uint64_t deadline_generation = 0;
  bool closed = false;
  bool head_only = false;
  std::string out;
  std::array<char, 4096> sink{};
  std::size_t drained = 0;

  // Guarded by Impl::mutex.
  Phase phase = Phase::kHead;
  bool registered = false;
  bool spoke = false;  // bytes were waiting at the accept (or at an eviction's look)
  int fd = -1;         // the socket's descriptor at the accept
  std::list<std::shared_ptr<Session>>::iterator it;

  // Stream client state (strand only, but `client` under the stream's mutex).
  EventStream::State* stream = nullptr;
  std::shared_ptr<detail::StreamClient> client;
  bool stream_slot = false;  // holds one of max_stream_clients
  bool writing = false;
  bool dropped = false;
  bool keepalive_due = false;
  std::uint64_t write_generation = 0;
  std::deque<Event> batch;
  Clock::time_point last_write{};

  const HttpOptions& o() const { return server.options; }

  // Arms the phase deadline; `on_expiry` runs on the strand unless the deadline was re-armed or
  // the session closed meanwhile.
  template <typename F>
  void arm(std::chrono::milliseconds after, F on_expiry) {
    const std::uint64_t generation = ++deadline_generation;
    deadline.expires_after(after);
    deadline.async_wait([self = shared_from_this(), generation, on_expiry](const error_code& ec) {
      if (ec || self->closed || generation != self->deadline_generation) return;
      on_expiry(*self);
    });
  }

  void start() {
    parser.emplace();
    parser->header_limit(static_cast<std::uint32_t>(o().max_request_bytes));
    // Bodies are judged on the declared size once the head is in (405 or 413 before reading).
    // Not boost::none: Beast 1.74 compares the length with the optional, and none then
    // refuses every declared body.
    parser->body_limit(std::numeric_limits<std::uint64_t>::max());
    arm(std::chrono::milliseconds(o().request_timeout_ms), [](Session& s) {
      ++s.server.header_timeouts;
      s.close();
    });
    bhttp::async_read_header(
        socket, buffer, *parser,
        [self = shared_from_this()](const error_code& ec, std::size_t) { self->on_head(ec); });
  }

  void on_head(const error_code& ec) {
    if (closed) return;
    if (ec) {
      if (ec == bhttp::error::header_limit || ec == bhttp::error::buffer_overflow) {
        if (set_phase(Phase::kBusy)) respond(plain(431, "request head too large"));
      } else if (ec == bhttp::error::end_of_stream || ec == bhttp::error::partial_message ||
                 ec == asio::error::eof || ec.category() == asio::error::get_system_category()) {
        close();  // the client went away (or was cut off)
      } else {
        spdlog::debug("http: bad request: {}", ec.message());
        if (set_phase(Phase::kBusy)) respond(plain(400, "bad request: " + ec.message()));
      }
      return;
    }
    const auto& req = parser->get();
    const auto method = req.method();
    if (method != bhttp::verb::get && method != bhttp::verb::head) {
      if (!set_phase(Phase::kBusy)) return;
      Response r = plain(405, "method not allowed: this server is read-only");
      r.headers.emplace_back("Allow", "GET, HEAD");
      respond(r);
      return;
    }
    head_only = method == bhttp::verb::head;
    const auto declared = parser->content_length();
    if (parser->chunked() || (declared && *declared > o().max_body_bytes)) {
      if (!set_phase(Phase::kBusy)) return;
      respond(plain(413, "request body too large: this server takes at most " +
                             std::to_string(o().max_body_bytes) + " bytes"));
      return;
    }
    if (!parser->is_done()) {
      if (!set_phase(Phase::kBody)) return;
      parser->body_limit(o().max_body_bytes);
      arm(std::chrono::milliseconds(o().body_timeout_ms), [](Session& s) {
        ++s.server.body_timeouts;
        s.close();
      });
      bhttp::async_read(
          socket, buffer, *parser,
          [self = shared_from_this()](const error_code& e, std::size_t) { self->on_body(e); });
      return;
    }
    if (set_phase(Phase::kBusy)) dispatch();
  }

  void on_body(const error_code& ec) {
    if (closed) return;
    if (ec) {
      close();
      return;
    }
    if (set_phase(Phase::kBusy)) dispatch();
  }

  void dispatch() {
    const std::string_view target(parser->get().target().data(), parser->get().target().size());
    // Origin form only: an absolute URI (another host) or '*' is not ours to serve.
    if (target.empty() || target[0] != '/') {
      respond(plain(400, "bad request target"));
      return;
    }
    const std::size_t q = target.find('?');
    Request request;
    if (!decode_path(target.substr(0, q), request.path)) {
      respond(plain(400, "bad request target"));
      return;
    }
    if (q != std::string_view::npos) request.query = std::string(target.substr(q + 1));

    if (auto r = server.routes.find(request.path); r != server.routes.end()) {
      Response answer;
      try {
        answer = r->second(request);
      } catch (const std::exception& e) {
        spdlog::error("http: GET {} failed: {}", request.path, e.what());
        answer = plain(500, "internal error");
      } catch (...) {
        spdlog::error("http: GET {} failed with an unknown exception", request.path);
        answer = plain(500, "internal error");
      }
      respond(answer);
      return;
    }
    if (auto st = server.stream_states.find(request.path); st != server.stream_states.end()) {
      start_stream(*st->second);
      return;
    }
    if (server.root.empty()) {
      respond(plain(404, "not found"));
      return;
    }
    respond(detail::serve_static_file(server.root, request.path, o().max_file_bytes));
  }

  void respond(const Response& r) {
    server.count_status(r.status);
    out = response_head(r, r.body.size());
    if (!head_only) out += r.body;
    write_out();
  }

  // Writes `out`, then lingers. The deadline grows with the size: request_timeout_ms per
  // started MiB, so a large file to a slow but reading client completes, a stalled one does not.
  void write_out() {
    no_delay();
    const auto mib = static_cast<long>(out.size() >> 20) + 1;
    arm(std::chrono::milliseconds(o().request_timeout_ms) * mib, [](Session& s) {
      ++s.server.write_timeouts;
      s.close();
    });
    asio::async_write(socket, asio::buffer(out),
                      [self = shared_from_this()](const error_code& ec, std::size_t) {
                        if (self->closed) return;
                        if (ec) {
                          self->close();
                          return;
                        }
                        self->linger();
                      });
  }

  // After the answer: half-close, then read and discard what the client still sends for a
  // short bounded time, so that closing with unread data (a request body we refused) does not
  // reset the connection before the client has read the answer.
  void linger() {
    out.clear();
    out.shrink_to_fit();
    error_code ignored;
    socket.shutdown(tcp::socket::shutdown_send, ignored);
    if (!set_phase(Phase::kLinger)) return;
    arm(std::chrono::milliseconds(std::min(o().request_timeout_ms, 1000)),
        [](Session& s) { s.close(); });
    drain();
  }

  void drain() {
    socket.async_read_some(asio::buffer(sink),
                           [self = shared_from_this()](const error_code& ec, std::size_t n) {
                             if (self->closed) return;
                             self->drained += n;
                             if (ec || self->drained > (1u << 20)) {
                               self->close();
                               return;
                             }
                             self->drain();
                           });
  }

  // --- Server-Sent Events

  void start_stream(EventStream::State& s) {
    if (server.stream_clients.fetch_add(1) >= o().max_stream_clients) {
      server.stream_clients.fetch_sub(1);
      {
        std::lock_guard<std::mutex> lock(s.mutex);
        ++s.counters.clients_refused;
      }
      Response r = plain(503, "too many stream clients");
      r.headers.emplace_back("Retry-After", "5");
      respond(r);
      return;
    }
    stream_slot = true;
    ++server.requests;
    std::string head =
        "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream; charset=utf-8\r\n"
        "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nX-Accel-Buffering: no\r\n"
        "Connection: close\r\n\r\n";
    if (head_only) {
      release_stream_slot();
      out = std::move(head);
      write_out();
      return;
    }
    if (!set_phase(Phase::kStream)) return;
    deadline.cancel();
    ++deadline_generation;
    stream = &s;
    client = std::make_shared<detail::StreamClient>();
    std::weak_ptr<Session> weak = shared_from_this();
    client->wake = [weak, ex = socket.get_executor()] {
      asio::post(ex, [weak] {
        if (auto self = weak.lock()) self->pump();
      });
    };
    batch.push_back(std::make_shared<const std::string>(std::move(head) +
                                                        "retry: 2000\n\n"));  // reconnect in 2 s
    {
      std::lock_guard<std::mutex> lock(s.mutex);
      if (s.closed) {
        release_stream_slot();
        close();
        return;
      }
      for (const auto& [name, e] : s.retained) client->queue.push_back(e);
      s.clients.push_back(client);
      ++s.counters.clients_accepted;
    }
    no_delay();
    watch_peer();
    tick();
    pump();
  }

  // A stream client sends nothing after its request: a read that completes means it closed
  // (or sent junk, ignored). Frees its slot at once instead of at the next failed write.
  void watch_peer() {
    socket.async_read_some(asio::buffer(sink),
                           [self = shared_from_this()](const error_code& ec, std::size_t) {
                             if (self->closed) return;
                             if (ec) {
                               self->close();
                               return;
                             }
                             self->watch_peer();
                           });
  }

  void tick() {
    const auto period = std::chrono::milliseconds(std::max(1, stream->options.keepalive_ms));
    keepalive.expires_after(period);
    keepalive.async_wait([self = shared_from_this(), period](const error_code& ec) {
      if (ec || self->closed) return;
      if (!self->writing && Clock::now() - self->last_write >= period) {
        self->keepalive_due = true;
        self->pump();
      }
      self->tick();
    });
  }

  void pump() {
    if (closed || writing || stream == nullptr) return;
    {
      std::lock_guard<std::mutex> lock(stream->mutex);
      for (auto& e : client->queue) batch.push_back(std::move(e));
      client->queue.clear();
      client->wake_pending = false;
    }
    if (batch.empty() && keepalive_due) {
      static const Event kKeepalive = std::make_shared<const std::string>(": keepalive\n\n");
      batch.push_back(kKeepalive);
    }
    keepalive_due = false;
    if (batch.empty()) return;
    std::vector<asio::const_buffer> buffers;
    buffers.reserve(batch.size());
    for (const Event& e : batch) buffers.emplace_back(asio::buffer(*e));
    writing = true;
    const std::uint64_t generation = ++write_generation;
    write_timer.expires_after(std::chrono::milliseconds(o().request_timeout_ms));
    write_timer.async_wait([self = shared_from_this(), generation](const error_code& ec) {
      if (ec || self->closed || !self->writing || generation != self->write_generation) return;
      self->dropped = true;  // stopped reading: its writes ran past request_timeout_ms
      self->close();
    });
    asio::async_write(socket, buffers,
                      [self = shared_from_this()](const error_code& ec, std::size_t) {
                        self->writing = false;
                        self->write_timer.cancel();
                        self->batch.clear();
                        if (self->closed) return;
                        if (ec) {
                          self->dropped = true;
                          self->close();
                          return;
                        }
                        self->last_write = Clock::now();
                        self->pump();
                      });
  }

  // Small writes (stream events, a last short answer) go out at once. Set only once there is
  // something to write: a flood's connections never need the system call.
  void no_delay() {
    error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
  }

  void release_stream_slot() {
    if (stream_slot) server.stream_clients.fetch_sub(1);
    stream_slot = false;
  }

  bool set_phase(Phase p) { return server.set_phase(*this, p); }

  void close() {
    if (closed) return;
    closed = true;
    error_code ignored;
    deadline.cancel();
    write_timer.cancel();
    keepalive.cancel();
    socket.close(ignored);
    if (stream != nullptr) {
      std::lock_guard<std::mutex> lock(stream->mutex);
      auto& c = stream->clients;
      c.erase(std::remove(c.begin(), c.end(), client), c.end());
      if (dropped) ++stream->counters.clients_dropped;
    }
    release_stream_slot();
    server.unregister(*this);
  }
};

}  // namespace

bool HttpServer::Impl::set_phase(Session& s, Phase p) {
  std::lock_guard<std::mutex> lock(mutex);
  if (s.phase == Phase::kClosed) return false;
  s.phase = p;
  return true;
}

void HttpServer::Impl::unregister(Session& s) {
  std::shared_ptr<Session> last;  // released after the lock: it may be the last reference
  std::lock_guard<std::mutex> lock(mutex);
  s.phase = Phase::kClosed;
  if (!s.registered) return;
  s.registered = false;
  last = std::move(*s.it);
  sessions.erase(s.it);
}

void HttpServer::Impl::do_accept() {
  acceptor->async_accept(asio::make_strand(*io), [this](const error_code& ec, tcp::socket s) {
    on_accept(ec, std::move(s));
  });
}

void HttpServer::Impl::on_accept(const error_code& ec, tcp::socket socket) {
  if (ec == asio::error::operation_aborted || !acceptor->is_open()) return;
  if (ec) {
    // Out of file descriptors (or kernel memory): the connection waits in the backlog. Accepting
    // again at once would spin on the same error; a short pause lets connections close.
    if (ec == asio::error::no_descriptors || ec.value() == ENFILE ||
        ec == asio::error::no_buffer_space || ec == asio::error::no_memory) {
      if (accept_errors++ % 1000 == 0)
        spdlog::warn("http: accept failed: {} (connections wait in the backlog)", ec.message());
      accept_backoff->expires_after(std::chrono::milliseconds(50));
      accept_backoff->async_wait([this](const error_code& e) {
        if (!e) do_accept();
      });
      return;
    }
    ++accept_errors;  // e.g. the client reset before the accept: nothing to keep
    do_accept();
    return;
  }
  ++accepted;
  const int first = socket.native_handle();
  if (const auto spoke = sort_out(first)) {
    admit(std::make_shared<Session>(*this, std::move(socket)), *spoke);
  } else {
    error_code ignored;
    socket.close(ignored);
  }
  // Take what else the backlog holds now in one go (the listening socket is non-blocking):
  // under a flood a probe waits behind every connection queued before it, and one asynchronous
  // round trip per connection is the slower way to get there. Plain accept4(): a connection that
  // is shed then never costs a registration with the reactor.
  for (int i = 0; i < 32; ++i) {
    const int fd = ::accept4(acceptor->native_handle(), nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) break;  // EAGAIN: the backlog is empty; errors show up in the next async accept
    ++accepted;
    const auto spoke = sort_out(fd);
    if (!spoke) {
      ::close(fd);
      continue;
    }
    tcp::socket next(asio::make_strand(*io));
    error_code e;
    next.assign(tcp::v4(), fd, e);
    if (e) {
      ::close(fd);
      continue;
    }
    admit(std::make_shared<Session>(*this, std::move(next)), *spoke);
  }
  do_accept();
}

std::optional<bool> HttpServer::Impl::sort_out(int fd) {
  // Whether the client has sent anything yet: a flood's connections are silent, a probe's
  // request is usually in the socket before the accept.
  int pending = 0;
  const bool spoke = ::ioctl(fd, FIONREAD, &pending) == 0 && pending > 0;
  if (spoke) return true;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (sessions.size() < static_cast<std::size_t>(max_connections)) return false;
  }
  // At the bound, a connection still silent long after its handshake (it waited in a deep
  // backlog: a flood) is closed at once instead of getting a session that the next silent one
  // evicts; HTTP clients speak first and at once. The kernel's "last data received" is the
  // handshake for a connection that sent nothing.
  tcp_info info{};
  socklen_t len = sizeof info;
  if (::getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &len) == 0 &&
      info.tcpi_last_data_recv >= kShedSilentMs) {
    ++shed;
    return std::nullopt;
  }
  return false;
}

void HttpServer::Impl::admit(std::shared_ptr<Session> s, bool spoke) {
  // Silent connections are evicted first, so a burst of silent connections cannot push out a
  // request that is already here.
  std::shared_ptr<Session> victim;
  bool refuse = false;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (stopping) {
      refuse = true;
    } else if (sessions.size() >= static_cast<std::size_t>(max_connections)) {
      // Oldest first: an answered connection (it costs nobody anything), else a silent one,
      // else any still unanswered one. A silent one is looked at again first: a client whose
      // request came just after its accept has spoken by now. (`fd` may be closed and reused
      // meanwhile: a wrong reading only changes which connection goes.)
      auto pick = std::find_if(sessions.begin(), sessions.end(),
                               [](const auto& c) { return c->phase == Phase::kLinger; });
      if (pick == sessions.end())
        pick = std::find_if(sessions.begin(), sessions.end(), [](const auto& c) {
          if (c->phase != Phase::kHead || c->spoke) return false;
          int waiting = 0;
          c->spoke = ::ioctl(c->fd, FIONREAD, &waiting) == 0 && waiting > 0;
          return !c->spoke;
        });
      if (pick == sessions.end()) {
        pick = std::find_if(sessions.begin(), sessions.end(),
                            [](const auto& c) { return evictable(c->phase); });
      }
      if (pick != sessions.end()) {
        victim = *pick;
        victim->phase = Phase::kClosed;
        victim->registered = false;
        sessions.erase(pick);
      }
      refuse = !victim;
    }
    if (!refuse) {
      sessions.push_back(s);
      s->it = std::prev(sessions.end());
      s->registered = true;
      s->phase = Phase::kHead;
      s->spoke = spoke;
      s->fd = s->socket.native_handle();
    }
  }
  if (victim) {
    ++evicted;
    asio::post(victim->socket.get_executor(), [victim] { victim->close(); });
  }
  if (refuse) {
    if (!stopping) ++refused;
    // Best effort, never blocking: the client learns why before the close.
    static constexpr char kBusy[] =
        "HTTP/1.1 503 Service Unavailable\r\nContent-Type: text/plain; charset=utf-8\r\n"
        "Content-Length: 15\r\nRetry-After: 1\r\nConnection: close\r\n\r\ntoo many conns\n";
    (void)::send(s->socket.native_handle(), kBusy, sizeof kBusy - 1, MSG_DONTWAIT | MSG_NOSIGNAL);
    error_code ignored;
    s->socket.close(ignored);
    return;
  }
  asio::post(s->socket.get_executor(), [s] { s->start(); });
}

void HttpServer::Impl::stop() {
  if (!started || !io) return;
  for (auto& [path, state] : stream_states) {
    std::lock_guard<std::mutex> lock(state->mutex);
    state->closed = true;
  }
  std::list<std::shared_ptr<Session>> open;
  {
    std::lock_guard<std::mutex> lock(mutex);
    stopping = true;
    open = sessions;
  }
  asio::post(acceptor->get_executor(), [this] {
    error_code ignored;
    acceptor->close(ignored);
    accept_backoff->cancel();
  });
  for (auto& s : open) asio::post(s->socket.get_executor(), [s] { s->close(); });
  open.clear();
  // Every operation is now aborted or ends at its deadline: run() returns once they are done.
  work.reset();
  for (auto& t : threads) t.join();
  threads.clear();
  {
    std::lock_guard<std::mutex> lock(mutex);
    open.swap(sessions);
  }
  open.clear();
  acceptor.reset();
  accept_backoff.reset();
  io.reset();
  for (auto& [path, state] : stream_states) {
    std::lock_guard<std::mutex> lock(state->mutex);
    state->clients.clear();
  }
}

HttpServer::HttpServer(HttpOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
}

HttpServer::~HttpServer() {
  stop();
}

HttpServer::HttpServer(HttpServer&&) noexcept = default;

HttpServer& HttpServer::operator=(HttpServer&& other) noexcept {
  if (this != &other) {
    stop();
    impl_ = std::move(other.impl_);
  }
  return *this;
}

void HttpServer::get(std::string path, Handler handler) {
  impl_->routes[std::move(path)] = std::move(handler);
}

EventStream& HttpServer::stream(std::string path, StreamOptions options) {
  auto state = std::make_unique<EventStream::State>();
  state->path = path;
  state->options = options;
  if (state->options.queue_events == 0) state->options.queue_events = 1;
  EventStream::State* raw = state.get();
  impl_->stream_states[path] = raw;
  auto& slot = impl_->streams[std::move(path)];
  slot.reset(new EventStream(std::move(state)));
  return *slot;
}

Result<std::pair<std::string, int>> parse_listen_address(const std::string& listen,
                                                         const std::string& what) {
  const auto bad = [&] {
    return make_error(ErrorCode::kInvalidInput,
                      what + ": '" + listen +
                          "' is not HOST:PORT with an IPv4 address and a port 0-65535 (e.g. "
                          "127.0.0.1:9464)");
  };
  const std::size_t colon = listen.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= listen.size()) return bad();
  const std::string host = listen.substr(0, colon);
  const std::string port_text = listen.substr(colon + 1);
  in_addr addr{};
  if (::inet_pton(AF_INET, host.c_str(), &addr) != 1) return bad();
  if (port_text.size() > 5 ||
      !std::all_of(port_text.begin(), port_text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return bad();
  const int port = std::atoi(port_text.c_str());
  if (port > 65535) return bad();
  return std::make_pair(host, port);
}

Status HttpServer::start() {
  Impl& m = *impl_;
  if (m.started) return make_error(ErrorCode::kInternal, "the HTTP server was already started");
  const HttpOptions& o = m.options;
  MVPD_ASSIGN_OR_RETURN(auto address, parse_listen_address(o.listen, "http listen address"));
  if (o.max_connections < 2 || o.max_stream_clients < 0 ||
      o.max_stream_clients >= o.max_connections || o.accept_queue < 1 ||
      o.request_timeout_ms < 10 || o.body_timeout_ms < 10 || o.max_request_bytes < 1024 ||
      o.io_threads < 1 || o.io_threads > 64) {
    return make_error(ErrorCode::kInvalidInput,
                      "http: inconsistent limits (need max_connections >= 2, 0 <= "
                      "max_stream_clients < max_connections, accept_queue >= 1, "
                      "request_timeout_ms >= 10, body_timeout_ms >= 10, max_request_bytes >= "
                      "1024, io_threads 1..64)");
  }
  if (!o.static_dir.empty()) {
    std::unique_ptr<char, decltype(&std::free)> real(::realpath(o.static_dir.c_str(), nullptr),
                                                     &std::free);
    struct stat st {};
    if (!real || ::stat(real.get(), &st) != 0 || !S_ISDIR(st.st_mode)) {
      return make_error(ErrorCode::kInvalidInput,
                        "http: static folder '" + o.static_dir + "' is not a folder");
    }
    m.root = real.get();
    if (m.root == "/") {
      return make_error(ErrorCode::kInvalidInput,
                        "http: refusing to serve the whole file system as static files");
    }
  }
  // Each connection costs one descriptor: keep at least half of what is left to the rest of the
  // process (cameras, DDS, files), so a flood cannot starve it.
  m.max_connections = o.max_connections;
  if (const long free_fds = free_file_descriptors(); free_fds >= 0) {
    const long share = std::max(2L, free_fds / 2);
    if (share < m.max_connections) {
      spdlog::warn(
          "http: {} connections at most (not {}): the file descriptor limit leaves {} free", share,
          m.max_connections, free_fds);
      m.max_connections = static_cast<int>(share);
    }
  }

  m.io = std::make_unique<asio::io_context>(o.io_threads);
  // The acceptor's handlers and stop()'s close run on one strand (an acceptor is not
  // thread-safe; the accept completions run on any I/O thread otherwise).
  m.acceptor = std::make_unique<tcp::acceptor>(asio::make_strand(*m.io));
  m.accept_backoff = std::make_unique<asio::steady_timer>(m.acceptor->get_executor());
  error_code ec;
  const tcp::endpoint endpoint(asio::ip::make_address_v4(address.first, ec),
                               static_cast<unsigned short>(address.second));
  if (!ec) m.acceptor->open(endpoint.protocol(), ec);
  if (!ec) m.acceptor->set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) m.acceptor->bind(endpoint, ec);
  if (!ec) m.acceptor->listen(o.accept_queue, ec);
  if (ec) {
    const std::string why = ec.message();
    m.acceptor.reset();
    m.accept_backoff.reset();
    m.io.reset();
    // After our own checks above, what fails is the socket (in use, not permitted, no such
    // local address).
    return make_error(ErrorCode::kUnavailable, "http: cannot listen on " + o.listen + ": " + why);
  }
  if (!ec) m.acceptor->non_blocking(true, ec);  // for the batched accepts (on_accept)
  if (ec) {
    m.acceptor.reset();
    m.accept_backoff.reset();
    m.io.reset();
    return make_error(ErrorCode::kUnavailable,
                      "http: cannot listen on " + o.listen + ": " + ec.message());
  }
  m.port = m.acceptor->local_endpoint().port();
  m.work.emplace(m.io->get_executor());
  m.started = true;
  m.do_accept();
  try {
    for (int i = 0; i < o.io_threads; ++i) {
      m.threads.emplace_back([&m, i] {
        const std::string name = "http-io-" + std::to_string(i);
        ::pthread_setname_np(::pthread_self(), name.c_str());
        // A handler that throws past its own catch (allocation failure) must not end the
        // thread: the context keeps running the other connections.
        while (true) {
          try {
            m.io->run();
            return;
          } catch (const std::exception& e) {
            spdlog::error("http: I/O thread: {}", e.what());
          }
        }
      });
    }
  } catch (const std::system_error& e) {
    m.stop();
    return make_error(ErrorCode::kResourceExhausted,
                      std::string("http: cannot start an I/O thread: ") + e.what());
  }
  return {};
}

void HttpServer::stop() {
  if (impl_) impl_->stop();
}

int HttpServer::port() const {
  return impl_ ? impl_->port : 0;
}

ServerCounters HttpServer::counters() const {
  ServerCounters c;
  if (!impl_) return c;
  c.requests = impl_->requests.load();
  c.not_found = impl_->not_found.load();
  c.bad_requests = impl_->bad_requests.load();
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    c.connections_open = impl_->sessions.size();
  }
  c.connections_accepted = impl_->accepted.load();
  c.connections_evicted = impl_->evicted.load();
  c.connections_refused = impl_->refused.load();
  c.connections_shed = impl_->shed.load();
  c.header_timeouts = impl_->header_timeouts.load();
  c.body_timeouts = impl_->body_timeouts.load();
  c.write_timeouts = impl_->write_timeouts.load();
  c.accept_errors = impl_->accept_errors.load();
  return c;
}

std::string_view content_type_for(std::string_view filename) {
  const std::size_t dot = filename.rfind('.');
  const std::size_t slash = filename.rfind('/');
  if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash))
    return "application/octet-stream";
  std::string ext(filename.substr(dot + 1));
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  static const std::map<std::string, std::string_view> kTypes = {
      {"html", "text/html; charset=utf-8"},
      {"htm", "text/html; charset=utf-8"},
      {"js", "text/javascript; charset=utf-8"},
      {"mjs", "text/javascript; charset=utf-8"},
      {"css", "text/css; charset=utf-8"},
      {"png", "image/png"},
      {"jpg", "image/jpeg"},
      {"jpeg", "image/jpeg"},
      {"svg", "image/svg+xml"},
      {"ico", "image/x-icon"},
      {"json", "application/json"},
      {"map", "application/json"},
      {"txt", "text/plain; charset=utf-8"},
      {"wasm", "application/wasm"},
  };
  const auto it = kTypes.find(ext);
  return it == kTypes.end() ? std::string_view("application/octet-stream") : it->second;
}

}  // namespace mvpd::http
