// mvpctl echo | pub | stats: the pose stream from the command line (like `ros2 topic echo/pub`).
//
// Transport options come from defaults, then `--config rig.yaml` (its transport section), then
// flags. SIGINT/SIGTERM end a command cleanly (DDS entities deleted, so peers see the writer or
// reader leave at once): a cli::SignalStop, started before any DDS thread exists, turns them into
// a stop request that interrupts the reader's wait.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "mvpd/base/clock.hpp"
#include "mvpd/cli/percentile.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/cli/stop.hpp"
#include "mvpd/transport/frames.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd/transport/publisher.hpp"
#include "mvpd/transport/subscriber.hpp"
#include "mvpd/transport/synthetic.hpp"

namespace mvpd::cli {
namespace {

using Clock = std::chrono::steady_clock;
namespace tp = mvpd::transport;

// Flags shared by echo, pub and stats.
struct TransportFlags {
  std::string config_file;
  int domain = 0;
  std::string topic;
  std::string skeleton_topic;
  std::string status_topic;
  std::string reliability;
  int history = 1;
  double deadline_ms = 0;
  double liveliness_ms = 0;
  std::string xml;
  bool loopback = false;
  bool ros2 = false;
  double publish_timeout_ms = 5;
  CLI::Option* domain_opt = nullptr;
  CLI::Option* topic_opt = nullptr;
  CLI::Option* history_opt = nullptr;
  CLI::Option* deadline_opt = nullptr;
  CLI::Option* liveliness_opt = nullptr;
  CLI::Option* timeout_opt = nullptr;
};

void add_transport_flags(CLI::App* cmd, TransportFlags& f, bool publisher) {
  cmd->add_option("--config", f.config_file, "rig YAML file: use its transport section");
  f.domain_opt = cmd->add_option("--domain", f.domain, "DDS domain id (0..232)");
  f.topic_opt = cmd->add_option("--topic", f.topic, "pose topic name (default mvpd/poses)");
  cmd->add_option("--skeleton-topic", f.skeleton_topic, "skeleton topic (default mvpd/skeleton)");
  cmd->add_option("--status-topic", f.status_topic, "status topic (default mvpd/status)");
  cmd->add_option("--reliability", f.reliability, "best_effort or reliable");
  f.history_opt = cmd->add_option("--history", f.history, "KEEP_LAST history depth");
  f.deadline_opt = cmd->add_option("--deadline-ms", f.deadline_ms, "QoS deadline (0 = none)");
  f.liveliness_opt =
      cmd->add_option("--liveliness-ms", f.liveliness_ms, "QoS liveliness lease (0 = none)");
  cmd->add_option("--cyclonedds-xml", f.xml, "Cyclone DDS configuration: inline XML or a file");
  cmd->add_flag("--loopback", f.loopback,
                "keep DDS traffic on 127.0.0.1 (unicast discovery), unless --cyclonedds-xml");
  cmd->add_flag("--ros2", f.ros2, "ROS 2 topic names (rt/ prefix)");
  if (publisher) {
    f.timeout_opt = cmd->add_option("--publish-timeout-ms", f.publish_timeout_ms,
                                    "bound on how long one publish may block (reliable)");
  }
}

// Defaults <- rig file <- flags. Exits 2 with one message on any bad value. `rig_name` gets the
// rig file's name when there is one.
tp::Options resolve_options(const TransportFlags& f, std::string* rig_name = nullptr) {
  tp::Options o;
  if (!f.config_file.empty()) {
    const config::RigConfig rig = load_rig_or_fail(f.config_file, "--config");
    o = rig.transport;
    if (rig_name) *rig_name = rig.name;
  }
  if (f.domain_opt->count()) o.domain = f.domain;
  if (f.topic_opt->count()) o.pose_topic = f.topic;
  if (!f.skeleton_topic.empty()) o.skeleton_topic = f.skeleton_topic;
  if (!f.status_topic.empty()) o.status_topic = f.status_topic;
  if (!f.reliability.empty()) {
    auto r = tp::parse_reliability(f.reliability);
    if (!r.ok()) fail(kExitBadInput, "--reliability: " + r.error().message);
    o.qos.reliability = *r;
  }
  if (f.history_opt->count()) o.qos.history_depth = f.history;
  if (f.deadline_opt->count()) o.qos.deadline_ms = f.deadline_ms;
  if (f.liveliness_opt->count()) o.qos.liveliness_ms = f.liveliness_ms;
  if (!f.xml.empty()) {
    o.cyclonedds_xml = f.xml;
  } else if (f.loopback) {
    o.cyclonedds_xml = tp::kLoopbackXml;
  }
  if (f.ros2) o.ros2_compatible = true;
  if (f.timeout_opt && f.timeout_opt->count()) o.publish_timeout_ms = f.publish_timeout_ms;
  if (auto st = tp::validate(o); !st.ok()) fail(kExitBadInput, st.error().message);
  return o;
}

// Blocks SIGINT/SIGTERM and starts the thread that turns them into a stop. Call before creating
// any DDS entity, so every DDS thread inherits the blocked mask.
std::unique_ptr<SignalStop> start_signal_stop() {
  auto stop = SignalStop::start();
  if (!stop.ok()) fail(stop.error());
  return std::move(stop).value();
}

std::string json_frame(const tp::PoseFrame& f) {
  std::string s;
  s.reserve(64 + f.persons.size() * 15 * 70);
  s += fmt::format("{{\"seq\": {}, \"stamp_ns\": {}, \"publish_ns\": {}, \"rig\": {}, ", f.seq,
                   f.stamp_ns, f.publish_ns, nlohmann::json(f.rig).dump());
  s += fmt::format("\"skeleton_id\": {}, \"persons\": [", f.skeleton_id);
  for (std::size_t i = 0; i < f.persons.size(); ++i) {
    const auto& p = f.persons[i];
    s += fmt::format(
        "{}{{\"id\": {}, \"state\": \"{}\", \"age_s\": {}, \"score\": {}, \"joints\": [",
        i ? ", " : "", p.id, tp::to_string(p.state), p.age_s, p.score);
    for (std::size_t j = 0; j < p.joints.size(); ++j) {
      const auto& q = p.joints[j];
      s += fmt::format("{}{{\"x\": {}, \"y\": {}, \"z\": {}, \"confidence\": {}}}", j ? ", " : "",
                       q.x, q.y, q.z, q.confidence);
    }
    s += "]}";
  }
  s += "]}";
  return s;
}

std::string text_frame(const tp::PoseFrame& f) {
  std::string s = fmt::format("rig: {}\nseq: {}\nstamp_ns: {}\npublish_ns: {}\nskeleton_id: {}\n",
                              f.rig, f.seq, f.stamp_ns, f.publish_ns, f.skeleton_id);
  s += f.persons.empty() ? "persons: []\n" : "persons:\n";
  for (const auto& p : f.persons) {
    s += fmt::format(
        "- id: {}\n  state: {}\n  age_s: {}\n  score: {}\n  joints:  # x y z confidence (m)\n",
        p.id, tp::to_string(p.state), p.age_s, p.score);
    for (const auto& q : p.joints) {
      s += fmt::format("  - [{:.4f}, {:.4f}, {:.4f}, {:.3f}]\n", q.x, q.y, q.z, q.confidence);
    }
  }
  s += "---\n";
  return s;
}

std::string where(const tp::Options& o) {
  return fmt::format("'{}' (domain {})", tp::dds_topic_name(o, o.pose_topic), o.domain);
}

std::chrono::nanoseconds seconds_or_forever(double s) {
  if (s <= 0) return std::chrono::nanoseconds::max();
  return std::chrono::nanoseconds(static_cast<std::int64_t>(s * 1e9));
}

// ---- echo -------------------------------------------------------------------------------------

// Warns once on stderr per rig when two (or more) matched pose writers announce the same rig:
// two mvpd instances publishing one rig interleave their frames (sequence numbers jump back and
// forth). Looks only when the number of matched writers changed (a cheap status read per frame).
class DuplicateWriterWarning {
 public:
  void check(const tp::PoseReader& reader) {
    const int matched = reader.matched_publishers();
    if (matched == last_matched_) return;
    last_matched_ = matched;
    if (matched < 2) return;
    const std::vector<tp::WriterIdentity> writers = reader.matched_writers();
    for (std::size_t i = 0; i < writers.size(); ++i) {
      for (std::size_t j = i + 1; j < writers.size(); ++j) {
        if (writers[i].rig != writers[j].rig) continue;
        if (std::find(warned_.begin(), warned_.end(), writers[i].rig) != warned_.end()) continue;
        warned_.push_back(writers[i].rig);
        std::cerr << program_name() << ": warning: two publishers of rig '" << writers[i].rig
                  << "' on this topic: " << tp::describe(writers[i]) << " and "
                  << tp::describe(writers[j])
                  << "; their frames are interleaved (stop one of them)\n";
      }
    }
  }

