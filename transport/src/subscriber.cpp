#include "mvpd/transport/subscriber.hpp"

#include <spdlog/spdlog.h>

#include <atomic>

#include "convert.hpp"
#include "discovery.hpp"
#include "participant.hpp"

namespace mvpd::transport {

using detail::DdsEntity;

namespace {

struct TopicReader {
  DdsEntity topic;
  DdsEntity reader;
  DdsEntity condition;  // read condition: any sample present
  DdsEntity waitset;    // condition + the interrupt guard
};

}  // namespace

struct PoseReader::Impl {
  detail::Participant participant;
  DdsEntity guard;    // set by interrupt(); attached to every waitset
  DdsEntity any_set;  // all read conditions + guard, for wait()
  TopicReader poses, skeleton, status, preview;
  std::atomic<bool> interrupted{false};
  std::atomic<std::uint64_t> rejected_frames{0};    // pose samples from_wire() refused
  std::atomic<std::uint64_t> rejected_previews{0};  // preview samples from_wire() refused

  explicit Impl(detail::Participant p) : participant(std::move(p)) {}
};

namespace {

Status open_topic(PoseReader::Impl& impl, TopicReader& out, const dds_topic_descriptor_t* desc,
                  const Options& options, const std::string& topic, detail::TopicKind kind) {
  const dds_entity_t pp = impl.participant.get();
  const std::string name = dds_topic_name(options, topic);
  MVPD_ASSIGN_OR_RETURN(
      out.topic,
      detail::checked(dds_create_topic(pp, desc, name.c_str(), nullptr, nullptr),
                      "cannot create DDS topic '" + name + "'", detail::DdsInput::kUserConfig));
  detail::DdsQos qos;
  detail::fill_qos(qos.get(), options, kind, /*for_writer=*/false);
  MVPD_ASSIGN_OR_RETURN(out.reader,
                        detail::checked(dds_create_reader(pp, out.topic.get(), qos.get(), nullptr),
                                        "cannot create DDS reader for '" + name + "'",
                                        detail::DdsInput::kUserConfig));
  MVPD_ASSIGN_OR_RETURN(out.condition,
                        detail::checked(dds_create_readcondition(out.reader.get(), DDS_ANY_STATE),
                                        "cannot create DDS read condition"));
  MVPD_ASSIGN_OR_RETURN(out.waitset,
                        detail::checked(dds_create_waitset(pp), "cannot create DDS waitset"));
  for (dds_entity_t ws : {out.waitset.get(), impl.any_set.get()}) {
    dds_return_t rc = dds_waitset_attach(ws, out.condition.get(), 0);
    if (rc < 0) return detail::classify_dds(rc, "cannot attach DDS condition");
  }
  dds_return_t rc = dds_waitset_attach(out.waitset.get(), impl.guard.get(), 0);
  if (rc < 0) return detail::classify_dds(rc, "cannot attach DDS guard");
  return {};
}

// Waits on `waitset` for at most `timeout`; true when something triggered.
Result<bool> wait_on(dds_entity_t waitset, std::chrono::nanoseconds timeout) {
  const dds_duration_t t =
      timeout == std::chrono::nanoseconds::max() ? DDS_INFINITY : timeout.count();
  dds_return_t rc = dds_waitset_wait(waitset, nullptr, 0, t);
  if (rc < 0) return detail::classify_dds(rc, "DDS wait failed");
  return rc > 0;
}

// Pose frames are validated by from_wire() (a Result); the other types cannot be invalid.
template <typename T>
Result<T> as_result(T value) {
  return value;
}
template <typename T>
Result<T> as_result(Result<T> value) {
  return value;
}

// Takes one valid sample from `tr` and converts it, skipping the data-less samples DDS
// delivers when a writer disappears and the samples from_wire() refuses (counted in `rejected`;
// a peer with another version of the IDL or a broken writer must not stop the stream, nor
// flood the log: the first refusal and every 1000th are logged). nullopt when the reader is
// empty.
template <typename Wire, typename Out>
Result<std::optional<Out>> take_one(const TopicReader& tr, std::atomic<std::uint64_t>& rejected) {
  while (true) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info[1];
    dds_return_t n = dds_take(tr.reader.get(), samples, info, 1, 1);
    if (n < 0) return detail::classify_dds(n, "DDS take failed");
    if (n == 0) return std::optional<Out>();
    std::optional<Out> out;
    if (info[0].valid_data) {
      Result<Out> converted = as_result(detail::from_wire(*static_cast<const Wire*>(samples[0])));
      if (converted.ok()) {
        out = std::move(converted).value();
      } else {
        const std::uint64_t count = ++rejected;
        if (count % 1000 == 1)
          spdlog::warn("pose reader: refused a sample ({} so far): {}", count,
                       converted.error().message);
      }
    }
    dds_return_loan(tr.reader.get(), samples, n);
    if (out) return out;
  }
}

template <typename Wire, typename Out>
Result<std::optional<Out>> take_waiting(PoseReader::Impl& impl, const TopicReader& tr,
                                        std::chrono::nanoseconds timeout,
                                        std::atomic<std::uint64_t>* rejected = nullptr) {
  if (!tr.reader) {
    return make_error(ErrorCode::kInternal, "this PoseReader does not subscribe to that topic");
  }
  const auto start = std::chrono::steady_clock::now();
  while (true) {
    if (impl.interrupted.load()) return std::optional<Out>();
    MVPD_ASSIGN_OR_RETURN(auto sample,
                          (take_one<Wire, Out>(tr, rejected ? *rejected : impl.rejected_frames)));
    if (sample) return sample;
    std::chrono::nanoseconds left = std::chrono::nanoseconds::max();
    if (timeout != std::chrono::nanoseconds::max()) {
      left = timeout - (std::chrono::steady_clock::now() - start);
      if (left <= std::chrono::nanoseconds::zero()) return std::optional<Out>();
    }
    MVPD_TRY(wait_on(tr.waitset.get(), left));
  }
}

}  // namespace

