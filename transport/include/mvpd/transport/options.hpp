// Transport configuration: domain, topic names, QoS and the Cyclone DDS XML pass-through. The
// rig YAML's `transport:` section (config::TransportConfig) maps onto Options one to one; mvpctl
// builds Options from flags. Options are plain data: validate() checks them, create() of a
// publisher or reader calls validate() again, so a bad value never reaches DDS.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "mvpd/base/result.hpp"

namespace mvpd::transport {

enum class Reliability { kBestEffort, kReliable };

struct Qos {
  // Best effort by default: a live pose stream prefers the newest frame over a retransmission.
  Reliability reliability = Reliability::kBestEffort;
  int history_depth = 1;     // KEEP_LAST depth of writers and readers, 1..kMaxHistoryDepth
  double deadline_ms = 0;    // 0 = infinite; otherwise a frame is promised at least this often
  double liveliness_ms = 0;  // 0 = infinite lease; otherwise AUTOMATIC liveliness, this lease
};

inline constexpr int kMaxDomainId = 232;  // highest id whose RTPS port numbers fit in 16 bits
inline constexpr int kMaxHistoryDepth = 100000;
inline constexpr double kMaxPublishTimeoutMs = 1000;

struct Options {
  int domain = 0;
  std::string pose_topic = "mvpd/poses";
  std::string skeleton_topic = "mvpd/skeleton";
  std::string status_topic = "mvpd/status";
  std::string preview_topic = "mvpd/preview";  // camera previews (PreviewPublisher), keyed
  std::string frames_topic = "mvpd/frames";    // camera frames (FramePublisher), keyed
  // Adds ROS 2's "rt/" prefix to the DDS topic names so `ros2 topic echo /mvpd/poses` finds the
  // stream. The type names are ROS 2 style (mvpd_msgs::msg::dds_::PoseFrame_) either way.
  bool ros2_compatible = false;
  Qos qos;
  // Cyclone DDS configuration passed through as is: inline XML (starts with '<'), "file://PATH"
  // or a path of an existing file. Empty: Cyclone's default, or the CYCLONEDDS_URI environment
  // variable when set. Applies to the whole domain of this process: the first participant on a
  // domain decides it (DDS creates one domain instance per id and process).
  std::string cyclonedds_xml;
  // Upper bound on how long PosePublisher::publish() may block the caller when reliable
  // delivery waits for acknowledgements (DDS max_blocking_time). A frame that cannot be queued
  // in time is dropped and counted. 0 < timeout <= kMaxPublishTimeoutMs.
  double publish_timeout_ms = 5;
};

// Parses "best_effort" / "best-effort" / "reliable" (case-sensitive, like the YAML keys).
Result<Reliability> parse_reliability(std::string_view word);
const char* to_string(Reliability reliability);

// Checks every field; the message names the field ("transport.domain: 300 is out of range
// 0..232"). Does not parse the XML: Cyclone does that when the participant is created, and its
// complaint becomes the error of create().
Status validate(const Options& options);

// DDS topic names as they go on the wire ("rt/" prefix when ros2_compatible).
std::string dds_topic_name(const Options& options, const std::string& topic);

// A Cyclone DDS configuration that keeps all traffic on 127.0.0.1 with unicast discovery
// (no multicast at all): for tests, demos and single-host deployments.
extern const char* const kLoopbackXml;

}  // namespace mvpd::transport