 private:
  int last_matched_ = 0;
  std::vector<std::string> warned_;
};

struct EchoArgs {
  TransportFlags flags;
  bool json = false;
  int count = 0;
  double timeout_s = 0;
  bool skeleton = false;
  bool status = false;
};

std::string json_status(const tp::PipelineStatus& s) {
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : s.cameras) {
    nlohmann::json cam = {{"name", c.name},
                          {"fps", c.fps},
                          {"frames", c.frames},
                          {"drops", c.drops},
                          {"state", c.state}};
    // A remote camera (source: dds) also names its capture node and that node's clock offset.
    if (!c.source_host.empty() || c.source_pid != 0) {
      cam["clock_offset_ms"] = c.clock_offset_ms;
      cam["source"] = {{"host", c.source_host}, {"pid", c.source_pid}};
    }
    cams.push_back(std::move(cam));
  }
  return nlohmann::json{{"rig", s.rig},
                        {"stamp_ns", s.stamp_ns},
                        {"state", s.state},
                        {"cameras", cams},
                        {"sync_drops", s.sync_drops},
                        {"inference_fps", s.inference_fps},
                        {"inference_p50_ms", s.inference_p50_ms},
                        {"inference_p99_ms", s.inference_p99_ms},
                        {"frames_published", s.frames_published},
                        {"publish_drops", s.publish_drops}}
      .dump();
}

std::string text_status(const tp::PipelineStatus& s) {
  std::string t =
      fmt::format("rig: {}\nstamp_ns: {}\nstate: {}\ncameras:\n", s.rig, s.stamp_ns, s.state);
  for (const auto& c : s.cameras) {
    t += fmt::format("- {}: {}, {:.1f} fps, {} frames, {} drops", c.name,
                     c.state.empty() ? "?" : c.state, c.fps, c.frames, c.drops);
    if (!c.source_host.empty() || c.source_pid != 0)
      t += fmt::format(" (from {} pid {}, clock offset {:.2f} ms)", c.source_host, c.source_pid,
                       c.clock_offset_ms);
    t += "\n";
  }
  t += fmt::format(
      "sync_drops: {}\ninference: {:.1f} fps, p50 {:.1f} ms, p99 {:.1f} ms\n"
      "published: {} ({} dropped)\n---\n",
      s.sync_drops, s.inference_fps, s.inference_p50_ms, s.inference_p99_ms, s.frames_published,
      s.publish_drops);
  return t;
}

void run_echo(const EchoArgs& a) {
  const tp::Options options = resolve_options(a.flags);
  if (a.count < 0) fail(kExitBadInput, "--count must be >= 0");
  if (!(a.timeout_s >= 0)) fail(kExitBadInput, "--timeout must be >= 0");
  const auto signals = start_signal_stop();
  StopToken& stop = signals->token();
  if (a.skeleton && a.status) fail(kExitBadInput, "--skeleton and --status exclude each other");
  tp::ReaderTopics topics;
  topics.skeleton = a.skeleton;
  topics.status = a.status;
  auto reader = tp::PoseReader::create(options, topics);
  if (!reader.ok()) fail(reader.error());
  tp::PoseReader& r = **reader;
  StopCallback interrupt(stop, [&r] { r.interrupt(); });  // wakes take_*() at once
  const auto limit = seconds_or_forever(a.timeout_s);
  const auto start = Clock::now();
  auto left = [&]() -> std::chrono::nanoseconds {
    if (limit == std::chrono::nanoseconds::max()) return limit;
    return std::max(std::chrono::nanoseconds::zero(), limit - (Clock::now() - start));
  };

  if (a.skeleton) {
    auto s = r.take_skeleton(left());
    if (!s.ok()) fail(s.error());
    if (!*s) {
      if (stop.stop_requested()) return;
      fail(kExitFailure, fmt::format("no skeleton on '{}' (domain {}) within {} s",
                                     tp::dds_topic_name(options, options.skeleton_topic),
                                     options.domain, a.timeout_s));
    }
    const tp::Skeleton& k = **s;
    if (a.json) {
      nlohmann::json j = {{"rig", k.rig},
                          {"skeleton_id", k.skeleton_id},
                          {"name", k.name},
                          {"joint_names", k.joint_names}};
      j["bones"] = nlohmann::json::array();
      for (const auto& b : k.bones) j["bones"].push_back({b.joint_a, b.joint_b});
      std::cout << j.dump() << std::endl;
    } else {
      std::cout << fmt::format("rig: {}\nskeleton_id: {}\nname: {}\njoints: [{}]\nbones: {}\n",
                               k.rig, k.skeleton_id, k.name, fmt::join(k.joint_names, ", "),
                               k.bones.size());
    }
    return;
  }

  if (a.status) {
    for (int received = 0; a.count == 0 || received < a.count; ++received) {
      auto st = r.take_status(left());
      if (!st.ok()) fail(st.error());
      if (!*st) {
        if (stop.stop_requested()) return;
        fail(kExitFailure, fmt::format("no status on '{}' (domain {}) within {} s",
                                       tp::dds_topic_name(options, options.status_topic),
                                       options.domain, a.timeout_s));
      }
      std::cout << (a.json ? json_status(**st) + "\n" : text_status(**st)) << std::flush;
      if (!std::cout) return;
    }
    return;
  }

  int received = 0;
  DuplicateWriterWarning duplicates;
  while (a.count == 0 || received < a.count) {
    auto f = r.take_frame(left());
    if (!f.ok()) fail(f.error());
    duplicates.check(r);
    if (!*f) {
      if (stop.stop_requested()) return;
      fail(kExitFailure,
           received == 0
               ? fmt::format("no pose frame on {} within {} s", where(options), a.timeout_s)
               : fmt::format("only {} of {} pose frames on {} within {} s", received, a.count,
                             where(options), a.timeout_s));
    }
    std::cout << (a.json ? json_frame((*f)->frame) + "\n" : text_frame((*f)->frame));
    std::cout.flush();
    if (!std::cout) return;  // stdout closed (e.g. `| head`): nothing left to do
    ++received;
  }
}

// ---- pub --------------------------------------------------------------------------------------

struct PubArgs {
  TransportFlags flags;
  bool synthetic = false;
  int persons = 3;
  double rate = 30;
  std::uint64_t count = 0;
  std::uint64_t first_seq = 0;
  std::string rig = "synthetic";
  bool rig_set = false;
  int wait_subscribers = 0;
  double wait_timeout_s = 10;
  bool quiet = false;
};

void run_pub(const PubArgs& args) {
  PubArgs a = args;
  std::string rig_name;
  const tp::Options options = resolve_options(a.flags, &rig_name);
  if (!a.rig_set && !rig_name.empty()) a.rig = rig_name;
  if (!a.synthetic) fail(kExitBadInput, "pub needs --synthetic (the only frame source so far)");
  if (a.persons < 0 || a.persons > 1000) fail(kExitBadInput, "--persons must be in 0..1000");
  // 0 is "unpaced"; any other rate must give a period the pacer can wait (1e-300 Hz would make
  // a period past the clock's range, cast to a negative one: unpaced by accident).
  if (!(a.rate >= 0) || a.rate > 100000 || (a.rate > 0 && a.rate < 0.001))
    fail(kExitBadInput, "--rate must be 0 (as fast as possible) or 0.001..100000 Hz");
  const auto signals = start_signal_stop();
  StopToken& stop = signals->token();
  // Announces itself like the daemon does (host, pid, rig in the writer's user data), so that
  // subscribers can tell two publishers of one rig apart.
  auto publisher = tp::PosePublisher::create(options, tp::this_process_identity(a.rig));
  if (!publisher.ok()) fail(publisher.error());
  tp::PosePublisher& pub = **publisher;
  if (auto st = pub.publish_skeleton(tp::panoptic15_skeleton(a.rig)); !st.ok()) {
    fail(st.error());
  }
  if (a.wait_subscribers > 0) {
    auto ok = pub.wait_for_subscribers(
        a.wait_subscribers,
        std::chrono::milliseconds(static_cast<std::int64_t>(a.wait_timeout_s * 1000)));
    if (!ok.ok()) fail(ok.error());
    if (!*ok) {
      fail(kExitFailure, fmt::format("fewer than {} subscribers on {} after {} s",
                                     a.wait_subscribers, where(options), a.wait_timeout_s));
    }
  }
  if (!a.quiet) {
    std::cout << fmt::format("publishing on {}: rig '{}', {} persons, {} ({})", where(options),
                             a.rig, a.persons,
                             a.rate > 0 ? fmt::format("{} Hz", a.rate) : "as fast as possible",
                             tp::to_string(options.qos.reliability))
              << std::endl;
  }
  const auto period = a.rate > 0 ? std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / a.rate))
                                 : std::chrono::nanoseconds::zero();
  auto next = Clock::now();
  auto next_status = next;
  std::uint64_t sent = 0;
  while (a.count == 0 || sent < a.count) {
    if (period.count() > 0) {
      if (stop.wait_until(next)) break;
      next += period;
      // After a stall, resume the rate rather than bursting to catch up.
      if (Clock::now() > next + period) next = Clock::now();
    } else if (stop.stop_requested()) {
      break;
    }
    auto frame =
        tp::make_synthetic_frame(a.rig, a.first_seq + sent, a.persons, mvpd::monotonic_ns());
    Status st = pub.publish(frame);
    if (!st.ok() && st.error().code != ErrorCode::kTimeout) fail(st.error());
    ++sent;
    if (Clock::now() >= next_status) {
      next_status += std::chrono::seconds(1);
      tp::PipelineStatus status;
      status.rig = a.rig;
      status.stamp_ns = mvpd::monotonic_ns();
      status.state = "running";
      status.inference_fps = static_cast<float>(a.rate);
      status.frames_published = pub.counters().frames_published;
      status.publish_drops = pub.counters().frames_dropped;
      (void)pub.publish_status(status);  // best effort by design
    }
  }
  // Reliable subscribers get the last frames too (best effort: returns at once).
  if (options.qos.reliability == tp::Reliability::kReliable && !stop.stop_requested()) {
    if (auto st = pub.flush(std::chrono::seconds(5)); !st.ok()) {
      std::cerr << "mvpctl: " << st.error().message << "\n";
    }
  }
  if (!a.quiet) {
    const auto c = pub.counters();
    std::cout << fmt::format("published {} frames ({} dropped at the publish timeout)",
                             c.frames_published, c.frames_dropped)
              << std::endl;
  }
}

