// mvpd::http::HttpServer over real loopback sockets (inside scripts/test.sh's namespace): routes,
// read-only methods, static files and every traversal variant we know, request limits
// (oversized head, malformed request, slow and many clients) and Server-Sent Events streams.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>
#include <tuple>
#include <vector>

#include "mvpd/http/server.hpp"
#include "mvpd_test/http_client.hpp"
#include "mvpd_test/process.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using mvpd::http::HttpOptions;
using mvpd::http::HttpServer;
using mvpd::http::Request;
using mvpd::http::Response;
using mvpd_test::http_get;
using mvpd_test::RawConnection;

const std::string kSecret = "TOP-SECRET-OUTSIDE-THE-ASSET-FOLDER";

// tmp/assets is the asset folder; tmp/secret.txt and tmp/outside/ lie beside it.
class HttpServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    assets_ = dir_.path() / "assets";
    fs::create_directories(assets_ / "sub");
    fs::create_directories(dir_.path() / "outside");
    write(assets_ / "index.html", "<html>index</html>");
    write(assets_ / "app.js", "console.log(1);");
    write(assets_ / "style.css", "body{}");
    write(assets_ / "data.json", "{}");
    write(assets_ / "icon.svg", "<svg/>");
    write(assets_ / "app.js.map", "{\"version\":3}");
    write(assets_ / "img.png", std::string("\x89PNG\r\n\x1a\n", 8));
    write(assets_ / "sub" / "nested.js", "nested");
    write(dir_.path() / "secret.txt", kSecret);
    write(dir_.path() / "outside" / "secret.txt", kSecret);
    fs::create_symlink(assets_ / "app.js", assets_ / "alias.js");                // stays inside
    fs::create_symlink(dir_.path() / "secret.txt", assets_ / "link-out.txt");    // leads out
    fs::create_directory_symlink(dir_.path() / "outside", assets_ / "dir-out");  // leads out
    ::mkfifo((assets_ / "fifo.js").c_str(), 0600);
  }

  static void write(const fs::path& p, const std::string& content) {
    std::ofstream(p, std::ios::binary) << content;
  }

  HttpServer start(HttpOptions o = {}) {
    if (o.static_dir.empty()) o.static_dir = assets_.string();
    HttpServer server(o);
    server.get("/hello", [](const Request& r) {
      return Response{200, "text/plain; charset=utf-8", "hello " + r.query, {}};
    });
    server.get("/throws", [](const Request&) -> Response { throw std::runtime_error("boom"); });
    auto s = server.start();
    EXPECT_TRUE(s.ok()) << s.error().message;
    EXPECT_GT(server.port(), 0);
    return server;
  }

  // Sends a raw request and reads the whole answer (the server closes after each request).
  struct Answer {
    int code = 0;
    std::string received;
    int status() const { return code; }
  };
  static Answer exchange(int port, const std::string& bytes) {
    RawConnection c(port);
    EXPECT_TRUE(c.connected());
    c.send(bytes);
    c.read(5s);
    return Answer{c.status(), c.received};
  }

  mvpd_test::TempDir dir_;
  fs::path assets_;
};

// Routes answer with their status, type and body; the query string reaches the handler; an
// unknown path is 404 and a throwing handler 500, and the server keeps serving. Catches broken
// dispatch and an exception escaping into the I/O threads.
TEST_F(HttpServerTest, RoutesNotFoundAndHandlerErrors) {
  HttpServer server = start();
  auto r = http_get(server.port(), "/hello?x=1");
  EXPECT_EQ(r.status, 200) << r.error;
  EXPECT_EQ(r.body, "hello x=1");
  EXPECT_EQ(r.content_type, "text/plain; charset=utf-8");
  EXPECT_EQ(http_get(server.port(), "/nope").status, 404);
  EXPECT_EQ(http_get(server.port(), "/throws").status, 500);
  EXPECT_EQ(http_get(server.port(), "/hello").status, 200);
  EXPECT_GE(server.counters().not_found, 1u);
}

// Read-only: every method but GET and HEAD is refused with 405 and Allow: GET, HEAD, and nothing
// is written. Catches a route or file reachable by POST/PUT/DELETE.
TEST_F(HttpServerTest, EveryMethodButGetAndHeadIs405) {
  HttpServer server = start();
  for (const std::string method : {"POST", "PUT", "DELETE", "PATCH", "OPTIONS", "CONNECT"}) {
    for (const std::string target : {"/hello", "/index.html", "/new.txt"}) {
      auto c = exchange(server.port(), method + " " + target +
                                           " HTTP/1.1\r\nHost: x\r\nContent-Length: 3\r\n\r\nabc");
      EXPECT_EQ(c.status(), 405) << method << " " << target << ": " << c.received;
      EXPECT_NE(c.received.find("Allow: GET, HEAD"), std::string::npos) << c.received;
    }
  }
  EXPECT_FALSE(fs::exists(assets_ / "new.txt"));
}

