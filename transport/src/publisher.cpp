#include "mvpd/transport/publisher.hpp"

#include <atomic>
#include <mutex>
#include <optional>

#include "convert.hpp"
#include "discovery.hpp"
#include "participant.hpp"

namespace mvpd::transport {

using detail::DdsEntity;

struct PosePublisher::Impl {
  Options options;
  detail::Participant participant;
  DdsEntity pose_topic, skeleton_topic, status_topic;
  DdsEntity pose_writer, skeleton_writer, status_writer;
  WriterIdentity identity;  // in the pose writer's user data; guid = the pose writer's
  dds_guid_t pose_guid{};
  std::optional<detail::PublicationWatch> publications;  // DCPSPublication, when identity given
  mutable std::mutex discovery_mutex;                    // one dds_read of it at a time

  std::mutex pose_mutex;  // one publish() at a time: guards pose_scratch
  detail::PoseScratch pose_scratch;
  std::atomic<std::uint64_t> published{0};
  std::atomic<std::uint64_t> dropped{0};
  std::mutex other_mutex;  // skeleton and status scratch
  detail::SkeletonScratch skeleton_scratch;
  detail::StatusScratch status_scratch;

  explicit Impl(detail::Participant p) : participant(std::move(p)) {}
};

namespace {

Result<DdsEntity> make_topic(dds_entity_t participant, const dds_topic_descriptor_t* desc,
                             const std::string& name) {
  // The topic name comes from the user's transport configuration.
  return detail::checked(dds_create_topic(participant, desc, name.c_str(), nullptr, nullptr),
                         "cannot create DDS topic '" + name + "'", detail::DdsInput::kUserConfig);
}

Result<DdsEntity> make_writer(dds_entity_t participant, dds_entity_t topic, const Options& options,
                              detail::TopicKind kind, const WriterIdentity& identity = {}) {
  detail::DdsQos qos;
  detail::fill_qos(qos.get(), options, kind, /*for_writer=*/true);
  MVPD_TRY(detail::set_identity(qos.get(), identity));
  // The QoS holds the user's reliability, history, deadline and liveliness settings.
  return detail::checked(dds_create_writer(participant, topic, qos.get(), nullptr),
                         "cannot create DDS writer", detail::DdsInput::kUserConfig);
}

Status write_result(dds_return_t rc, const char* what, std::atomic<std::uint64_t>* dropped) {
  if (rc == DDS_RETCODE_OK) return {};
  Error e = detail::classify_dds(rc, std::string("cannot publish ") + what);
  if (e.code == ErrorCode::kTimeout) {
    // The writer blocked for publish_timeout_ms on a full reliable history: the frame is lost.
    if (dropped) ++*dropped;
    e.message = std::string(what) +
                " dropped: reliable delivery did not catch up within the publish timeout";
  }
  return e;
}

}  // namespace

Result<std::unique_ptr<PosePublisher>> PosePublisher::create(const Options& options,
                                                             const WriterIdentity& identity) {
  MVPD_ASSIGN_OR_RETURN(auto participant, detail::Participant::create(options));
  auto impl = std::make_unique<Impl>(std::move(participant));
  impl->options = options;
  const dds_entity_t pp = impl->participant.get();
  MVPD_ASSIGN_OR_RETURN(impl->pose_topic, make_topic(pp, &mvpd_msgs_msg_dds__PoseFrame__desc,
                                                     dds_topic_name(options, options.pose_topic)));
  MVPD_ASSIGN_OR_RETURN(impl->skeleton_topic,
                        make_topic(pp, &mvpd_msgs_msg_dds__Skeleton__desc,
                                   dds_topic_name(options, options.skeleton_topic)));
  MVPD_ASSIGN_OR_RETURN(impl->status_topic,
                        make_topic(pp, &mvpd_msgs_msg_dds__PipelineStatus__desc,
                                   dds_topic_name(options, options.status_topic)));
  impl->identity = identity;
  if (!identity.empty()) {
    // Before the writer: discovery of the others starts as early as possible.
    MVPD_ASSIGN_OR_RETURN(auto watch, detail::PublicationWatch::create(pp));
    impl->publications.emplace(std::move(watch));
  }
  MVPD_ASSIGN_OR_RETURN(impl->pose_writer, make_writer(pp, impl->pose_topic.get(), options,
                                                       detail::TopicKind::kPoses, identity));
  if (dds_return_t rc = dds_get_guid(impl->pose_writer.get(), &impl->pose_guid); rc < 0) {
    return detail::classify_dds(rc, "cannot get the DDS writer's GUID");
  }
  impl->identity.guid = detail::guid_hex(impl->pose_guid);
  MVPD_ASSIGN_OR_RETURN(impl->skeleton_writer, make_writer(pp, impl->skeleton_topic.get(), options,
                                                           detail::TopicKind::kSkeleton));
  MVPD_ASSIGN_OR_RETURN(impl->status_writer, make_writer(pp, impl->status_topic.get(), options,
                                                         detail::TopicKind::kStatus));
  return std::unique_ptr<PosePublisher>(new PosePublisher(std::move(impl)));
}

PosePublisher::PosePublisher(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PosePublisher::~PosePublisher() = default;

Status PosePublisher::publish(const PoseFrame& frame) {
  std::lock_guard<std::mutex> lock(impl_->pose_mutex);
  mvpd_msgs_msg_dds__PoseFrame_ wire{};
  detail::to_wire(frame, impl_->pose_scratch, wire);
  if (wire.publish_ns == 0) wire.publish_ns = monotonic_ns();
  Status st =
      write_result(dds_write(impl_->pose_writer.get(), &wire), "pose frame", &impl_->dropped);
  if (st.ok()) ++impl_->published;
  return st;
}

Status PosePublisher::publish_skeleton(const Skeleton& skeleton) {
  std::lock_guard<std::mutex> lock(impl_->other_mutex);
  mvpd_msgs_msg_dds__Skeleton_ wire{};
  detail::to_wire(skeleton, impl_->skeleton_scratch, wire);
  return write_result(dds_write(impl_->skeleton_writer.get(), &wire), "skeleton", nullptr);
}

Status PosePublisher::publish_status(const PipelineStatus& status) {
  std::lock_guard<std::mutex> lock(impl_->other_mutex);
  mvpd_msgs_msg_dds__PipelineStatus_ wire{};
  detail::to_wire(status, impl_->status_scratch, wire);
  return write_result(dds_write(impl_->status_writer.get(), &wire), "status", nullptr);
}

int PosePublisher::matched_subscribers() const {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(impl_->pose_writer.get(), &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

Result<bool> PosePublisher::wait_for_subscribers(int count, std::chrono::milliseconds timeout) {
  const dds_entity_t writer = impl_->pose_writer.get();
  MVPD_ASSIGN_OR_RETURN(
      DdsEntity waitset,
      detail::checked(dds_create_waitset(impl_->participant.get()), "cannot create DDS waitset"));
  // The attached writer triggers the waitset on a PUBLICATION_MATCHED change; reading the status
  // in matched_subscribers() resets it, so every wake-up is a new change, never a busy loop.
  dds_return_t rc = dds_set_status_mask(writer, DDS_PUBLICATION_MATCHED_STATUS);
  if (rc < 0) return detail::classify_dds(rc, "cannot watch subscribers");
  rc = dds_waitset_attach(waitset.get(), writer, 0);
  if (rc < 0) return detail::classify_dds(rc, "cannot watch subscribers");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (matched_subscribers() >= count) {
      dds_waitset_detach(waitset.get(), writer);
      return true;
    }
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::steady_clock::duration::zero()) break;
    rc = dds_waitset_wait(waitset.get(), nullptr, 0,
                          std::chrono::duration_cast<std::chrono::nanoseconds>(left).count());
    if (rc < 0) return detail::classify_dds(rc, "waiting for subscribers");
  }
  dds_waitset_detach(waitset.get(), writer);
  return false;
}

Status PosePublisher::flush(std::chrono::milliseconds timeout) {
  const dds_return_t rc =
      dds_wait_for_acks(impl_->pose_writer.get(),
                        std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count());
  if (rc == DDS_RETCODE_OK) return {};
  Error e = detail::classify_dds(rc, "waiting for acknowledgements");
  if (e.code == ErrorCode::kTimeout)
    e.message = "pose frames not acknowledged by every reader in time";
  return e;
}

Result<std::vector<WriterIdentity>> PosePublisher::other_writers_of_rig() const {
  if (!impl_->publications) return std::vector<WriterIdentity>{};
  std::lock_guard<std::mutex> lock(impl_->discovery_mutex);
  MVPD_ASSIGN_OR_RETURN(
      std::vector<WriterIdentity> all,
      impl_->publications->writers(dds_topic_name(impl_->options, impl_->options.pose_topic),
                                   &impl_->pose_guid));
  std::vector<WriterIdentity> same_rig;
  for (auto& w : all)
    if (w.rig == impl_->identity.rig) same_rig.push_back(std::move(w));
  return same_rig;
}

Result<std::vector<WriterIdentity>> PosePublisher::wait_for_other_writers_of_rig(
    std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    MVPD_ASSIGN_OR_RETURN(std::vector<WriterIdentity> others, other_writers_of_rig());
    const auto left = deadline - std::chrono::steady_clock::now();
    if (!others.empty() || !impl_->publications ||
        left <= std::chrono::steady_clock::duration::zero())
      return others;
    // Not under discovery_mutex: the wait only watches the reader.
    MVPD_ASSIGN_OR_RETURN(bool news,
                          impl_->publications->wait_for_news(
                              std::chrono::duration_cast<std::chrono::nanoseconds>(left)));
    (void)news;  // a timeout ends the loop on the deadline check above
  }
}

const WriterIdentity& PosePublisher::identity() const {
  return impl_->identity;
}

PublisherCounters PosePublisher::counters() const {
  return PublisherCounters{impl_->published.load(), impl_->dropped.load()};
}

}  // namespace mvpd::transport