// ---- stats ------------------------------------------------------------------------------------

struct StatsArgs {
  TransportFlags flags;
  int count = 0;
  double duration_s = 10;
  double timeout_s = 10;
  bool json = false;
  double interval_s = 0;
};

void run_stats(const StatsArgs& a) {
  const tp::Options options = resolve_options(a.flags);
  if (a.count < 0) fail(kExitBadInput, "--count must be >= 0");
  const auto signals = start_signal_stop();
  StopToken& stop = signals->token();
  auto reader = tp::PoseReader::create(options, tp::ReaderTopics{false, false});
  if (!reader.ok()) fail(reader.error());
  tp::PoseReader& r = **reader;
  StopCallback interrupt(stop, [&r] { r.interrupt(); });  // wakes take_*() at once

  std::vector<double> latency_ms, transit_ms;
  std::uint64_t frames = 0, gaps = 0, missing = 0, restarts = 0, persons = 0;
  std::optional<std::uint64_t> last_seq;
  std::int64_t first_ns = 0, last_ns = 0;
  std::vector<double> window_ms;          // --interval: publish->receipt latencies of this interval
  std::vector<double> window_latency_ms;  // --interval: capture->receipt latencies
  std::int64_t window_start_ns = 0;
  std::uint64_t window_frames = 0;
  // The wait for the first frame is bounded by --timeout; measuring then runs --duration.
  auto deadline = Clock::now() + seconds_or_forever(a.timeout_s);
  if (a.timeout_s <= 0) deadline = Clock::time_point::max();
  DuplicateWriterWarning duplicates;
  while (a.count == 0 || frames < static_cast<std::uint64_t>(a.count)) {
    duplicates.check(r);
    const auto now = Clock::now();
    if (now >= deadline) break;
    const auto wait = deadline == Clock::time_point::max()
                          ? std::chrono::nanoseconds::max()
                          : std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - now);
    auto f = r.take_frame(wait);
    if (!f.ok()) fail(f.error());
    if (!*f) break;
    const auto& rf = **f;
    if (frames == 0) {
      first_ns = rf.receive_ns;
      deadline = a.duration_s > 0 ? Clock::now() + seconds_or_forever(a.duration_s)
                                  : Clock::time_point::max();
    }
    last_ns = rf.receive_ns;
    ++frames;
    persons += rf.frame.persons.size();
    latency_ms.push_back(static_cast<double>(rf.receive_ns - rf.frame.stamp_ns) / 1e6);
    transit_ms.push_back(static_cast<double>(rf.receive_ns - rf.frame.publish_ns) / 1e6);
    if (last_seq) {
      if (rf.frame.seq > *last_seq + 1) {
        ++gaps;
        missing += rf.frame.seq - *last_seq - 1;
      } else if (rf.frame.seq <= *last_seq) {
        ++restarts;
      }
    }
    last_seq = rf.frame.seq;
    // Live view: one line per interval of what arrived in it.
    if (a.interval_s > 0 && !a.json) {
      window_ms.push_back(transit_ms.back());
      window_latency_ms.push_back(latency_ms.back());
      const double since_s = static_cast<double>(rf.receive_ns - window_start_ns) / 1e9;
      if (frames == 1) {
        window_start_ns = rf.receive_ns;
        window_frames = frames;
      } else if (since_s >= a.interval_s) {
        // publish->receipt, then capture->receipt (what a soak watches for a slope).
        std::cout << fmt::format(
                         "{:7.1f} s  {:6.1f} Hz  p50 {:.3f} ms  p99 {:.3f} ms  gaps {}  "
                         "capture p50 {:.1f} ms  p99 {:.1f} ms\n",
                         static_cast<double>(rf.receive_ns - first_ns) / 1e9,
                         static_cast<double>(frames - window_frames) / since_s,
                         percentile(window_ms, 0.50), percentile(window_ms, 0.99), gaps,
                         percentile(window_latency_ms, 0.50), percentile(window_latency_ms, 0.99))
                  << std::flush;
        window_ms.clear();
        window_latency_ms.clear();
        window_start_ns = rf.receive_ns;
        window_frames = frames;
      }
    }
  }
  if (frames == 0) {
    if (stop.stop_requested()) return;
    fail(kExitFailure, fmt::format("no pose frame on {} within {} s", where(options), a.timeout_s));
  }
  const double span_s = static_cast<double>(last_ns - first_ns) / 1e9;
  const double rate = frames > 1 && span_s > 0 ? static_cast<double>(frames - 1) / span_s : 0;
  if (a.json) {
    nlohmann::json j = {{"frames", frames},
                        {"rate_hz", rate},
                        {"persons_mean", static_cast<double>(persons) / frames},
                        {"latency_p50_ms", percentile(latency_ms, 0.50)},
                        {"latency_p99_ms", percentile(latency_ms, 0.99)},
                        {"latency_max_ms", percentile(latency_ms, 1.0)},
                        {"transit_p50_ms", percentile(transit_ms, 0.50)},
                        {"transit_p99_ms", percentile(transit_ms, 0.99)},
                        {"gaps", gaps},
                        {"missing", missing},
                        {"restarts", restarts},
                        {"rejected", r.rejected_frames()}};
    std::cout << j.dump() << std::endl;
  } else {
    std::cout << fmt::format(
        "frames {}  rate {:.1f} Hz  persons {:.1f}\n"
        "latency capture->receipt p50 {:.3f} ms  p99 {:.3f} ms  max {:.3f} ms\n"
        "latency publish->receipt p50 {:.3f} ms  p99 {:.3f} ms\n"
        "sequence gaps {} ({} frames missing), restarts {}, refused frames {}\n",
        frames, rate, static_cast<double>(persons) / frames, percentile(latency_ms, 0.50),
        percentile(latency_ms, 0.99), percentile(latency_ms, 1.0), percentile(transit_ms, 0.50),
        percentile(transit_ms, 0.99), gaps, missing, restarts, r.rejected_frames());
  }
}