// HEAD of a GET route, a static file or a stream answers what GET would (status, type, length)
// with no body; HEAD of an unknown path is 404. Catches HEAD refused with 405 (probes and
// caches use it) and a body sent after a HEAD's headers.
TEST_F(HttpServerTest, HeadAnswersLikeGetWithoutBody) {
  HttpServer server(HttpOptions{});
  server.get("/hello", [](const Request&) {
    return Response{200, "text/plain; charset=utf-8", "hello world", {}};
  });
  server.stream("/events");
  ASSERT_TRUE(server.start().ok());
  for (const auto& [target, type, length] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"/hello", "text/plain; charset=utf-8", "11"}}) {
    auto c = exchange(server.port(), "HEAD " + target + " HTTP/1.1\r\nHost: x\r\n\r\n");
    EXPECT_EQ(c.status(), 200) << c.received;
    EXPECT_NE(c.received.find("Content-Type: " + type + "\r\n"), std::string::npos) << c.received;
    EXPECT_NE(c.received.find("Content-Length: " + length + "\r\n"), std::string::npos)
        << c.received;
    EXPECT_EQ(c.received.substr(c.received.find("\r\n\r\n") + 4), "") << "a body after HEAD";
  }
  auto s = exchange(server.port(), "HEAD /events HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(s.status(), 200) << s.received;
  EXPECT_NE(s.received.find("Content-Type: text/event-stream"), std::string::npos);
  EXPECT_EQ(s.received.substr(s.received.find("\r\n\r\n") + 4), "") << "events after HEAD";
  EXPECT_EQ(exchange(server.port(), "HEAD /nope HTTP/1.1\r\nHost: x\r\n\r\n").status(), 404);
}

// HEAD of a static file: the file's type and length, no content.
TEST_F(HttpServerTest, HeadOfStaticFile) {
  HttpServer server = start();
  auto c = exchange(server.port(), "HEAD /app.js HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(c.status(), 200) << c.received;
  EXPECT_NE(c.received.find("Content-Type: text/javascript; charset=utf-8\r\n"), std::string::npos);
  EXPECT_NE(c.received.find("Content-Length: 15\r\n"), std::string::npos) << c.received;
  EXPECT_EQ(c.received.find("console.log"), std::string::npos) << "a body after HEAD";
}

// Declared request bodies are judged before a byte of them is read: a POST declaring 100 MB gets
// 405 at once, a GET declaring 100 MB (or a chunked one) 413 at once, and a GET with a small
// body that trickles in is cut off after body_timeout_ms. Catches a server that reads (or waits
// for) a body no route takes.
TEST_F(HttpServerTest, DeclaredBodiesAreRefusedAtOnceAndSlowBodiesCutOff) {
  HttpOptions o;
  o.body_timeout_ms = 500;
  HttpServer server = start(o);
  const auto quick = [&](const std::string& request, int status) {
    const auto t0 = std::chrono::steady_clock::now();
    RawConnection c(server.port());
    c.send(request);
    c.read(5s, "\r\n\r\n");
    EXPECT_EQ(c.status(), status) << request << " -> " << c.received;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s) << request;
  };
  quick("POST /hello HTTP/1.1\r\nHost: x\r\nContent-Length: 104857600\r\n\r\n", 405);
  quick("GET /hello HTTP/1.1\r\nHost: x\r\nContent-Length: 104857600\r\n\r\n", 413);
  quick("GET /hello HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n", 413);
  // A small body sent whole is read and ignored.
  auto small =
      exchange(server.port(), "GET /hello?b HTTP/1.1\r\nHost: x\r\nContent-Length: 4\r\n\r\nbody");
  EXPECT_EQ(small.status(), 200) << small.received;
  // A declared body of 100 bytes of which 2 arrive: closed without an answer after ~500 ms.
  RawConnection slow(server.port());
  const auto t0 = std::chrono::steady_clock::now();
  slow.send("GET /hello HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\nab");
  EXPECT_TRUE(slow.read(5s)) << "the slow body was never cut off";
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
  EXPECT_EQ(slow.status(), 0) << slow.received;
  EXPECT_GE(server.counters().body_timeouts, 1u);
}

