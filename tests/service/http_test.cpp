// The daemon's HTTP endpoints (service.http.listen) end to end: real mvpd processes, real
// Cyclone DDS and Aravis's fake GigE camera inside scripts/test.sh's private network namespace,
// promtool and a real Prometheus server scraping the daemon on loopback.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <chrono>
#include <filesystem>
#include <regex>
#include <thread>

#include <nlohmann/json.hpp>

#include "mvpd_test/child.hpp"
#include "mvpd_test/http_client.hpp"
#include "mvpd_test/process.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using mvpd_test::http_get;
using nlohmann::json;

const std::string kMvpd = MVPD_PATH;
const std::string kMvpctl = MVPCTL_PATH;
const fs::path kExamples = fs::path(MVPD_SOURCE_DIR) / "config/examples";

// The port from the daemon's "http: GET /healthz and /metrics on HOST:PORT" line (0 while it has
// not been logged yet).
int logged_port(const mvpd_test::Child& daemon) {
  static const std::regex re("http: GET /healthz and /metrics on [0-9.]+:([0-9]+)");
  std::smatch m;
  const std::string err = daemon.err();
  return std::regex_search(err, m, re) ? std::stoi(m[1]) : 0;
}

int wait_for_port(mvpd_test::Child& daemon, std::chrono::seconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline && daemon.running()) {
    if (const int p = logged_port(daemon)) return p;
    std::this_thread::sleep_for(50ms);
  }
  return 0;
}

// Polls GET /healthz until it answers `status`; returns the last answer.
mvpd_test::HttpReply wait_for_health(int port, int status, std::chrono::seconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  mvpd_test::HttpReply r;
  while (std::chrono::steady_clock::now() < deadline) {
    r = http_get(port, "/healthz");
    if (r.status == status) return r;
    std::this_thread::sleep_for(200ms);
  }
  return r;
}

// promtool's verdict on a metrics page: "" when it accepts it without lint findings.
std::string promtool_findings(const std::string& text) {
  mvpd_test::TempDir dir;
  const std::string file = dir.write("metrics.txt", text);
  auto r = mvpd_test::run({"/bin/sh", "-c", "/usr/bin/promtool check metrics < " + file});
  if (r.exit_code == 0 && r.out.empty() && r.err.empty()) return "";
  return "exit " + std::to_string(r.exit_code) + ": " + r.out + r.err;
}

// The value of the first sample line that starts with `series` (name and labels), or -1.
double sample_value(const std::string& metrics, const std::string& series) {
  std::istringstream lines(metrics);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  }
  return -1;
}

int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