struct FramesStatsArgs {
  TransportFlags flags;
  std::string rig, camera;
  double duration_s = 10;
  double timeout_s = 30;
  bool json = false;
};

double cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
}

// Receives one camera of a capture node for --duration seconds: frames/s, MB/s, latency from the
// capture host's timestamp to reception (meaningful when both clocks are one, i.e. on one host,
// or synchronised), gaps and overflow, and this process's CPU (getrusage) per second. No
// decoding: the receiving cost of the DDS link alone (docs/performance.md#frames-over-dds).
void run_frames_stats(const FramesStatsArgs& a) {
  if (a.rig.empty() || a.camera.empty()) fail(kExitBadInput, "--rig and --camera are required");
  if (!(a.duration_s > 0)) fail(kExitBadInput, "--duration must be > 0");
  const tp::Options options = resolve_options(a.flags);
  const auto signals = start_signal_stop();
  StopToken& stop = signals->token();
  auto created = tp::FrameSubscriber::create(options);
  if (!created.ok()) fail(created.error());
  auto sub = std::move(created).value();
  auto added = sub->add_camera(a.rig, a.camera, 4);
  if (!added.ok()) fail(added.error());
  tp::FrameChannel* channel = *added;
  StopCallback interrupt(stop, [channel] { channel->interrupt(); });
  if (auto st = sub->start(); !st.ok()) fail(st.error());
  tp::CameraFrame frame;
  std::int64_t receive_ns = 0;
  const auto first_deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double>(a.timeout_s));
  while (!channel->pop(frame, std::chrono::milliseconds(100), &receive_ns)) {
    if (stop.stop_requested()) return;
    if (Clock::now() > first_deadline)
      fail(kExitFailure,
           fmt::format("no frame of rig '{}' camera '{}' on '{}' within {} s", a.rig, a.camera,
                       tp::dds_topic_name(options, options.frames_topic), a.timeout_s));
  }
  const tp::FrameChannelStats start = channel->stats();
  const double cpu0 = cpu_seconds();
  const auto t0 = Clock::now();
  const auto end =
      t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(a.duration_s));
  std::vector<double> latency_ms;
  std::uint64_t frames = 0, bytes = 0;
  std::string encoding;
  while (Clock::now() < end && !stop.stop_requested()) {
    if (!channel->pop(frame, std::chrono::milliseconds(100), &receive_ns)) continue;
    ++frames;
    bytes += frame.data.size();
    latency_ms.push_back((receive_ns - frame.host_ts_ns) / 1e6);
    encoding = frame.encoding == tp::FrameEncoding::kJpeg ? "jpeg" : "raw";
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  const double cpu = cpu_seconds() - cpu0;
  const tp::FrameChannelStats st = channel->stats();
  const std::uint64_t gaps = st.seq_gaps - start.seq_gaps;
  const std::uint64_t overflow = st.overflow - start.overflow;
  const double fps = frames / wall, mbps = bytes / wall / 1e6;
  if (a.json) {
    std::cout << nlohmann::json{{"frames", frames},
                                {"fps", fps},
                                {"encoding", encoding},
                                {"bytes_per_frame", frames ? bytes / frames : 0},
                                {"mb_per_s", mbps},
                                {"latency_p50_ms", percentile(latency_ms, 0.5)},
                                {"latency_p99_ms", percentile(latency_ms, 0.99)},
                                {"latency_max_ms", percentile(latency_ms, 1.0)},
                                {"seq_gaps", gaps},
                                {"overflow", overflow},
                                {"cpu_percent", 100.0 * cpu / wall}}
                     .dump()
              << std::endl;
  } else {
    std::cout << fmt::format(
        "frames {} ({:.1f}/s, {})  {:.1f} MB/s ({} bytes/frame)\n"
        "latency capture host -> receipt p50 {:.2f} ms  p99 {:.2f} ms  max {:.2f} ms\n"
        "lost: {} sequence gaps, {} queue overflow  |  CPU {:.1f} % of one core\n",
        frames, fps, encoding, mbps, frames ? bytes / frames : 0, percentile(latency_ms, 0.5),
        percentile(latency_ms, 0.99), percentile(latency_ms, 1.0), gaps, overflow,
        100.0 * cpu / wall);
  }
}

}  // namespace