// Static files: / is index.html, nested files and symlinks that stay inside are served, each
// with its content type. Catches a broken mapping from path to file or type.
TEST_F(HttpServerTest, ServesStaticFilesWithTypes) {
  HttpServer server = start();
  struct Case {
    std::string path, type, body;
  };
  for (const Case& c : std::vector<Case>{
           {"/", "text/html; charset=utf-8", "<html>index</html>"},
           {"/index.html", "text/html; charset=utf-8", "<html>index</html>"},
           {"/app.js", "text/javascript; charset=utf-8", "console.log(1);"},
           {"/style.css", "text/css; charset=utf-8", "body{}"},
           {"/data.json", "application/json", "{}"},
           {"/icon.svg", "image/svg+xml", "<svg/>"},
           {"/app.js.map", "application/json", "{\"version\":3}"},
           {"/img.png", "image/png", std::string("\x89PNG\r\n\x1a\n", 8)},
           {"/sub/nested.js", "text/javascript; charset=utf-8", "nested"},
           {"/alias.js", "text/javascript; charset=utf-8", "console.log(1);"},
       }) {
    auto r = http_get(server.port(), c.path);
    EXPECT_EQ(r.status, 200) << c.path << " " << r.error;
    EXPECT_EQ(r.content_type, c.type) << c.path;
    EXPECT_EQ(r.body, c.body) << c.path;
  }
}

// Every way out of the asset folder we know of is refused (400 or 404) and the secret next to
// the folder never appears in an answer: dot segments plain, percent-encoded in either case,
// with encoded slashes or backslashes, double-encoded; absolute paths and empty segments; an
// encoded NUL; symlinks (file and folder) that lead out; a FIFO (must not hang); a folder.
TEST_F(HttpServerTest, RefusesEveryTraversalVariant) {
  HttpServer server = start();
  const std::string secret_path = (dir_.path() / "secret.txt").string();
  for (const std::string& target : std::vector<std::string>{
           "/../secret.txt",
           "/sub/../../secret.txt",
           "/%2e%2e/secret.txt",
           "/%2E%2E/secret.txt",
           "/.%2e/secret.txt",
           "/%2e./secret.txt",
           "/..%2fsecret.txt",
           "/..%2Fsecret.txt",
           "/%2e%2e%2fsecret.txt",
           "/sub%2f..%2f..%2fsecret.txt",
           "/..%5csecret.txt",
           "/..\\secret.txt",
           "/%252e%252e/secret.txt",
           "/%252e%252e%252fsecret.txt",
           "/%25252e%25252e/secret.txt",
           "/%c0%ae%c0%ae/secret.txt",
           "//secret.txt",
           "/%2f" + secret_path.substr(1),
           secret_path,
           "/" + secret_path,
           "/./secret.txt",
           "/index.html%00.js",
           "/link-out.txt",
           "/dir-out/secret.txt",
           "/fifo.js",
           "/sub",
           "/sub/",
       }) {
    const auto t0 = std::chrono::steady_clock::now();
    auto c = exchange(server.port(), "GET " + target + " HTTP/1.1\r\nHost: x\r\n\r\n");
    EXPECT_TRUE(c.status() == 400 || c.status() == 404) << target << ": " << c.received;
    EXPECT_EQ(c.received.find(kSecret), std::string::npos) << target;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s) << target;
  }
  // The absolute form of a request target, too.
  auto c =
      exchange(server.port(), "GET http://127.0.0.1/../secret.txt HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(c.received.find(kSecret), std::string::npos);
  EXPECT_EQ(http_get(server.port(), "/app.js").status, 200) << "the server stopped serving";
}

