// PosePublisher: writes pose frames, the skeleton and pipeline status to DDS.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd/transport/types.hpp"
#include "mvpd/transport/writer_identity.hpp"

namespace mvpd::transport {

struct PublisherCounters {
  std::uint64_t frames_published = 0;
  std::uint64_t frames_dropped = 0;  // publish() ran into the timeout bound (reliable only)
};

class PosePublisher {
 public:
  // Creates a participant on options.domain and one writer per topic:
  //   poses:    options.qos (reliability, KEEP_LAST depth, deadline, liveliness), volatile
  //   skeleton: reliable, TRANSIENT_LOCAL, KEEP_LAST 1, so late subscribers learn joint names
  //   status:   best effort, KEEP_LAST 1
  // Blocking: participant creation (tens of ms). Errors: kInvalidInput for bad options or a
  // Cyclone XML, QoS or topic name that Cyclone rejects (its complaint is in the message),
  // kUnavailable when DDS cannot start (e.g. no usable network interface), kResourceExhausted
  // when Cyclone runs out of resources. Every DDS return code is classified in one place
  // (transport/src/dds_error.hpp).
  // `identity` (when not empty) goes into the pose writer's USER_DATA QoS, so every participant
  // learns from discovery which host and process publishes which rig (writer_identity.hpp).
  static Result<std::unique_ptr<PosePublisher>> create(const Options& options,
                                                       const WriterIdentity& identity = {});
  ~PosePublisher();
  PosePublisher(const PosePublisher&) = delete;
  PosePublisher& operator=(const PosePublisher&) = delete;

  // Publishes one frame; sets publish_ns to monotonic_ns() when it is 0.
  // Thread-safe (serialised internally). Blocking: bounded by options.publish_timeout_ms plus the
  // time to serialise and hand the frame to the socket (about 0.05 ms for 100 persons on the
  // 2-core dev machine, 0.1-0.2 ms wall with a subscriber: docs/performance.md).
  // The pose writer is KEEP_LAST, which Cyclone DDS never throttles for slow or stalled reliable
  // readers (they lose their oldest unacknowledged frames instead); the timeout is DDS's
  // max_blocking_time and bounds any wait that remains. Errors: kTimeout when DDS reports the
  // bound was hit (the frame is dropped and counted), kResourceExhausted when DDS is
  // out of resources, kInternal for other DDS failures.
  Status publish(const PoseFrame& frame);

  // Publishes the skeleton (kept for late joiners). Same blocking bound and errors as publish().
  Status publish_skeleton(const Skeleton& skeleton);
  // Publishes a status sample; meant to be called once a second. Best effort, never waits.
  Status publish_status(const PipelineStatus& status);

  // Blocks until at least `count` pose readers are matched or `timeout` passes; returns whether
  // they were. For tools and tests that must not publish into the void. Thread-safe.
  Result<bool> wait_for_subscribers(int count, std::chrono::milliseconds timeout);
  // Waits until every reliable reader has acknowledged all pose frames (e.g. before exiting, so
  // the last frames are not lost), at most `timeout`. Never call it from the inference worker.
  // Errors: kTimeout when some reader did not acknowledge in time.
  Status flush(std::chrono::milliseconds timeout);

  // Pose readers currently matched.
  int matched_subscribers() const;

  // Other pose writers of the same rig (their user data names this publisher's rig) on this pose
  // topic and domain, as DDS discovery knows them now: Cyclone's built-in DCPSPublication topic,
  // so an mvpd started elsewhere shows up within discovery time (tens of ms on one host).
  // Non-blocking. Thread-safe. Errors: kInternal for DDS failures.
  Result<std::vector<WriterIdentity>> other_writers_of_rig() const;
  // The same, waiting up to `timeout` for discovery to show one (woken by discovery, not by
  // polling); empty when none appeared in time. Blocking. Thread-safe. Errors: kInternal.
  Result<std::vector<WriterIdentity>> wait_for_other_writers_of_rig(
      std::chrono::milliseconds timeout) const;
  // What this publisher announces (its guid filled in).
  const WriterIdentity& identity() const;

  PublisherCounters counters() const;

  struct Impl;

 private:
  explicit PosePublisher(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mvpd::transport
