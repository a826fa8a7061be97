#include "mvpd/http/server.hpp"

#include <arpa/inet.h>
#include <civetweb.h>
#include <dlfcn.h>
#include <link.h>
#include <pthread.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <strings.h>
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <climits>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>

#include "static_files.hpp"

// Thread stacks for civetweb in processes with a large static TLS.
//
// Debian's libcivetweb1 is built with USE_STACK_SIZE=102400: every worker thread asks
// pthread_attr_setstacksize() for 100 KiB. glibc carves the static TLS of every library loaded at
// start out of that same stack (glibc bug 11787) and fails pthread_create() with EINVAL when it
// does not fit. The daemon loads OpenBLAS (60 KiB of TLS), glog (30 KiB), LibTorch and more:
// about 108 KiB, so civetweb could not start a single worker there ("Cannot create first worker
// thread"). This definition interposes glibc's for the process (the executable's symbol comes
// first in the dynamic lookup) and adds the static TLS size to the requested size, so a thread
// gets the usable stack its creator asked for -- what musl does. Calls are otherwise unchanged.
namespace {

std::size_t static_tls_bytes() {
  static const std::size_t bytes = [] {
    std::size_t sum = 0;
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void* data) {
          for (int i = 0; i < info->dlpi_phnum; ++i) {
            if (info->dlpi_phdr[i].p_type == PT_TLS) {
              const auto& h = info->dlpi_phdr[i];
              const std::size_t align = h.p_align > 0 ? h.p_align : 1;
              *static_cast<std::size_t*>(data) += (h.p_memsz + align - 1) / align * align;
            }
          }
          return 0;
        },
        &sum);
    return sum + 16384;  // glibc's surplus for later dlopen()s and the thread descriptor
  }();
  return bytes;
}

}  // namespace

extern "C" int pthread_attr_setstacksize(pthread_attr_t* attr, std::size_t size) {
  using Fn = int (*)(pthread_attr_t*, std::size_t);
  static const Fn real = reinterpret_cast<Fn>(::dlsym(RTLD_NEXT, "pthread_attr_setstacksize"));
  if (real == nullptr) return ENOSYS;
  return real(attr, size + static_tls_bytes());
}

namespace mvpd::http {
namespace {

// One formatted event, shared by every client queue it was appended to (written by several
// worker threads, freed by the last).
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

bool write_all(mg_connection* conn, const std::string& bytes) {
  // civetweb's mg_write gives up after request_timeout_ms without progress (or at mg_stop) and
  // then returns less than asked.
  return mg_write(conn, bytes.data(), bytes.size()) == static_cast<int>(bytes.size());
}

void send_response(mg_connection* conn, const Response& r) {
  mg_response_header_start(conn, r.status);
  mg_response_header_add(conn, "Content-Type", r.content_type.c_str(), -1);
  mg_response_header_add(conn, "Content-Length", std::to_string(r.body.size()).c_str(), -1);
  mg_response_header_add(conn, "X-Content-Type-Options", "nosniff", -1);
  bool cache_control = false;
  for (const auto& [name, value] : r.headers) {
    cache_control = cache_control || strcasecmp(name.c_str(), "Cache-Control") == 0;
    mg_response_header_add(conn, name.c_str(), value.c_str(), -1);
  }
  if (!cache_control) mg_response_header_add(conn, "Cache-Control", "no-store", -1);
  mg_response_header_send(conn);
  if (!r.body.empty()) mg_write(conn, r.body.data(), r.body.size());
}

Response plain(int status, const std::string& text) {
  Response r;
  r.status = status;
  r.body = text + "\n";
  return r;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// EventStream

struct EventStream::State {
  std::string path;
  StreamOptions options;

  mutable std::mutex mutex;
  std::condition_variable cv;  // an event was queued, or the stream closed
  struct Client {
    std::deque<Event> queue;  // at most options.queue_events
  };
  std::vector<Client*> clients;  // each lives on its worker thread's stack while connected
  std::vector<std::pair<std::string, Event>> retained;
  bool closed = false;
  StreamCounters counters;

  void enqueue_locked(const Event& e) {
    for (Client* c : clients) {
      if (c->queue.size() >= options.queue_events) {
        c->queue.pop_front();
        ++counters.events_dropped;
      }
      c->queue.push_back(e);
    }
  }
};

EventStream::EventStream(std::unique_ptr<State> state) : state_(std::move(state)) {}
EventStream::~EventStream() = default;

void EventStream::broadcast(std::string_view event, std::string_view data) {
  auto e = std::make_shared<const std::string>(format_event(event, data));
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    ++state_->counters.events_broadcast;
    state_->enqueue_locked(e);
  }
  state_->cv.notify_all();
}

void EventStream::retain(std::string_view event, std::string_view data) {
  auto e = std::make_shared<const std::string>(format_event(event, data));
  {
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
  state_->cv.notify_all();
}

StreamCounters EventStream::counters() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  StreamCounters c = state_->counters;
  c.clients = state_->clients.size();
  return c;
}

// ---------------------------------------------------------------------------------------------
// HttpServer

struct HttpServer::Impl {
  HttpOptions options;
  std::string root;  // canonical static_dir, "" when none
  std::map<std::string, Handler> routes;
  std::map<std::string, std::unique_ptr<EventStream>> streams;
  mg_context* ctx = nullptr;
  bool started = false;
  int port = 0;
  std::atomic<int> stream_clients{0};
  std::atomic<std::uint64_t> requests{0}, not_found{0}, bad_requests{0};