// A request head over max_request_bytes is refused at once with 431 (400 is accepted too: both
// say the head was not taken). Catches an unbounded read of headers.
TEST_F(HttpServerTest, OversizedHeaderIsRefused) {
  HttpOptions o;
  o.max_request_bytes = 4096;
  HttpServer server = start(o);
  RawConnection c(server.port());
  const auto t0 = std::chrono::steady_clock::now();
  c.send("GET /hello HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(16384, 'a') + "\r\n\r\n");
  c.read(5s, "\r\n\r\n");
  EXPECT_TRUE(c.status() == 400 || c.status() == 431) << c.received.substr(0, 200);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  EXPECT_EQ(c.received.find("hello"), std::string::npos) << "the route ran";
  EXPECT_EQ(http_get(server.port(), "/hello").status, 200);
}

// Malformed request lines and binary junk get 400 (or a closed connection), never a crash or a
// stall, and the server answers the next request. Catches a parser crash or hang.
TEST_F(HttpServerTest, MalformedRequestsGet400) {
  HttpServer server = start();
  for (const std::string& junk :
       {std::string("GARBAGE\r\n\r\n"), std::string("GET\r\n\r\n"),
        std::string("GET /hello\r\n\r\n"),
        std::string("GET /hello HTTP/1.1\r\nNo-Colon-Header\r\n\r\n"),
        std::string(" / HTTP/1.1\r\n\r\n"),
        std::string("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03\r\n\r\n", 16)}) {
    const auto t0 = std::chrono::steady_clock::now();
    RawConnection c(server.port());
    c.send(junk);
    const bool closed = c.read(5s);
    EXPECT_TRUE(closed) << "connection left open for " << junk;
    EXPECT_TRUE(c.status() == 400 || c.received.empty()) << junk << " -> " << c.received;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
  }
  EXPECT_EQ(http_get(server.port(), "/hello").status, 200);
}

// A client that sends half a request and stalls does not block others, and is cut off after
// request_timeout_ms (slow loris). Catches a single-threaded or unbounded request read.
TEST_F(HttpServerTest, SlowClientDoesNotBlockOthers) {
  HttpOptions o;
  o.request_timeout_ms = 500;
  HttpServer server = start(o);
  RawConnection slow(server.port());
  ASSERT_TRUE(slow.send("GET /hello HTTP/1.1\r\nHos"));
  std::this_thread::sleep_for(50ms);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(http_get(server.port(), "/hello").status, 200);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 400ms) << "waited for the slow client";
  EXPECT_TRUE(slow.read(5s)) << "the stalled connection was never closed";
}

// A slow loris that keeps sending one header line at a time is cut off when its request head is
// not whole request_timeout_ms after the accept: progress does not extend the deadline. Catches
// a per-read timeout, which a client sending a byte now and then never trips.
TEST_F(HttpServerTest, SlowlorisWithProgressIsCutOffAtTheHeadDeadline) {
  HttpOptions o;
  o.request_timeout_ms = 1000;
  HttpServer server = start(o);
  RawConnection loris(server.port());
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(loris.send("GET /hello HTTP/1.1\r\n"));
  bool closed = false;
  for (int i = 0; i < 40 && !closed; ++i) {  // at most 8 s of lines, one each 200 ms
    closed = loris.read(200ms) || !loris.send("X-Line-" + std::to_string(i) + ": x\r\n");
  }
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_TRUE(closed) << "the slow loris was never cut off";
  EXPECT_LT(took, 3s);
  EXPECT_GE(took, 900ms) << "cut off before its deadline";
  EXPECT_EQ(loris.received.find("hello"), std::string::npos) << "the route ran";
  EXPECT_GE(server.counters().header_timeouts, 1u);
}

// More idle connections than workers (3x max_connections, each silent) only delay others by
// about request_timeout_ms per round, and many concurrent requests are all answered. Catches
// connections that hold workers forever and lost requests under load.
TEST_F(HttpServerTest, ManyConnections) {
  HttpOptions o;
  o.max_connections = 8;
  o.max_stream_clients = 2;
  o.accept_queue = 64;
  o.request_timeout_ms = 300;
  HttpServer server = start(o);
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 24; ++i) idle.push_back(std::make_unique<RawConnection>(server.port()));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(http_get(server.port(), "/hello").status, 200);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
  idle.clear();
  server.stop();

  // Concurrent requests below the connection bound are all answered. (At the bound the overflow
  // policy may close a client that has connected but not yet sent its request, by design; a
  // loaded machine makes that gap long enough now and then.)
  o.max_connections = 32;
  server = start(o);
  std::atomic<int> ok{0};
  std::vector<std::thread> clients;
  for (int t = 0; t < 8; ++t) {
    clients.emplace_back([&] {
      for (int i = 0; i < 8; ++i)
        if (http_get(server.port(), "/hello").status == 200) ++ok;
    });
  }
  for (auto& c : clients) c.join();
  EXPECT_EQ(ok.load(), 64);
}

