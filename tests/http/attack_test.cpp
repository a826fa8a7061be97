// mvpd::http::HttpServer under the hostile clients that starved health probes: 300 slow loris
// connections, 8 POSTs declaring 100 MB bodies, a 10,000-connection flood. Loopback only (inside
// scripts/test.sh's namespace); each attack is a bounded loop that ends by itself. The server
// has the daemon's and the viewer's limits (the defaults, a stream with a reading client);
// during each attack 20 GET /healthz probes must each answer 200 within 100 ms, the bound an
// orchestrator's probe needs. The loaded 2-core CI machine is the reason for the spacing of the
// probes, not for a looser bound.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "mvpd/http/server.hpp"
#include "mvpd_test/http_client.hpp"

namespace {

using namespace std::chrono_literals;
using mvpd::http::HttpOptions;
using mvpd::http::HttpServer;
using mvpd::http::Request;
using mvpd::http::Response;
using mvpd_test::RawConnection;
using Clock = std::chrono::steady_clock;

constexpr double kBoundMs = 100;  // per probe
constexpr int kProbes = 20;

// The server as the daemon and the viewer run it: default limits, a health route, a stream
// with one client that keeps reading (its events must keep flowing too).
class HttpAttackTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<HttpServer>(HttpOptions{});
    server_->get("/healthz", [](const Request&) {
      return Response{200, "application/json", "{\"state\":\"running\"}\n", {}};
    });
    events_ = &server_->stream("/events");
    auto s = server_->start();
    ASSERT_TRUE(s.ok()) << s.error().message;
    port_ = server_->port();
    reader_ = std::make_unique<RawConnection>(port_);
    reader_->send("GET /events HTTP/1.1\r\nHost: x\r\n\r\n");
    reader_->read(5s, "retry:");
    ticker_ = std::thread([this] {
      while (!stop_ticker_.load()) {
        events_->broadcast("tick", std::to_string(ticks_++));
        reader_->read(20ms);
      }
    });
  }
  void TearDown() override {
    stop_ticker_.store(true);
    if (ticker_.joinable()) ticker_.join();
    // The stream client was served through the attack and still is.
    events_->broadcast("last", "done");
    reader_->read(5s, "event: last\ndata: done\n\n");
    EXPECT_NE(reader_->received.find("event: last\ndata: done\n\n"), std::string::npos)
        << "the stream client stopped receiving";
    EXPECT_EQ(events_->counters().clients_dropped, 0u);
    reader_.reset();
    server_.reset();
  }

  struct Probes {
    std::vector<double> ms;
    int failed = 0;
    std::string error;
    std::uint64_t max_open = 0;
    double max_ms() const { return ms.empty() ? 0 : *std::max_element(ms.begin(), ms.end()); }
    double median_ms() const {
      std::vector<double> s = ms;
      std::sort(s.begin(), s.end());
      return s.empty() ? 0 : s[s.size() / 2];
    }
  };

  // kProbes GET /healthz, `gap` apart, each timed from connect to the end of the answer.
  Probes probe(std::chrono::milliseconds gap) {
    Probes p;
    for (int i = 0; i < kProbes; ++i) {
      const auto t0 = Clock::now();
      const auto r = mvpd_test::http_get(port_, "/healthz", 10s);
      p.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      if (r.status != 200) {
        ++p.failed;
        if (p.error.empty()) p.error = "status " + std::to_string(r.status) + " " + r.error;
      }
      p.max_open = std::max(p.max_open, server_->counters().connections_open);
      std::this_thread::sleep_for(gap);
    }
    return p;
  }

  void expect_fast(const Probes& p, const char* attack) {
    std::printf("%s: /healthz over %d probes: median %.2f ms, max %.2f ms, %d failed\n", attack,
                kProbes, p.median_ms(), p.max_ms(), p.failed);
    RecordProperty("healthz_max_ms", std::to_string(p.max_ms()));
    EXPECT_EQ(p.failed, 0) << attack << ": " << p.error;
    for (std::size_t i = 0; i < p.ms.size(); ++i) {
      EXPECT_LT(p.ms[i], kBoundMs) << attack << ": probe " << i << " took " << p.ms[i] << " ms";
    }
    EXPECT_LE(p.max_open, static_cast<std::uint64_t>(HttpOptions{}.max_connections))
        << "more connections open than the bound";
  }

  // After an attack the server frees every connection by itself (deadlines, lingering bound).
  void expect_drained() {
    const auto until = Clock::now() + 15s;
    while (server_->counters().connections_open > 2 && Clock::now() < until)
      std::this_thread::sleep_for(50ms);
    EXPECT_LE(server_->counters().connections_open, 2u) << "connections left open after the attack";
  }

  std::unique_ptr<HttpServer> server_;
  mvpd::http::EventStream* events_ = nullptr;
  int port_ = 0;
  std::unique_ptr<RawConnection> reader_;
  std::thread ticker_;
  std::atomic<bool> stop_ticker_{false};
  std::atomic<int> ticks_{0};
};

