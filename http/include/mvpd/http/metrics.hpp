// Prometheus text exposition format 0.0.4: a small registry of collectors that fill counters,
// gauges and histograms (with labels) at scrape time, and the renderer.
//
// Values are read from the counters the program keeps anyway, at the moment of the scrape: a
// collector copies them in, so there is no second bookkeeping that could drift from the log and
// the status topic.
//
//   mvpd::http::MetricsRegistry registry;
//   registry.add([&](mvpd::http::MetricsWriter& w) {
//     w.counter("mvpd_frames_total", "Frames delivered by the camera.", {{"camera", "cam0"}}, n);
//     w.gauge("mvpd_uptime_seconds", "Seconds since the daemon started.", {}, up);
//   });
//   server.get("/metrics", [&](const mvpd::http::Request&) {
//     return mvpd::http::Response{200, mvpd::http::kMetricsContentType, registry.render()};
//   });
//
// Names follow Prometheus' rules ([a-zA-Z_:][a-zA-Z0-9_:]*, labels [a-zA-Z_][a-zA-Z0-9_]* not
// starting with "__"); counters must end in _total. A sample that breaks a rule, or a name used
// again with another type or help, is a bug in the caller: it is left out and logged (error), so
// the page stays valid. Label values and help texts are escaped as the format requires.
//
// Thread safety: add() before render() is first called; render() from any thread (collectors
// run on the caller's thread and must be thread-safe themselves). A MetricsWriter is used by one
// thread.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mvpd::http {

inline constexpr const char* kMetricsContentType = "text/plain; version=0.0.4; charset=utf-8";

using Labels = std::vector<std::pair<std::string, std::string>>;

// Cumulative buckets, as Prometheus exposes them.
struct HistogramSample {
  std::vector<double> upper_bounds;       // ascending, finite (the +Inf bucket is `count`)
  std::vector<std::uint64_t> cumulative;  // observations <= upper_bounds[i]; non-decreasing
  std::uint64_t count = 0;                // all observations
  double sum = 0;                         // of all observations, in the metric's base unit
};

class MetricsWriter {
 public:
  void counter(std::string_view name, std::string_view help, const Labels& labels, double value);
  void gauge(std::string_view name, std::string_view help, const Labels& labels, double value);
  // `name` without a suffix: writes name_bucket{le=...}, name_sum, name_count.
  void histogram(std::string_view name, std::string_view help, const Labels& labels,
                 const HistogramSample& sample);

  // The text: families in the order of their first sample, one HELP and TYPE line each.
  std::string text() const;

 private:
  struct Family {
    std::string type, help;
    std::vector<std::string> lines;
  };
  Family* family(std::string_view name, std::string_view help, const char* type);

  std::vector<std::string> order_;
  std::map<std::string, Family, std::less<>> families_;
};

class MetricsRegistry {
 public:
  using Collector = std::function<void(MetricsWriter&)>;
  void add(Collector collector);
  // Runs every collector in order and renders the result.
  std::string render() const;

 private:
  std::vector<Collector> collectors_;
};

// The float format of the exposition: shortest round-trip decimal, "+Inf", "-Inf", "NaN".
std::string format_metric_value(double value);

}  // namespace mvpd::http