  int handle(mg_connection* conn);
  int serve_stream(mg_connection* conn, EventStream::State& s);
  int answer(mg_connection* conn, const Response& r) {
    if (r.status == 404) {
      ++not_found;
    } else if (r.status == 400 || r.status == 405) {
      ++bad_requests;
    } else {
      ++requests;
    }
    send_response(conn, r);
    return r.status;
  }
  void stop();
};

namespace {

HttpServer::Impl* impl_of(const mg_connection* conn) {
  return static_cast<HttpServer::Impl*>(mg_get_user_data(mg_get_context(conn)));
}

int on_begin_request(mg_connection* conn) {
  // No exception may unwind through civetweb's C frames.
  try {
    return impl_of(conn)->handle(conn);
  } catch (const std::exception& e) {
    spdlog::error("http: request failed: {}", e.what());
  } catch (...) {
    spdlog::error("http: request failed with an unknown exception");
  }
  send_response(conn, plain(500, "internal error"));
  return 500;
}

// civetweb answers requests it cannot parse itself (400, also for a request head larger than
// max_request_size in 1.15); counted here, answered by civetweb's default page.
int on_http_error(mg_connection* conn, int status, const char* /*message*/) {
  HttpServer::Impl* impl = impl_of(conn);
  if (impl != nullptr && status >= 400 && status < 500) ++impl->bad_requests;
  return 1;
}

int on_log_message(const mg_connection* /*conn*/, const char* message) {
  spdlog::debug("http (civetweb): {}", message);
  return 1;  // handled: civetweb prints nothing itself
}

}  // namespace

int HttpServer::Impl::handle(mg_connection* conn) {
  const mg_request_info* ri = mg_get_request_info(conn);
  if (ri == nullptr || ri->request_method == nullptr)
    return answer(conn, plain(400, "bad request"));
  if (std::strcmp(ri->request_method, "GET") != 0) {
    Response r = plain(405, "method not allowed: this server is read-only");
    r.headers.emplace_back("Allow", "GET");
    return answer(conn, r);
  }
  // With decode_url=no civetweb leaves local_uri_raw as sent (query already split off); it is
  // null for an absolute URI naming another host.
  if (ri->local_uri_raw == nullptr || ri->local_uri_raw[0] != '/') {
    return answer(conn, plain(400, "bad request target"));
  }
  const std::string raw = ri->local_uri_raw;
  std::string decoded(raw.size() + 1, '\0');
  const int n = mg_url_decode(raw.c_str(), static_cast<int>(raw.size()), decoded.data(),
                              static_cast<int>(decoded.size()), 0);
  if (n < 0 || std::strlen(decoded.c_str()) != static_cast<std::size_t>(n)) {
    return answer(conn, plain(400, "bad request target"));  // too long or an encoded NUL
  }
  decoded.resize(static_cast<std::size_t>(n));
  Request request;
  request.path = decoded;
  request.query = ri->query_string != nullptr ? ri->query_string : "";

  if (auto it = routes.find(request.path); it != routes.end()) {
    return answer(conn, it->second(request));
  }
  if (auto it = streams.find(request.path); it != streams.end()) {
    return serve_stream(conn, *it->second->state_);
  }
  if (root.empty()) return answer(conn, plain(404, "not found"));
  return answer(conn, detail::serve_static_file(root, request.path, options.max_file_bytes));
}

int HttpServer::Impl::serve_stream(mg_connection* conn, EventStream::State& s) {
  if (stream_clients.fetch_add(1) >= options.max_stream_clients) {
    stream_clients.fetch_sub(1);
    {
      std::lock_guard<std::mutex> lock(s.mutex);
      ++s.counters.clients_refused;
    }
    Response r = plain(503, "too many stream clients");
    r.headers.emplace_back("Retry-After", "5");
    send_response(conn, r);
    return 503;
  }
  EventStream::State::Client client;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    for (const auto& [name, e] : s.retained) client.queue.push_back(e);
    s.clients.push_back(&client);
    ++s.counters.clients_accepted;
  }
  ++requests;
  mg_response_header_start(conn, 200);
  mg_response_header_add(conn, "Content-Type", "text/event-stream; charset=utf-8", -1);
  mg_response_header_add(conn, "Cache-Control", "no-store", -1);
  mg_response_header_add(conn, "X-Content-Type-Options", "nosniff", -1);
  mg_response_header_add(conn, "X-Accel-Buffering", "no", -1);
  mg_response_header_send(conn);