// When the process runs out of file descriptors, the server neither spins on the failing accept
// nor stops: connections wait in the backlog, accepting resumes once descriptors are free again,
// and the connection bound was lowered at start to what the limit leaves. Catches a busy loop
// on EMFILE (100 % CPU) and a listener that gives up.
TEST_F(HttpServerTest, OutOfFileDescriptorsNeitherSpinsNorStops) {
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &saved), 0);
  std::size_t open_now = 0;
  for (const auto& e : fs::directory_iterator("/proc/self/fd")) {
    (void)e;
    ++open_now;
  }
  rlimit tight = saved;
  tight.rlim_cur = open_now + 60;
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &tight), 0);
  HttpServer server = start();
  std::vector<std::unique_ptr<RawConnection>> hogs;
  // Fill the process: each connection costs this test one descriptor and the server one, until
  // socket() fails; the last handshakes then wait in the backlog behind a failing accept().
  for (int i = 0; i < 200; ++i) {
    auto c = std::make_unique<RawConnection>(server.port());
    if (c->fd() < 0) break;
    hogs.push_back(std::move(c));
  }
  // A busy loop fails thousands of accepts a second; the back-off (50 ms) about 20.
  const std::uint64_t errors_before = server.counters().accept_errors;
  std::this_thread::sleep_for(1s);
  const auto counters = server.counters();
  hogs.clear();
  ::setrlimit(RLIMIT_NOFILE, &saved);
  EXPECT_GT(counters.accept_errors, 0u) << "the process never ran out of descriptors";
  EXPECT_LT(counters.accept_errors - errors_before, 100u)
      << "the server spun on the failing accept";
  EXPECT_LE(counters.connections_open, 30u) << "the bound ignored the descriptor limit";
  EXPECT_EQ(http_get(server.port(), "/hello").status, 200) << "the server stopped accepting";
}

// Start errors: a listen address that is not HOST:PORT or not IPv4 is kInvalidInput, a port in
// use kUnavailable, a static folder that does not exist kInvalidInput.
TEST_F(HttpServerTest, StartErrors) {
  for (const std::string bad : {"", "9464", "localhost:9464", "127.0.0.1:", "127.0.0.1:99999",
                                "[::1]:9464", "127.0.0.1:12a", "1.2.3:80"}) {
    HttpOptions o;
    o.listen = bad;
    HttpServer s(o);
    auto st = s.start();
    ASSERT_FALSE(st.ok()) << bad;
    EXPECT_EQ(st.error().code, mvpd::ErrorCode::kInvalidInput) << bad;
  }
  HttpServer first = start();
  HttpOptions o;
  o.listen = "127.0.0.1:" + std::to_string(first.port());
  HttpServer second(o);
  auto st = second.start();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, mvpd::ErrorCode::kUnavailable) << st.error().message;
  HttpOptions missing;
  missing.static_dir = (dir_.path() / "no-such-folder").string();
  HttpServer third(missing);
  st = third.start();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, mvpd::ErrorCode::kInvalidInput);
}

// Reads an SSE connection until `needle` arrives.
RawConnection& read_until(RawConnection& c, const std::string& needle,
                          std::chrono::milliseconds limit = 10s) {
  c.read(limit, needle);
  return c;
}

// Events arrive framed as SSE (event:, one data: line per line of data); retained events reach a
// late client first; a client over max_stream_clients gets 503. Catches broken framing and lost
// initial state.
TEST_F(HttpServerTest, StreamFramingRetainAndClientLimit) {
  HttpOptions o;
  o.max_stream_clients = 2;
  HttpServer server(o);
  auto& events = server.stream("/events");
  ASSERT_TRUE(server.start().ok());
  events.retain("rig", "{\"cameras\":5}");
  RawConnection a(server.port());
  a.send("GET /events HTTP/1.1\r\nHost: x\r\n\r\n");
  read_until(a, "event: rig\ndata: {\"cameras\":5}\n\n");
  EXPECT_EQ(a.status(), 200);
  EXPECT_NE(a.received.find("Content-Type: text/event-stream"), std::string::npos);
  EXPECT_NE(a.received.find("event: rig\ndata: {\"cameras\":5}\n\n"), std::string::npos)
      << a.received;
  events.broadcast("pose", "line1\nline2");
  events.broadcast("", "plain");
  read_until(a, "data: plain\n\n");
  EXPECT_NE(a.received.find("event: pose\ndata: line1\ndata: line2\n\n"), std::string::npos)
      << a.received;
  EXPECT_NE(a.received.find("\ndata: plain\n\n"), std::string::npos) << a.received;

  RawConnection b(server.port());
  b.send("GET /events HTTP/1.1\r\nHost: x\r\n\r\n");
  read_until(b, "event: rig\n");
  EXPECT_NE(b.received.find("event: rig\ndata: {\"cameras\":5}\n\n"), std::string::npos);
  EXPECT_EQ(b.received.find("line1"), std::string::npos) << "only retained events are replayed";
  RawConnection c(server.port());
  c.send("GET /events HTTP/1.1\r\nHost: x\r\n\r\n");
  c.read(5s);
  EXPECT_EQ(c.status(), 503) << c.received;
  EXPECT_EQ(events.counters().clients_refused, 1u);
  EXPECT_EQ(events.counters().clients, 2u);
  // Routes stay reachable while the stream clients hold their workers.
  EXPECT_EQ(http_get(server.port(), "/index.html").status, 404);
}