// The endpoints' acceptance on the bundled demo rig, unchanged (default service.http.listen,
// 127.0.0.1:9464): /healthz answers 200 with the JSON health document once frames flow,
// /metrics passes promtool with every metric family the daemon promises, and a real Prometheus
// server scrapes it (up == 1, camera frames > 0 through its query API). Catches endpoints that
// are off by default, a page Prometheus rejects, and metrics not fed by the running pipeline.
TEST(DaemonHttp, DemoHealthMetricsAndPrometheusScrape) {
  mvpd_test::TempDir dir;
  mvpd_test::Child daemon({kMvpd, "--config", (kExamples / "demo.yaml").string()},
                          dir.file("mvpd"));
  ASSERT_EQ(wait_for_port(daemon, 60s), 9464) << daemon.err();
  auto health = wait_for_health(9464, 200, 240s);
  ASSERT_EQ(health.status, 200) << health.body << "\n" << daemon.err();
  EXPECT_EQ(health.content_type, "application/json");
  const json doc = json::parse(health.body);
  EXPECT_EQ(doc["state"], "running");
  EXPECT_EQ(doc["reason"], "");
  EXPECT_EQ(doc["cameras"].size(), 5u);
  EXPECT_TRUE(doc["worker_alive"].get<bool>());
  EXPECT_GT(doc["frames_published"].get<std::uint64_t>(), 0u);

  auto metrics = http_get(9464, "/metrics");
  ASSERT_EQ(metrics.status, 200);
  EXPECT_EQ(metrics.content_type, "text/plain; version=0.0.4; charset=utf-8");
  if (fs::exists("/usr/bin/promtool")) {
    EXPECT_EQ(promtool_findings(metrics.body), "") << metrics.body;
  }
  for (const std::string family : {"mvpd_camera_frames_total",
                                   "mvpd_camera_drops_total",
                                   "mvpd_camera_fps",
                                   "mvpd_sync_sets_total",
                                   "mvpd_sync_incomplete_sets_total",
                                   "mvpd_sync_partial_sets_total",
                                   "mvpd_ring_overwritten_total",
                                   "mvpd_inference_sets_total",
                                   "mvpd_inference_errors_total",
                                   "mvpd_inference_duration_seconds",
                                   "mvpd_end_to_end_latency_seconds",
                                   "mvpd_publish_drops_total",
                                   "mvpd_published_frames_total",
                                   "mvpd_process_resident_memory_bytes",
                                   "mvpd_uptime_seconds",
                                   "mvpd_health_state",
                                   "mvpd_http_connections_open",
                                   "mvpd_http_connections_evicted_total",
                                   "mvpd_http_connections_refused_total",
                                   "mvpd_http_connections_shed_total",
                                   "mvpd_http_timeouts_total"}) {
    EXPECT_NE(metrics.body.find("# TYPE " + family + " "), std::string::npos) << family;
  }
  const std::string cam0 = doc["cameras"][0]["name"];
  EXPECT_GT(sample_value(metrics.body, "mvpd_camera_frames_total{camera=\"" + cam0 + "\"}"), 0);
  EXPECT_GT(sample_value(metrics.body, "mvpd_inference_duration_seconds_count{stage=\"total\"}"),
            0);
  EXPECT_EQ(sample_value(metrics.body, "mvpd_health_state{state=\"running\"}"), 1);
  EXPECT_GT(sample_value(metrics.body, "mvpd_process_resident_memory_bytes"), 1e6);
  // demo.yaml turns the appearance cue on: the worker describes every inferred set's persons
  // (catches a describer that is configured but never fed the views).
  // The first sets may hold nobody yet: give the scene's three people a few seconds.
  EXPECT_GE(sample_value(metrics.body, "mvpd_appearance_refused_total"), 0);
  double described = sample_value(metrics.body, "mvpd_appearance_persons_described_total");
  for (const auto until = std::chrono::steady_clock::now() + 30s;
       described <= 0 && std::chrono::steady_clock::now() < until;) {
    std::this_thread::sleep_for(200ms);
    described =
        sample_value(http_get(9464, "/metrics").body, "mvpd_appearance_persons_described_total");
  }
  EXPECT_GT(described, 0);
  EXPECT_EQ(http_get(9464, "/nope").status, 404);

  if (!fs::exists("/usr/bin/prometheus")) {
    GTEST_SKIP() << "prometheus not installed (Debian package prometheus): scrape not tested";
  }
  const int prom_port = free_port();
  const std::string config = dir.write("prometheus.yml", R"(global:
  scrape_interval: 1s
  scrape_timeout: 1s
  evaluation_interval: 1s
scrape_configs:
  - job_name: mvpd
    static_configs:
      - targets: ['127.0.0.1:9464']
)");
  mvpd_test::Child prometheus(
      {"/usr/bin/prometheus", "--config.file=" + config, "--storage.tsdb.path=" + dir.file("tsdb"),
       "--web.listen-address=127.0.0.1:" + std::to_string(prom_port), "--log.level=warn"},
      dir.file("prometheus"));
  auto query = [&](const std::string& q) -> json {
    auto r = http_get(prom_port, "/api/v1/query?query=" + q);
    if (r.status != 200) return json();
    const json j = json::parse(r.body, nullptr, false);
    if (j.is_discarded() || j["status"] != "success" || j["data"]["result"].empty()) return json();
    return j["data"]["result"][0];
  };
  json up;
  const auto deadline = std::chrono::steady_clock::now() + 90s;
  while (std::chrono::steady_clock::now() < deadline && prometheus.running()) {
    up = query("up");
    if (!up.is_null() && up["value"][1] == "1") break;
    std::this_thread::sleep_for(500ms);
  }
  ASSERT_FALSE(up.is_null()) << "Prometheus never scraped the daemon\n" << prometheus.err();
  EXPECT_EQ(up["metric"]["job"], "mvpd");
  EXPECT_EQ(up["value"][1], "1") << up.dump() << "\n" << prometheus.err();
  const json frames = query("mvpd_camera_frames_total%7Bcamera%3D%22" + cam0 + "%22%7D");
  ASSERT_FALSE(frames.is_null()) << prometheus.err();
  EXPECT_GT(std::stod(frames["value"][1].get<std::string>()), 0) << frames.dump();

  daemon.signal(SIGTERM);
  auto code = daemon.wait_for(10s);
  ASSERT_TRUE(code.has_value()) << "mvpd did not stop";
  EXPECT_EQ(*code, 0) << daemon.err();
}

