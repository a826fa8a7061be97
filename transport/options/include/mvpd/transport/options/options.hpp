// What a program asks of transport: the DDS domain, the topic names, the QoS and the Cyclone DDS
// XML pass-through. Transport owns these types; config/ parses the rig YAML's `transport:`
// section into them (config::TransportConfig is an Options with the rig's own extra), mvpctl
// builds them from flags. Header-only and standard-library-only, so that the bottom layer
// (config) can include it without linking transport; validate() and the names of the wire are in
// mvpd/transport/options.hpp. Plain data; thread safety as for any value type.
#pragma once

#include <string>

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

}  // namespace mvpd::transport
