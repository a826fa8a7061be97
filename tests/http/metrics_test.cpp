// The Prometheus text exposition (mvpd/http/metrics.hpp): exact text for counters, gauges and
// histograms with labels, escaping, rejected names, and promtool's verdict on the output.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "mvpd/http/metrics.hpp"
#include "mvpd_test/process.hpp"

namespace {

using mvpd::http::HistogramSample;
using mvpd::http::MetricsRegistry;
using mvpd::http::MetricsWriter;

// Families are grouped under one HELP/TYPE pair in first-use order, samples keep their labels,
// histograms have cumulative _bucket lines ending in +Inf plus _sum and _count. Catches any
// drift from text format 0.0.4.
TEST(Metrics, RendersFamiliesExactly) {
  MetricsRegistry registry;
  registry.add([](MetricsWriter& w) {
    w.counter("mvpd_camera_frames_total", "Frames delivered.", {{"camera", "a"}}, 10);
    w.gauge("mvpd_uptime_seconds", "Uptime.", {}, 1.5);
    w.counter("mvpd_camera_frames_total", "Frames delivered.", {{"camera", "b"}}, 20);
  });
  registry.add([](MetricsWriter& w) {
    HistogramSample h;
    h.upper_bounds = {0.001, 0.5};
    h.cumulative = {1, 3};
    h.count = 4;
    h.sum = 2.25;
    w.histogram("mvpd_latency_seconds", "Latency.", {{"stage", "total"}}, h);
  });
  EXPECT_EQ(registry.render(),
            "# HELP mvpd_camera_frames_total Frames delivered.\n"
            "# TYPE mvpd_camera_frames_total counter\n"
            "mvpd_camera_frames_total{camera=\"a\"} 10\n"
            "mvpd_camera_frames_total{camera=\"b\"} 20\n"
            "# HELP mvpd_uptime_seconds Uptime.\n"
            "# TYPE mvpd_uptime_seconds gauge\n"
            "mvpd_uptime_seconds 1.5\n"
            "# HELP mvpd_latency_seconds Latency.\n"
            "# TYPE mvpd_latency_seconds histogram\n"
            "mvpd_latency_seconds_bucket{stage=\"total\",le=\"0.001\"} 1\n"
            "mvpd_latency_seconds_bucket{stage=\"total\",le=\"0.5\"} 3\n"
            "mvpd_latency_seconds_bucket{stage=\"total\",le=\"+Inf\"} 4\n"
            "mvpd_latency_seconds_sum{stage=\"total\"} 2.25\n"
            "mvpd_latency_seconds_count{stage=\"total\"} 4\n");
}

// Label values escape backslash, quote and newline; HELP escapes backslash and newline; special
// floats print as Prometheus spells them. Catches a camera name that would break the page.
TEST(Metrics, EscapesAndSpecialValues) {
  MetricsWriter w;
  w.gauge("g", "a \\ b\nc \"q\"", {{"camera", "x\"y\\z\nw"}},
          std::numeric_limits<double>::infinity());
  w.gauge("h", "h", {}, -std::numeric_limits<double>::infinity());
  w.gauge("n", "n", {}, std::nan(""));
  w.gauge("big", "b", {}, 12345678901234.0);
  EXPECT_EQ(w.text(),
            "# HELP g a \\\\ b\\nc \"q\"\n# TYPE g gauge\ng{camera=\"x\\\"y\\\\z\\nw\"} +Inf\n"
            "# HELP h h\n# TYPE h gauge\nh -Inf\n"
            "# HELP n n\n# TYPE n gauge\nn NaN\n"
            "# HELP big b\n# TYPE big gauge\nbig 12345678901234\n");
}

// Invalid metric or label names, counters without _total, a name reused with another type, a
// reserved "le" label and unordered buckets are left out, so the page stays valid. Catches a
// coding slip that would make Prometheus reject the whole scrape.
TEST(Metrics, LeavesOutInvalidSamples) {
  MetricsWriter w;
  w.counter("bad name_total", "x", {}, 1);
  w.counter("frames", "x", {}, 1);
  w.gauge("ok", "x", {{"__reserved", "v"}}, 1);
  w.gauge("ok", "x", {{"1abc", "v"}}, 1);
  w.gauge("ok", "x", {}, 2);
  w.counter("ok", "x", {}, 3);  // wrong type: a counter would also need _total
  w.gauge("ok", "other help", {}, 4);
  HistogramSample h;
  h.upper_bounds = {1, 0.5};
  h.cumulative = {1, 2};
  h.count = 2;
  w.histogram("hist", "x", {}, h);
  HistogramSample le;
  le.count = 0;
  w.histogram("hist2", "x", {{"le", "1"}}, le);
  EXPECT_EQ(w.text(), "# HELP ok x\n# TYPE ok gauge\nok 2\n");
}

// promtool (Debian's prometheus package) accepts what the writer produces, lint included.
// Catches format errors the exact-text tests above did not foresee.
TEST(Metrics, PromtoolAcceptsTheOutput) {
  if (!std::filesystem::exists("/usr/bin/promtool"))
    GTEST_SKIP() << "promtool not installed (Debian package prometheus)";
  MetricsWriter w;
  w.counter("mvpd_camera_frames_total", "Frames delivered by each camera.", {{"camera", "c\"1"}},
            10);
  w.gauge("mvpd_process_resident_memory_bytes", "Resident set size.", {}, 1 << 20);
  HistogramSample h;
  h.upper_bounds = {0.001, 0.002, 0.004};
  h.cumulative = {0, 2, 2};
  h.count = 3;
  h.sum = 0.1;
  w.histogram("mvpd_inference_duration_seconds", "Inference time.", {{"stage", "total"}}, h);
  mvpd_test::TempDir dir;
  const std::string file = dir.write("metrics.txt", w.text());
  auto r = mvpd_test::run({"/bin/sh", "-c", "/usr/bin/promtool check metrics < " + file});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.out + r.err, "") << "promtool lint findings";
}

}  // namespace