// A GigE camera that disappears makes /healthz answer 503 with state "degraded" and the camera
// named in the reason, and 200 again once it is back. Real GVCP/GVSP over loopback with Aravis's
// fake camera, as in DaemonTest.CameraLossDegradesAndRecovers. Catches a health endpoint that
// says 200 whatever the rig does.
TEST(DaemonHttp, HealthzIs503WhileACameraIsLost) {
  mvpd_test::TempDir dir;
  const std::string rig = dir.write("gige.yaml", R"(rig: {name: fault}
cameras:
  - name: fake0
    source: {type: gige, address: 127.0.0.1, pixel_format: mono8, width: 512, height: 512, fps: 10}
    calibration:
      K: [[500, 0, 256], [0, 500, 256], [0, 0, 1]]
      R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
      t: [0, 1000, 4000]
transport: {domain: 157}
service: {metrics_interval_s: 1, http: {listen: "127.0.0.1:0"}}
)");
  auto start_fake = [&](const std::string& tag) {
    auto fake = std::make_unique<mvpd_test::Child>(
        std::vector<std::string>{kMvpctl, "fake-gige", "--address", "127.0.0.1"}, dir.file(tag));
    for (int i = 0; i < 200 && fake->out().find("serving") == std::string::npos; ++i)
      std::this_thread::sleep_for(25ms);
    return fake;
  };
  auto fake = start_fake("fake1");
  ASSERT_NE(fake->out().find("serving"), std::string::npos) << fake->err();
  mvpd_test::Child daemon({kMvpd, "--config", rig}, dir.file("mvpd"));
  const int port = wait_for_port(daemon, 60s);
  ASSERT_GT(port, 0) << daemon.err();
  ASSERT_EQ(wait_for_health(port, 200, 60s).status, 200) << daemon.err();

  fake.reset();  // SIGKILL: the camera vanishes mid-stream
  auto lost = wait_for_health(port, 503, 30s);
  ASSERT_EQ(lost.status, 503) << lost.body << daemon.err();
  const json doc = json::parse(lost.body);
  EXPECT_EQ(doc["state"], "degraded");
  EXPECT_NE(doc["reason"].get<std::string>().find("fake0"), std::string::npos) << lost.body;
  EXPECT_FALSE(doc["cameras"][0]["streaming"].get<bool>());
  auto metrics = http_get(port, "/metrics");
  EXPECT_EQ(sample_value(metrics.body, "mvpd_camera_streaming{camera=\"fake0\"}"), 0);
  EXPECT_EQ(sample_value(metrics.body, "mvpd_health_state{state=\"degraded\"}"), 1);

  fake = start_fake("fake2");
  EXPECT_EQ(wait_for_health(port, 200, 60s).status, 200) << "no recovery\n" << daemon.err();
  daemon.signal(SIGTERM);
  auto code = daemon.wait_for(5s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << daemon.err();
}

// A synthetic rig without a model (quick): an HTTP address already in use stops the daemon at
// start with exit 1 and a sentence naming service.http.listen; listen: "" starts no server.
// Catches a daemon that runs on silently without its endpoints, or binds when told not to.
TEST(DaemonHttp, PortInUseFailsStartAndEmptyListenIsOff) {
  mvpd_test::TempDir dir;
  auto rig_with = [&](const std::string& listen) {
    return dir.write("rig.yaml",
                     "rig: {name: h}\ncameras:\n  - {name: cam0, source: {type: "
                     "synthetic, fps: 10}, calibration: {file: " +
                         (kExamples / "synthetic-5cam.yaml").string() +
                         "}}\ntransport: {domain: 158}\nservice: {http: {listen: \"" + listen +
                         "\"}}\n");
  };
  const int busy = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(busy, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(busy, 1), 0);
  socklen_t len = sizeof a;
  ::getsockname(busy, reinterpret_cast<sockaddr*>(&a), &len);
  const std::string taken = "127.0.0.1:" + std::to_string(ntohs(a.sin_port));

  auto r = mvpd_test::run({kMvpd, "--config", rig_with(taken)});
  ::close(busy);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("service.http.listen"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(taken), std::string::npos) << r.err;

  mvpd_test::Child daemon({kMvpd, "--config", rig_with("")}, dir.file("mvpd"));
  for (int i = 0; i < 400 && daemon.err().find("mvpd started") == std::string::npos; ++i)
    std::this_thread::sleep_for(50ms);
  EXPECT_NE(daemon.err().find("http: off"), std::string::npos) << daemon.err();
  EXPECT_EQ(logged_port(daemon), 0);
  daemon.signal(SIGTERM);
  auto code = daemon.wait_for(5s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << daemon.err();
}

}  // namespace