  bool failed = !write_all(conn, "retry: 2000\n\n");  // browsers reconnect after 2 s
  std::deque<Event> batch;
  const auto keepalive = std::chrono::milliseconds(std::max(1, s.options.keepalive_ms));
  while (!failed) {
    {
      std::unique_lock<std::mutex> lock(s.mutex);
      s.cv.wait_for(lock, keepalive, [&] { return s.closed || !client.queue.empty(); });
      if (s.closed) break;
      batch.swap(client.queue);  // the writes below happen without the lock
    }
    if (batch.empty()) {
      failed = !write_all(conn, ": keepalive\n\n");
      continue;
    }
    for (const Event& e : batch) {
      if (!write_all(conn, *e)) {
        failed = true;
        break;
      }
    }
    batch.clear();
  }
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.clients.erase(std::find(s.clients.begin(), s.clients.end(), &client));
    if (failed) ++s.counters.clients_dropped;
  }
  stream_clients.fetch_sub(1);
  return 200;
}

void HttpServer::Impl::stop() {
  if (ctx == nullptr) return;
  for (auto& [path, stream] : streams) {
    {
      std::lock_guard<std::mutex> lock(stream->state_->mutex);
      stream->state_->closed = true;
    }
    stream->state_->cv.notify_all();
  }
  mg_stop(ctx);  // joins the master and worker threads
  ctx = nullptr;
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
      o.request_timeout_ms < 10 || o.max_request_bytes < 1024) {
    return make_error(ErrorCode::kInvalidInput,
                      "http: inconsistent limits (need max_connections >= 2, 0 <= "
                      "max_stream_clients < max_connections, accept_queue >= 1, "
                      "request_timeout_ms >= 10, max_request_bytes >= 1024)");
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
  static std::once_flag library_once;
  std::call_once(library_once, [] { mg_init_library(0); });

  const std::string ports = address.first + ":" + std::to_string(address.second);
  const std::string threads = std::to_string(o.max_connections);
  const std::string queue = std::to_string(o.accept_queue);
  const std::string timeout = std::to_string(o.request_timeout_ms);
  const std::string request_size = std::to_string(o.max_request_bytes);
  const char* config[] = {"listening_ports", ports.c_str(), "num_threads", threads.c_str(),
                          "connection_queue", queue.c_str(), "request_timeout_ms", timeout.c_str(),
                          "max_request_size", request_size.c_str(),
                          // One request per connection: no idle keep-alive connection can hold
                          // a worker.
                          "enable_keep_alive", "no",
                          // We decode the path ourselves, exactly once (server.cpp, handle()).
                          "decode_url", "no", "tcp_nodelay", "1", "enable_auth_domain_check", "no",
                          nullptr};
  mg_callbacks callbacks{};
  callbacks.begin_request = on_begin_request;
  callbacks.http_error = on_http_error;
  callbacks.log_message = on_log_message;
  mg_init_data init{};
  init.callbacks = &callbacks;
  init.user_data = &m;
  init.configuration_options = config;
  char text[256] = {0};
  mg_error_data error{};
  error.text = text;
  error.text_buffer_size = sizeof text;
  // civetweb's failures after our own checks above are about the socket (address in use, not
  // permitted, no such local address): kUnavailable.
  m.ctx = mg_start2(&init, &error);
  if (m.ctx == nullptr) {
    return make_error(ErrorCode::kUnavailable,
                      "http: cannot listen on " + o.listen + ": " +
                          (text[0] != 0 ? std::string(text) : std::string("civetweb failed")));
  }
  m.started = true;
  mg_server_port port{};
  if (mg_get_server_ports(m.ctx, 1, &port) != 1) {
    m.stop();
    return make_error(ErrorCode::kInternal, "http: civetweb reports no listening port");
  }
  m.port = port.port;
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