// 300 slow loris connections, each sending one header line per second (and reconnecting when
// cut off). Catches a server whose workers or slots slow clients can hold: health probes timed
// out at 15 s for the whole attack.
TEST_F(HttpAttackTest, SlowlorisKeepsHealthUnder100ms) {
  std::atomic<bool> done{false};
  std::atomic<int> opened{0};
  std::thread attacker([&] {
    std::vector<std::unique_ptr<RawConnection>> loris(300);
    const auto open = [&](std::unique_ptr<RawConnection>& c) {
      c = std::make_unique<RawConnection>(port_);
      c->send("GET /healthz HTTP/1.1\r\nHost: x\r\n");
      ++opened;
    };
    for (auto& c : loris) open(c);
    // At most 12 rounds (12 s); the probes end it sooner.
    for (int round = 0; round < 12 && !done.load(); ++round) {
      const auto next = Clock::now() + 1s;
      for (auto& c : loris) {
        if (!c->send("X-Slow-" + std::to_string(round) + ": 1\r\n")) open(c);
      }
      while (!done.load() && Clock::now() < next) std::this_thread::sleep_for(20ms);
    }
  });
  while (opened.load() < 300) std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(1500ms);  // the attack in full swing: slots full, lines trickling
  const Probes p = probe(200ms);
  done.store(true);
  attacker.join();
  expect_fast(p, "slowloris x300");
  const auto c = server_->counters();
  std::printf("slowloris: %d connections opened, %llu evicted, %llu header timeouts\n",
              opened.load(), static_cast<unsigned long long>(c.connections_evicted),
              static_cast<unsigned long long>(c.header_timeouts));
  EXPECT_GT(c.connections_evicted + c.header_timeouts, 0u);
  expect_drained();
}