// A stream client that never reads is dropped (its writes time out) while another keeps
// receiving, and broadcast() never waits for either: drop-oldest on the full queue, counted.
// Catches a producer blocked by a browser tab in the background, and a stuck client kept forever.
TEST_F(HttpServerTest, StalledStreamClientIsDroppedProducerNeverBlocks) {
  HttpOptions o;
  o.request_timeout_ms = 1000;
  HttpServer server(o);
  mvpd::http::StreamOptions so;
  so.queue_events = 4;
  auto& events = server.stream("/events", so);
  ASSERT_TRUE(server.start().ok());

  RawConnection stalled(server.port(), 4096);  // small receive buffer, never read
  stalled.send("GET /events HTTP/1.1\r\nHost: x\r\n\r\n");
  RawConnection reader(server.port());
  reader.send("GET /events HTTP/1.1\r\nHost: x\r\n\r\n");
  for (int i = 0; i < 100 && events.counters().clients < 2; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(events.counters().clients, 2u);

  std::atomic<bool> done{false};
  std::thread drain([&] {
    while (!done.load()) reader.read(50ms);
  });
  const std::string payload(64 * 1024, 'x');
  std::chrono::nanoseconds slowest{0}, total{0};
  const auto start = std::chrono::steady_clock::now();
  // Up to 8 s of events at 100/s, 6.4 MB/s: far more than the stalled client's socket buffers
  // hold; its worker's write then blocks for request_timeout_ms (1 s) and gives up.
  int sent = 0;
  while (std::chrono::steady_clock::now() - start < 8s) {
    const auto t = std::chrono::steady_clock::now();
    events.broadcast("frame", payload);
    const auto took = std::chrono::steady_clock::now() - t;
    slowest = std::max(slowest, took);
    total += took;
    ++sent;
    std::this_thread::sleep_for(10ms);
    if (events.counters().clients_dropped >= 1 && sent > 100) break;
  }
  events.broadcast("last", "done");
  done.store(true);
  drain.join();
  reader.read(10s, "event: last\ndata: done\n\n");
  const auto counters = events.counters();
  EXPECT_GE(counters.clients_dropped, 1u) << "the stalled client was never dropped";
  EXPECT_EQ(counters.clients, 1u);
  EXPECT_GT(counters.events_dropped, 0u) << "the stalled client's queue never overflowed";
  EXPECT_NE(reader.received.find("event: last\ndata: done\n\n"), std::string::npos)
      << "the reading client stopped receiving";
  // A producer that waited for the stalled client would spend about request_timeout_ms (1 s) in
  // one call; the bounds leave room for a busy machine's scheduling.
  EXPECT_LT(slowest, 500ms) << "broadcast() waited for a client";
  EXPECT_LT(total, 2s) << "broadcast() waited for a client (" << sent << " calls)";
}

// stop() with connected stream clients (one of them not reading) returns promptly and closes
// them. Catches a shutdown that hangs on a handler thread.
TEST_F(HttpServerTest, StopWithStreamClientsIsPrompt) {
  HttpServer server(HttpOptions{});
  auto& events = server.stream("/events");
  ASSERT_TRUE(server.start().ok());
  RawConnection a(server.port(), 4096);
  a.send("GET /events HTTP/1.1\r\nHost: x\r\n\r\n");
  RawConnection b(server.port());
  b.send("GET /events HTTP/1.1\r\nHost: x\r\n\r\n");
  for (int i = 0; i < 100 && events.counters().clients < 2; ++i) std::this_thread::sleep_for(10ms);
  for (int i = 0; i < 50; ++i) events.broadcast("x", std::string(64 * 1024, 'y'));
  const auto t0 = std::chrono::steady_clock::now();
  server.stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
  EXPECT_TRUE(b.read(5s)) << "client not disconnected at stop";
}

}  // namespace
