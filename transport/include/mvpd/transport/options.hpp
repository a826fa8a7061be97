// Transport configuration: the checks and wire names of Options (the plain data is in
// mvpd/transport/options/options.hpp). validate() checks them, create() of a publisher or reader
// calls validate() again, so a bad value never reaches DDS.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "mvpd/base/result.hpp"
#include "mvpd/transport/options/options.hpp"

namespace mvpd::transport {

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