Result<std::unique_ptr<PoseReader>> PoseReader::create(const Options& options,
                                                       ReaderTopics topics) {
  MVPD_ASSIGN_OR_RETURN(auto participant, detail::Participant::create(options));
  auto impl = std::make_unique<Impl>(std::move(participant));
  const dds_entity_t pp = impl->participant.get();
  MVPD_ASSIGN_OR_RETURN(impl->guard, detail::checked(dds_create_guardcondition(pp),
                                                     "cannot create DDS guard condition"));
  MVPD_ASSIGN_OR_RETURN(impl->any_set,
                        detail::checked(dds_create_waitset(pp), "cannot create DDS waitset"));
  dds_return_t rc = dds_waitset_attach(impl->any_set.get(), impl->guard.get(), 0);
  if (rc < 0) return detail::classify_dds(rc, "cannot attach DDS guard");
  MVPD_TRY(open_topic(*impl, impl->poses, &mvpd_msgs_msg_dds__PoseFrame__desc, options,
                      options.pose_topic, detail::TopicKind::kPoses));
  if (topics.skeleton) {
    MVPD_TRY(open_topic(*impl, impl->skeleton, &mvpd_msgs_msg_dds__Skeleton__desc, options,
                        options.skeleton_topic, detail::TopicKind::kSkeleton));
  }
  if (topics.status) {
    MVPD_TRY(open_topic(*impl, impl->status, &mvpd_msgs_msg_dds__PipelineStatus__desc, options,
                        options.status_topic, detail::TopicKind::kStatus));
  }
  if (topics.preview) {
    MVPD_TRY(open_topic(*impl, impl->preview, &mvpd_msgs_msg_dds__CameraPreview__desc, options,
                        options.preview_topic, detail::TopicKind::kPreview));
  }
  return std::unique_ptr<PoseReader>(new PoseReader(std::move(impl)));
}

PoseReader::PoseReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PoseReader::~PoseReader() = default;

Result<std::optional<ReceivedFrame>> PoseReader::take_frame(std::chrono::nanoseconds timeout) {
  MVPD_ASSIGN_OR_RETURN(auto frame, (take_waiting<mvpd_msgs_msg_dds__PoseFrame_, PoseFrame>(
                                        *impl_, impl_->poses, timeout)));
  if (!frame) return std::optional<ReceivedFrame>();
  return std::optional<ReceivedFrame>(ReceivedFrame{std::move(*frame), monotonic_ns()});
}

Result<std::optional<Skeleton>> PoseReader::take_skeleton(std::chrono::nanoseconds timeout) {
  return take_waiting<mvpd_msgs_msg_dds__Skeleton_, Skeleton>(*impl_, impl_->skeleton, timeout);
}