// 8 connections at a time POSTing bodies declared as 100 MB, sending as fast as the server
// takes them (each reconnects when cut off). Catches a server that reads or waits for a body no
// route takes: the probes were blocked for ~20 s.
TEST_F(HttpAttackTest, HugeDeclaredBodiesKeepHealthUnder100ms) {
  std::atomic<bool> done{false};
  std::atomic<int> posts{0};
  std::atomic<long long> longest_ms{0}, most_sent{0};
  std::vector<std::thread> senders;
  for (int t = 0; t < 8; ++t) {
    senders.emplace_back([&] {
      const std::string chunk(64 * 1024, 'x');
      // Bounded: at most 30 s of posts, each at most 100 MB or until cut off.
      const auto until = Clock::now() + 30s;
      while (!done.load() && Clock::now() < until) {
        RawConnection c(port_);
        const timeval limit{5, 0};  // a send the server never drains ends the post
        ::setsockopt(c.fd(), SOL_SOCKET, SO_SNDTIMEO, &limit, sizeof limit);
        const auto t0 = Clock::now();
        bool ok = c.send("POST /healthz HTTP/1.1\r\nHost: x\r\nContent-Length: 104857600\r\n\r\n");
        ++posts;
        long long sent = 0;
        for (; ok && sent < 104857600 && !done.load(); sent += chunk.size()) ok = c.send(chunk);
        long long most = most_sent.load();
        while (sent > most && !most_sent.compare_exchange_weak(most, sent)) {
        }
        if (!ok) {
          const long long ms =
              std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count();
          long long seen = longest_ms.load();
          while (ms > seen && !longest_ms.compare_exchange_weak(seen, ms)) {
          }
        }
      }
    });
  }
  while (posts.load() < 8) std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(500ms);
  const Probes p = probe(100ms);
  done.store(true);
  for (auto& s : senders) s.join();
  expect_fast(p, "100 MB POST x8");
  std::printf(
      "100 MB POSTs: %d sent, the longest was cut off after %lld ms, the most taken %lld KiB\n",
      posts.load(), longest_ms.load(), most_sent.load() / 1024);
  // Each is answered 405 at once, drained for at most 1 s and 1 MiB, then closed: what a sender
  // gets rid of is that plus the sockets' buffers (up to about 10 MiB on loopback).
  EXPECT_LT(longest_ms.load(), 4000) << "a 100 MB POST was read for too long";
  EXPECT_LT(most_sent.load(), 16ll << 20) << "a 100 MB POST body was read";
  EXPECT_GE(server_->counters().bad_requests, 8u);
  expect_drained();
}

// A flood of 10,000 connections held open at once (in waves while the probes run), far over the
// connection bound and the default file-descriptor limit. Catches a backlog or slot table that
// floods fill: the probes took 13.8 s.
TEST_F(HttpAttackTest, ConnectionFloodKeepsHealthUnder100ms) {
  // The attacker's sockets live in this process: raise its own soft limit (never the hard one).
  rlimit rl{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &rl), 0);
  const rlim_t want = 10000 + 1000;
  rlimit raised = rl;
  raised.rlim_cur = std::min<rlim_t>(rl.rlim_max, std::max<rlim_t>(rl.rlim_cur, want));
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &raised), 0);
  const int flood = static_cast<int>(std::min<rlim_t>(10000, raised.rlim_cur - 1000));
  if (flood < 10000) std::printf("flood: the hard fd limit allows %d connections only\n", flood);

  std::atomic<bool> done{false};
  std::atomic<int> open_now{0}, refused_connects{0}, waves{0};
  std::thread attacker([&] {
    // At most 4 waves of `flood` connections; the probes end it sooner.
    for (int wave = 0; wave < 4 && !done.load(); ++wave) {
      std::vector<std::unique_ptr<RawConnection>> conns;
      conns.reserve(static_cast<std::size_t>(flood));
      for (int i = 0; i < flood && !done.load(); ++i) {
        conns.push_back(std::make_unique<RawConnection>(port_));
        if (!conns.back()->connected()) ++refused_connects;
        open_now.store(static_cast<int>(conns.size()));
      }
      ++waves;
      // Hold the whole wave a moment, then let it go and start over.
      for (int i = 0; i < 25 && !done.load(); ++i) std::this_thread::sleep_for(20ms);
      conns.clear();
      open_now.store(0);
    }
  });
  while (open_now.load() < 2000 && waves.load() == 0) std::this_thread::sleep_for(5ms);
  const Probes p = probe(50ms);
  done.store(true);
  attacker.join();
  ::setrlimit(RLIMIT_NOFILE, &rl);
  expect_fast(p, "10,000-connection flood");
  const auto c = server_->counters();
  std::printf(
      "flood: %d waves, %llu accepted, %llu evicted, %llu shed, %llu refused, %d connects "
      "failed\n",
      waves.load(), static_cast<unsigned long long>(c.connections_accepted),
      static_cast<unsigned long long>(c.connections_evicted),
      static_cast<unsigned long long>(c.connections_shed),
      static_cast<unsigned long long>(c.connections_refused), refused_connects.load());
  EXPECT_GT(c.connections_evicted + c.connections_shed, 1000u)
      << "the flood never reached the connection bound";
  expect_drained();
}

}  // namespace
