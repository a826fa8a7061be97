// The daemon's HTTP endpoints (service.http.listen): GET /healthz and GET /metrics, on
// mvpd::http. Both read the counters the daemon keeps for its health line and the status topic
// (capture's camera counters, the synchronizer's and the ring's stats, the worker's counters and
// latency histograms, the publisher's counters) at the moment of the request: nothing is
// counted twice. See docs/service.md for the metric list.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "inference_worker.hpp"
#include "mvpd/base/clock.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/http/metrics.hpp"
#include "mvpd/http/server.hpp"
#include "mvpd/service/daemon.hpp"
#include "mvpd/transport/publisher.hpp"

namespace mvpd::service {
namespace {

// Prometheus buckets from the latency histogram's log buckets: upper bounds 2^k us for k = 0..24
// (1 us .. 16.8 s), where the histogram's edges fall exactly (latency.hpp: buckets 0..8k are the
// samples below 2^k us), so every cumulative count is exact. Longer samples count in +Inf only.
http::HistogramSample to_prometheus(const LatencyHistogram& h) {
  const LatencyHistogram::Buckets b = h.buckets();
  http::HistogramSample s;
  std::uint64_t below = 0;
  int next = 0;
  for (int k = 0; k <= 24; ++k) {
    for (; next <= 8 * k; ++next) below += b.counts[static_cast<std::size_t>(next)];
    s.upper_bounds.push_back(1e-6 * static_cast<double>(1u << k));
    s.cumulative.push_back(below);
  }
  s.count = b.count;
  // The buckets are read one by one while the worker records: keep the page consistent.
  for (auto& c : s.cumulative) c = std::min(c, s.count);
  s.sum = static_cast<double>(b.sum_ns) / 1e9;
  return s;
}

double resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  long long pages_total = 0, pages_resident = 0;
  if (!(statm >> pages_total >> pages_resident)) return 0;
  return static_cast<double>(pages_resident) * static_cast<double>(::sysconf(_SC_PAGESIZE));
}

bool loopback(const std::string& host) {
  return host.rfind("127.", 0) == 0;
}

}  // namespace

int Daemon::http_port() const {
  return http_ ? http_->port() : 0;
}

Status Daemon::start_http() {
  const std::string& listen = rig_.service.http_listen;
  if (listen.empty()) {
    spdlog::info("http: off (service.http.listen is \"\")");
    return {};
  }
  http::HttpOptions o;
  o.listen = listen;
  o.max_stream_clients = 0;  // no streams here
  o.request_timeout_ms = 5000;
  // http_ is set before the server starts: the handlers (write_metrics) read it.
  http_ = std::make_unique<http::HttpServer>(o);
  http_->get("/healthz", [this](const http::Request&) { return healthz(); });
  http_->get("/metrics", [this](const http::Request&) {
    http::MetricsWriter w;
    write_metrics(w);
    return http::Response{200, http::kMetricsContentType, w.text(), {}};
  });
  if (auto s = http_->start(); !s.ok()) {
    http_.reset();
    return make_error(s.error().code,
                      rig_.source_file + ": service.http.listen: " + s.error().message +
                          " (set another address, or \"\" to turn the endpoints off)");
  }
  const std::string host = listen.substr(0, listen.rfind(':'));
  spdlog::info("http: GET /healthz and /metrics on {}:{}", host, http_->port());
  if (!loopback(host)) {
    spdlog::warn(
        "http: listening on {} beyond loopback (service.http.listen): health and metrics are "
        "readable by anyone who can reach this address",
        host);
  }
  return {};
}

http::Response Daemon::healthz() const {
  const HealthInputs in = health_inputs();
  const Health h = assess_health(in);
  nlohmann::json doc;
  doc["state"] = to_string(h.state);
  doc["reason"] = h.reason;
  doc["summary"] = h.summary;
  doc["frames_flowing"] = h.frames_flowing;
  doc["worker_alive"] = h.worker_alive;
  doc["rig"] = rig_.name;
  doc["uptime_s"] = start_ns_ > 0 ? static_cast<double>(monotonic_ns() - start_ns_) / 1e9 : 0.0;
  doc["sets_in"] = in.sets_in;
  doc["frames_published"] = in.frames_published;
  doc["cameras"] = nlohmann::json::array();
  for (const auto& c : in.cameras) {
    doc["cameras"].push_back({{"name", c.name}, {"streaming", c.streaming}, {"detail", c.detail}});
  }
  // 200 only when the whole rig delivers and the worker makes progress: load balancers and
  // probes treat anything else (starting, degraded, stopping, a stalled worker) as unhealthy.
  const bool healthy = h.state == HealthState::kRunning && h.worker_alive;
  return http::Response{healthy ? 200 : 503, "application/json", doc.dump() + "\n", {}};
}

