// The one place where the rig YAML's transport section (config::TransportConfig) becomes
// transport::Options. The mvpd daemon, mvpctl-transport and mvpctl-view use it. Header-only
// (mvpd::transport_rig, transport/rig/): it sits beside mvpd::transport, not in it, because the
// installed client library (mvpd::transport) must not depend on the rig schema.
#pragma once

#include "mvpd/config/rig.hpp"
#include "mvpd/transport/options.hpp"

namespace mvpd::transport {

inline Options to_transport_options(const config::TransportConfig& c) {
  Options o;
  o.domain = c.domain;
  o.pose_topic = c.pose_topic;
  o.skeleton_topic = c.skeleton_topic;
  o.status_topic = c.status_topic;
  o.preview_topic = c.preview_topic;
  o.frames_topic = c.frames_topic;
  o.ros2_compatible = c.ros2_compatible;
  o.qos.reliability = c.qos.reliability == config::Reliability::kReliable
                          ? Reliability::kReliable
                          : Reliability::kBestEffort;
  o.qos.history_depth = c.qos.history_depth;
  o.qos.deadline_ms = c.qos.deadline_ms;
  o.qos.liveliness_ms = c.qos.liveliness_ms;
  o.cyclonedds_xml = c.cyclonedds_xml;
  o.publish_timeout_ms = c.publish_timeout_ms;
  return o;
}

}  // namespace mvpd::transport