void add_transport_commands(CLI::App& app) {
  static EchoArgs echo;
  CLI::App* e = app.add_subcommand("echo", describe("echo"));
  add_transport_flags(e, echo.flags, false);
  e->add_flag("--json", echo.json, "one JSON object per line");
  e->add_option("--count", echo.count, "exit 0 after this many frames (0 = run until stopped)");
  e->add_option("--timeout", echo.timeout_s,
                "exit 1 when --count frames have not arrived within this many seconds (0 = none)");
  e->add_flag("--skeleton", echo.skeleton, "print the (transient-local) skeleton and exit");
  e->add_flag("--status", echo.status, "print pipeline status samples instead of pose frames");
  e->callback([] { run_echo(echo); });

  static PubArgs pub;
  CLI::App* p = app.add_subcommand("pub", describe("pub"));
  add_transport_flags(p, pub.flags, true);
  p->add_flag("--synthetic", pub.synthetic, "publish synthetic persons (required)");
  p->add_option("--persons", pub.persons, "persons per frame")->capture_default_str();
  p->add_option("--rate", pub.rate, "frames per second (0 = as fast as possible)")
      ->capture_default_str();
  p->add_option("--count", pub.count, "frames to publish (0 = until stopped)");
  p->add_option("--first-seq", pub.first_seq, "sequence number of the first frame");
  p->add_option("--rig", pub.rig, "rig name in the frames (default: the --config rig's name)")
      ->capture_default_str()
      ->each([](const std::string&) { pub.rig_set = true; });
  p->add_option("--wait-subscribers", pub.wait_subscribers,
                "before publishing, wait for this many pose subscribers");
  p->add_option("--wait-timeout", pub.wait_timeout_s, "seconds --wait-subscribers may wait")
      ->capture_default_str();
  p->add_flag("--quiet", pub.quiet, "no start and summary lines on stdout");
  p->callback([] { run_pub(pub); });

  static StatsArgs stats;
  CLI::App* s = app.add_subcommand("stats", describe("stats"));
  add_transport_flags(s, stats.flags, false);
  s->add_option("--count", stats.count, "stop after this many frames (0 = use --duration)");
  s->add_option("--duration", stats.duration_s, "seconds to measure after the first frame")
      ->capture_default_str();
  s->add_option("--timeout", stats.timeout_s, "seconds to wait for the first frame (0 = forever)")
      ->capture_default_str();
  s->add_flag("--json", stats.json, "print the summary as one JSON object");
  s->add_option("--interval", stats.interval_s,
                "also print rate and latency every this many seconds (text output only)");
  s->callback([] { run_stats(stats); });

  static FramesStatsArgs frames;
  CLI::App* f = app.add_subcommand("frames-stats", describe("frames-stats"));
  add_transport_flags(f, frames.flags, false);
  f->add_option("--rig", frames.rig, "the capture node's rig name")->required();
  f->add_option("--camera", frames.camera, "the camera's name on the capture node")->required();
  f->add_option("--duration", frames.duration_s, "seconds to measure after the first frame")
      ->capture_default_str();
  f->add_option("--timeout", frames.timeout_s, "seconds to wait for the first frame")
      ->capture_default_str();
  f->add_flag("--json", frames.json, "print the summary as one JSON object");
  f->callback([] { run_frames_stats(frames); });
}

}  // namespace mvpd::cli