void Daemon::write_metrics(http::MetricsWriter& w) const {
  const auto cams = capture_->camera_status();
  const auto sync = capture_->synchronizer().stats();
  const auto ring = capture_->ring().stats();
  const WorkerCounters wc = worker_->counters();
  const WorkerLatency& latency = worker_->latency();
  const auto pub = publisher_->counters();
  std::vector<float> fps;
  float inference_fps = 0;
  {
    std::lock_guard<std::mutex> lock(rates_mutex_);
    fps = camera_fps_;
    inference_fps = inference_fps_;
  }
  const Health h = health();

  const http::Labels none;
  for (const HealthState s : {HealthState::kStarting, HealthState::kRunning, HealthState::kDegraded,
                              HealthState::kStopping}) {
    w.gauge("mvpd_health_state", "1 for the daemon's current health state, 0 for the others.",
            {{"state", to_string(s)}}, h.state == s ? 1 : 0);
  }
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const http::Labels cam{{"camera", cams[i].name}};
    const auto& c = cams[i].counters;
    w.counter("mvpd_camera_frames_total", "Frames delivered by the camera.", cam,
              static_cast<double>(c.frames));
    w.counter("mvpd_camera_drops_total",
              "Frames lost by the camera: sequence gaps, incomplete buffers, no free buffer.", cam,
              static_cast<double>(c.drops));
    w.counter("mvpd_camera_decode_errors_total",
              "Frames that could not be decoded (corrupt JPEG, bad buffer, wrong size).", cam,
              static_cast<double>(c.decode_errors));
    w.counter("mvpd_camera_reconnects_total", "Successful re-opens of the camera after a loss.",
              cam, static_cast<double>(c.reconnects));
    w.counter("mvpd_camera_timeouts_total", "Waits for a frame of the camera that ran out.", cam,
              static_cast<double>(c.timeouts));
    w.gauge("mvpd_camera_fps",
            "Frames per second of the camera over the last health interval (as on the status "
            "topic).",
            cam, i < fps.size() ? fps[i] : 0.0);
    w.gauge("mvpd_camera_streaming", "1 while the camera streams, 0 when closed or lost.", cam,
            cams[i].state == capture::CameraState::kStreaming ? 1 : 0);
  }
  w.counter("mvpd_sync_sets_total", "Frame sets the synchronizer emitted.", none,
            static_cast<double>(sync.sets_emitted));
  w.counter("mvpd_sync_incomplete_sets_total",
            "Frame sets dropped because a camera's frame was missing.", none,
            static_cast<double>(sync.incomplete_sets));
  w.counter("mvpd_sync_partial_sets_total",
            "Frame sets emitted without some camera's view (sync.incomplete: partial).", none,
            static_cast<double>(sync.partial_sets));
  w.gauge("mvpd_sync_skew_max_seconds",
          "Largest timestamp spread within one emitted frame set so far.", none,
          static_cast<double>(sync.skew_max_ns) / 1e9);
  w.counter("mvpd_ring_overwritten_total",
            "Frame sets skipped: overwritten unread in the ring by a newer set (policy latest).",
            none, static_cast<double>(ring.overwritten));
  w.counter("mvpd_ring_rejected_total", "Frame sets refused because the ring was closed.", none,
            static_cast<double>(ring.rejected));
  w.gauge("mvpd_ring_sets", "Frame sets waiting in the ring.", none,
          static_cast<double>(ring.size));
  w.gauge("mvpd_ring_capacity_sets", "Slots of the ring.", none,
          static_cast<double>(ring.capacity));
  w.counter("mvpd_worker_sets_total", "Frame sets the inference worker took from the ring.", none,
            static_cast<double>(wc.sets_in));
  w.counter("mvpd_inference_sets_total", "Frame sets the model ran on.", none,
            static_cast<double>(wc.sets_inferred));
  w.counter("mvpd_inference_errors_total", "Model runs that failed (the set is dropped).", none,
            static_cast<double>(wc.inference_errors));
  w.gauge("mvpd_inference_fps",
          "Frame sets inferred per second over the last health interval (as on the status "
          "topic).",
          none, inference_fps);
  const char* stage_help = "Time of each model run, per stage (total = the whole run).";
  w.histogram("mvpd_inference_duration_seconds", stage_help, {{"stage", "total"}},
              to_prometheus(latency.inference));
  w.histogram("mvpd_inference_duration_seconds", stage_help, {{"stage", "preprocess"}},
              to_prometheus(latency.preprocess));
  w.histogram("mvpd_inference_duration_seconds", stage_help, {{"stage", "backbone"}},
              to_prometheus(latency.backbone));
  w.histogram("mvpd_inference_duration_seconds", stage_help, {{"stage", "decoder"}},
              to_prometheus(latency.decoder));
  w.histogram("mvpd_end_to_end_latency_seconds",
              "Time from a frame set's capture to its pose frame being published.", none,
              to_prometheus(latency.end_to_end));
  w.counter("mvpd_published_frames_total", "Pose frames written to DDS.", none,
            static_cast<double>(wc.frames_published));
  w.counter("mvpd_publish_drops_total",
            "Pose frames not delivered: the publisher's timeout bound (reliable QoS) ran out.",
            none, static_cast<double>(pub.frames_dropped));
  w.counter("mvpd_publish_errors_total", "Pose frames the publisher refused with an error.", none,
            static_cast<double>(wc.publish_errors));
  if (rig_.tracking.enabled && inference_) {
    w.gauge("mvpd_tracks_live", "Live tracks after the last frame set.", none,
            static_cast<double>(wc.live_tracks));
    w.counter("mvpd_tracks_created_total", "Track ids handed out so far.", none,
              static_cast<double>(wc.tracks_created));
    if (rig_.tracking.options.appearance.enabled) {
      w.counter("mvpd_appearance_persons_described_total",
                "Detections given a colour descriptor from the camera views.", none,
                static_cast<double>(wc.persons_described));
      w.counter("mvpd_appearance_refused_total",
                "Detection-track pairs the appearance gate kept apart.", none,
                static_cast<double>(wc.appearance_refused));
    }
  }
  w.gauge("mvpd_process_resident_memory_bytes", "Resident set size of the daemon.", none,
          resident_bytes());
  w.gauge("mvpd_uptime_seconds", "Seconds since the daemon started.", none,
          start_ns_ > 0 ? static_cast<double>(monotonic_ns() - start_ns_) / 1e9 : 0.0);
  if (http_) {
    const auto hc = http_->counters();
    w.counter("mvpd_http_requests_total", "HTTP requests answered (2xx and 5xx).", none,
              static_cast<double>(hc.requests));
    w.counter("mvpd_http_not_found_total", "HTTP requests answered with 404.", none,
              static_cast<double>(hc.not_found));
    w.counter("mvpd_http_bad_requests_total",
              "HTTP requests refused as malformed, oversized or not GET.", none,
              static_cast<double>(hc.bad_requests));
    w.gauge("mvpd_http_connections_open", "HTTP connections open now.", none,
            static_cast<double>(hc.connections_open));
    w.counter("mvpd_http_connections_evicted_total",
              "HTTP connections closed unanswered to make room for a new one.", none,
              static_cast<double>(hc.connections_evicted));
    w.counter("mvpd_http_connections_refused_total",
              "HTTP connections refused with 503: every open one was being answered.", none,
              static_cast<double>(hc.connections_refused));
    w.counter("mvpd_http_connections_shed_total",
              "HTTP connections closed at once: silent long after their handshake, bound reached.",
              none, static_cast<double>(hc.connections_shed));
    const char* timeouts_help =
        "HTTP connections closed for a request or answer that was too slow.";
    w.counter("mvpd_http_timeouts_total", timeouts_help, {{"phase", "head"}},
              static_cast<double>(hc.header_timeouts));
    w.counter("mvpd_http_timeouts_total", timeouts_help, {{"phase", "body"}},
              static_cast<double>(hc.body_timeouts));
    w.counter("mvpd_http_timeouts_total", timeouts_help, {{"phase", "write"}},
              static_cast<double>(hc.write_timeouts));
  }
}

}  // namespace mvpd::service