Result<std::optional<PipelineStatus>> PoseReader::take_status(std::chrono::nanoseconds timeout) {
  return take_waiting<mvpd_msgs_msg_dds__PipelineStatus_, PipelineStatus>(*impl_, impl_->status,
                                                                          timeout);
}

Result<std::optional<CameraPreview>> PoseReader::take_preview(std::chrono::nanoseconds timeout) {
  return take_waiting<mvpd_msgs_msg_dds__CameraPreview_, CameraPreview>(
      *impl_, impl_->preview, timeout, &impl_->rejected_previews);
}

Result<bool> PoseReader::wait(std::chrono::nanoseconds timeout) {
  if (impl_->interrupted.load()) return false;
  MVPD_ASSIGN_OR_RETURN(bool triggered, wait_on(impl_->any_set.get(), timeout));
  return triggered && !impl_->interrupted.load();
}

void PoseReader::interrupt() {
  impl_->interrupted.store(true);
  dds_set_guardcondition(impl_->guard.get(), true);
}

bool PoseReader::interrupted() const {
  return impl_->interrupted.load();
}

std::uint64_t PoseReader::rejected_frames() const {
  return impl_->rejected_frames.load();
}

std::uint64_t PoseReader::rejected_previews() const {
  return impl_->rejected_previews.load();
}

int PoseReader::matched_publishers() const {
  dds_subscription_matched_status_t st{};
  if (dds_get_subscription_matched_status(impl_->poses.reader.get(), &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

std::vector<WriterIdentity> PoseReader::matched_writers() const {
  const dds_entity_t reader = impl_->poses.reader.get();
  std::vector<WriterIdentity> out;
  dds_instance_handle_t handles[64];
  const dds_return_t n = dds_get_matched_publications(reader, handles, 64);
  for (dds_return_t i = 0; i < n && i < 64; ++i) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, handles[i]);
    if (ep == nullptr) continue;  // unmatched meanwhile
    if (auto id = detail::identity_of(*ep)) out.push_back(std::move(*id));
    dds_builtintopic_free_endpoint(ep);
  }
  return out;
}

// PoseSubscriber -------------------------------------------------------------------------------

Result<std::unique_ptr<PoseSubscriber>> PoseSubscriber::create(const Options& options,
                                                               FrameCallback on_frame,
                                                               SkeletonCallback on_skeleton) {
  ReaderTopics topics;
  topics.skeleton = static_cast<bool>(on_skeleton);
  MVPD_ASSIGN_OR_RETURN(auto reader, PoseReader::create(options, topics));
  return std::unique_ptr<PoseSubscriber>(
      new PoseSubscriber(std::move(reader), std::move(on_frame), std::move(on_skeleton)));
}

PoseSubscriber::PoseSubscriber(std::unique_ptr<PoseReader> reader, FrameCallback on_frame,
                               SkeletonCallback on_skeleton)
    : reader_(std::move(reader)),
      on_frame_(std::move(on_frame)),
      on_skeleton_(std::move(on_skeleton)),
      thread_([this] { run(); }) {}

PoseSubscriber::~PoseSubscriber() {
  reader_->interrupt();
  thread_.join();
}

namespace {
// A user callback that throws must not take the process down with std::terminate on our thread.
template <typename F>
void deliver(F&& call) {
  try {
    call();
  } catch (const std::exception& e) {
    spdlog::error("pose subscriber callback threw: {}", e.what());
  } catch (...) {
    spdlog::error("pose subscriber callback threw a non-standard exception");
  }
}
}  // namespace

void PoseSubscriber::run() {
  constexpr auto kNoWait = std::chrono::nanoseconds::zero();
  while (true) {
    auto woke = reader_->wait(std::chrono::nanoseconds::max());
    if (!woke.ok()) {
      spdlog::error("pose subscriber stopped: {}", woke.error().message);
      return;
    }
    if (!*woke) {
      if (reader_->interrupted()) return;
      continue;
    }
    if (on_skeleton_) {
      while (true) {
        auto s = reader_->take_skeleton(kNoWait);
        if (!s.ok() || !*s) break;
        deliver([&] { on_skeleton_(**s); });
      }
    }
    while (true) {
      auto f = reader_->take_frame(kNoWait);
      if (!f.ok()) {
        spdlog::error("pose subscriber: {}", f.error().message);
        break;
      }
      if (!*f) break;
      if (on_frame_) deliver([&] { on_frame_(**f); });
    }
  }
}

}  // namespace mvpd::transport
