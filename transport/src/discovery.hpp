// What DDS discovery says about pose writers: the identity in a writer's USER_DATA QoS and the
// built-in DCPSPublication topic (every writer this participant has discovered, local ones
// included), for PosePublisher::other_writers_of_rig() and PoseReader::matched_writers().
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "dds_entity.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/transport/writer_identity.hpp"

namespace mvpd::transport::detail {

// Puts encode_user_data(identity) into `qos` (USER_DATA). An empty identity sets nothing.
// Errors: kInvalidInput when the bytes exceed kMaxUserDataBytes (a rig name too long for DDS).
Status set_identity(dds_qos_t* qos, const WriterIdentity& identity);

// The identity in a discovered endpoint's QoS (nullopt when its user data is not ours), with
// its GUID filled in.
std::optional<WriterIdentity> identity_of(const dds_builtintopic_endpoint_t& endpoint);

std::string guid_hex(const dds_guid_t& guid);

// A reader of the built-in DCPSPublication topic of a participant.
class PublicationWatch {
 public:
  static Result<PublicationWatch> create(dds_entity_t participant);
  // Alive writers on DDS topic `topic_name` whose user data is an mvpd identity, except the
  // writer with GUID `exclude` (this process's own). Non-blocking: reads the discovery cache.
  Result<std::vector<WriterIdentity>> writers(const std::string& topic_name,
                                              const dds_guid_t* exclude) const;
  // Blocks until the discovery cache holds a sample that writers() has not read yet (a writer
  // discovered, changed or gone) or `timeout` passes; returns whether one came. Woken by a DDS
  // waitset, never by polling. Errors: DDS failures, classified.
  Result<bool> wait_for_news(std::chrono::nanoseconds timeout) const;

 private:
  DdsEntity reader_;
};

}  // namespace mvpd::transport::detail
