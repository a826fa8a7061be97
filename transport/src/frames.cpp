#include "mvpd/transport/frames.hpp"
#include "mvpd/base/clock.hpp"
#include "mvpd/base/thread_name.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <set>
#include <thread>
#include <utility>

#include "convert.hpp"
#include "discovery.hpp"
#include "participant.hpp"

namespace mvpd::transport {

using detail::DdsEntity;

// ---- ClockOffsetEstimator -----------------------------------------------------------------------

void ClockOffsetEstimator::add(std::int64_t send_ns, std::int64_t receive_ns) {
  const std::int64_t d = receive_ns - send_ns;
  if (!have_) {
    have_ = true;
    block_start_ = receive_ns;
    current_min_ = d;
    have_previous_ = false;
    return;
  }
  if (receive_ns - block_start_ > window_ns_) {
    previous_min_ = current_min_;
    have_previous_ = true;
    current_min_ = d;
    block_start_ = receive_ns;
    return;
  }
  current_min_ = std::min(current_min_, d);
}

std::int64_t ClockOffsetEstimator::offset_ns() const {
  if (!have_) return 0;
  return have_previous_ ? std::min(current_min_, previous_min_) : current_min_;
}

void ClockOffsetEstimator::reset() {
  have_ = false;
  have_previous_ = false;
}

// ---- FramePublisher -----------------------------------------------------------------------------

struct FramePublisher::Impl {
  detail::Participant participant;
  DdsEntity topic, writer;
  WriterIdentity identity;
  std::mutex mutex;  // one dds_write at a time (the wire struct borrows the caller's bytes)
  std::atomic<std::uint64_t> published{0}, bytes{0}, timeouts{0}, failures{0};
  std::atomic<std::int64_t> test_clock_shift_ns{0};

  explicit Impl(detail::Participant p) : participant(std::move(p)) {}
};

Result<std::unique_ptr<FramePublisher>> FramePublisher::create(const Options& options,
                                                               const WriterIdentity& identity) {
  MVPD_ASSIGN_OR_RETURN(auto participant, detail::Participant::create(options));
  auto impl = std::make_unique<Impl>(std::move(participant));
  impl->identity = identity;
  const dds_entity_t pp = impl->participant.get();
  const std::string name = dds_topic_name(options, options.frames_topic);
  MVPD_ASSIGN_OR_RETURN(
      impl->topic,
      detail::checked(dds_create_topic(pp, &mvpd_msgs_msg_dds__CameraFrame__desc, name.c_str(),
                                       nullptr, nullptr),
                      "cannot create DDS topic '" + name + "'", detail::DdsInput::kUserConfig));
  detail::DdsQos qos;
  detail::fill_qos(qos.get(), options, detail::TopicKind::kFrames, /*for_writer=*/true);
  MVPD_TRY(detail::set_identity(qos.get(), identity));
  MVPD_ASSIGN_OR_RETURN(
      impl->writer, detail::checked(dds_create_writer(pp, impl->topic.get(), qos.get(), nullptr),
                                    "cannot create DDS writer for '" + name + "'",
                                    detail::DdsInput::kUserConfig));
  return std::unique_ptr<FramePublisher>(new FramePublisher(std::move(impl)));
}

FramePublisher::FramePublisher(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FramePublisher::~FramePublisher() = default;

Status FramePublisher::publish(const CameraFrame& frame) {
  const std::size_t size = frame.borrowed != nullptr ? frame.borrowed_size : frame.data.size();
  if (frame.rig.empty() || frame.camera.empty()) {
    ++impl_->failures;
    return make_error(ErrorCode::kInvalidInput, "camera frame without a rig or camera name");
  }
  if (size > kMaxFrameBytes) {
    ++impl_->failures;
    return make_error(ErrorCode::kInvalidInput, "camera frame '" + frame.camera + "' of " +
                                                    std::to_string(size) + " bytes exceeds the " +
                                                    std::to_string(kMaxFrameBytes) + " byte bound");
  }
  std::lock_guard<std::mutex> lock(impl_->mutex);
  mvpd_msgs_msg_dds__CameraFrame_ wire{};
  detail::to_wire(frame, wire);
  wire.writer_host = const_cast<char*>(impl_->identity.host.c_str());
  wire.writer_pid = impl_->identity.pid;
  wire.writer_start_ns = impl_->identity.start_unix_ns;
  // As late as possible: the receiver's clock offset estimate takes (this, receive time), so
  // what lies between capture and here (JPEG encoding, waiting for the lock) stays out of it.
  wire.publish_ns = monotonic_ns() + impl_->test_clock_shift_ns.load(std::memory_order_relaxed);
  const dds_return_t rc = dds_write(impl_->writer.get(), &wire);
  if (rc != DDS_RETCODE_OK) {
    Error e = detail::classify_dds(rc, "cannot publish camera frame '" + frame.camera + "'");
    if (e.code == ErrorCode::kTimeout)
      ++impl_->timeouts;
    else
      ++impl_->failures;
    return e;
  }
  ++impl_->published;
  impl_->bytes += size;
  return {};
}

void FramePublisher::set_test_clock_shift(std::int64_t shift_ns) {
  impl_->test_clock_shift_ns.store(shift_ns, std::memory_order_relaxed);
}

int FramePublisher::matched_subscribers() const {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(impl_->writer.get(), &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

FramePublisherCounters FramePublisher::counters() const {
  return FramePublisherCounters{impl_->published.load(), impl_->bytes.load(),
                                impl_->timeouts.load(), impl_->failures.load()};
}

// ---- FrameChannel -------------------------------------------------------------------------------

FrameChannel::FrameChannel(std::string rig, std::string camera, std::size_t depth)
    : rig_(std::move(rig)), camera_(std::move(camera)), slots_(std::max<std::size_t>(1, depth)) {}

bool FrameChannel::pop(CameraFrame& out, std::chrono::nanoseconds timeout,
                       std::int64_t* receive_ns) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!cv_.wait_for(lock, timeout, [&] { return size_ > 0 || interrupted_; })) return false;
  if (interrupted_) {
    interrupted_ = false;
    return false;
  }
  Slot& s = slots_[head_];
  std::swap(out, s.frame);
  if (receive_ns != nullptr) *receive_ns = s.receive_ns;
  head_ = (head_ + 1) % slots_.size();
  --size_;
  return true;
}

bool FrameChannel::wait_for_frame(std::chrono::nanoseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!cv_.wait_for(lock, timeout, [&] { return size_ > 0 || interrupted_; })) return false;
  if (interrupted_) {
    interrupted_ = false;
    return false;
  }
  return true;
}

void FrameChannel::interrupt() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    interrupted_ = true;
  }
  cv_.notify_all();
}

void FrameChannel::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  head_ = 0;
  size_ = 0;
}

FrameChannelStats FrameChannel::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  FrameChannelStats s = stats_;
  s.clock_offset_valid = offset_.valid();
  s.clock_offset_ns = offset_.offset_ns();
  return s;
}

void FrameChannel::deliver(CameraFrame& frame, std::int64_t receive_ns) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // A new writer (the capture node restarted) starts its sequence and its clock afresh.
    if (frame.writer_start_ns != last_writer_start_ || frame.writer_pid != stats_.writer.pid ||
        frame.writer_host != stats_.writer.host) {
      have_seq_ = false;
      offset_.reset();
      last_writer_start_ = frame.writer_start_ns;
      stats_.writer.host = frame.writer_host;
      stats_.writer.pid = frame.writer_pid;
      stats_.writer.rig = frame.rig;
      stats_.writer.start_unix_ns = frame.writer_start_ns;
    }
    if (have_seq_ && frame.seq > last_seq_ + 1) stats_.seq_gaps += frame.seq - last_seq_ - 1;
    have_seq_ = true;
    last_seq_ = frame.seq;
    offset_.add(frame.publish_ns, receive_ns);
    if (size_ == slots_.size()) {
      // Drop-oldest: the consumer always gets the newest frames.
      head_ = (head_ + 1) % slots_.size();
      --size_;
      ++stats_.overflow;
    }
    Slot& s = slots_[(head_ + size_) % slots_.size()];
    std::swap(s.frame, frame);
    s.receive_ns = receive_ns;
    ++size_;
    ++stats_.received;
    stats_.last_receive_ns = receive_ns;
    stats_.writer_alive = true;
  }
  cv_.notify_one();
}

void FrameChannel::writer_gone() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stats_.writer_alive) ++stats_.writers_gone;
  stats_.writer_alive = false;
}

// ---- FrameSubscriber ----------------------------------------------------------------------------

struct FrameSubscriber::Impl {
  detail::Participant participant;
  DdsEntity topic, reader, condition, guard, waitset;
  std::map<std::pair<std::string, std::string>, std::unique_ptr<FrameChannel>> channels;
  std::set<std::pair<std::string, std::string>> ignored_logged;  // bounded below
  std::atomic<std::uint64_t> ignored{0}, rejected{0};
  std::atomic<bool> stopping{false};
  std::thread thread;
  bool started = false;
  CameraFrame scratch;  // the reader thread's conversion buffer (recycled through the channels)

  explicit Impl(detail::Participant p) : participant(std::move(p)) {}
};

Result<std::unique_ptr<FrameSubscriber>> FrameSubscriber::create(const Options& options) {
  MVPD_ASSIGN_OR_RETURN(auto participant, detail::Participant::create(options));
  auto impl = std::make_unique<Impl>(std::move(participant));
  const dds_entity_t pp = impl->participant.get();
  const std::string name = dds_topic_name(options, options.frames_topic);
  MVPD_ASSIGN_OR_RETURN(
      impl->topic,
      detail::checked(dds_create_topic(pp, &mvpd_msgs_msg_dds__CameraFrame__desc, name.c_str(),
                                       nullptr, nullptr),
                      "cannot create DDS topic '" + name + "'", detail::DdsInput::kUserConfig));
  detail::DdsQos qos;
  detail::fill_qos(qos.get(), options, detail::TopicKind::kFrames, /*for_writer=*/false);
  MVPD_ASSIGN_OR_RETURN(
      impl->reader, detail::checked(dds_create_reader(pp, impl->topic.get(), qos.get(), nullptr),
                                    "cannot create DDS reader for '" + name + "'",
                                    detail::DdsInput::kUserConfig));
  MVPD_ASSIGN_OR_RETURN(impl->condition,
                        detail::checked(dds_create_readcondition(impl->reader.get(), DDS_ANY_STATE),
                                        "cannot create DDS read condition"));
  MVPD_ASSIGN_OR_RETURN(impl->guard, detail::checked(dds_create_guardcondition(pp),
                                                     "cannot create DDS guard condition"));
  MVPD_ASSIGN_OR_RETURN(impl->waitset,
                        detail::checked(dds_create_waitset(pp), "cannot create DDS waitset"));
  for (dds_entity_t e : {impl->condition.get(), impl->guard.get()}) {
    const dds_return_t rc = dds_waitset_attach(impl->waitset.get(), e, 0);
    if (rc < 0) return detail::classify_dds(rc, "cannot attach DDS condition");
  }
  return std::unique_ptr<FrameSubscriber>(new FrameSubscriber(std::move(impl)));
}

FrameSubscriber::FrameSubscriber(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

FrameSubscriber::~FrameSubscriber() {
  stop();
}

Result<FrameChannel*> FrameSubscriber::add_camera(const std::string& rig, const std::string& camera,
                                                  std::size_t depth) {
  if (impl_->started)
    return make_error(ErrorCode::kInternal, "FrameSubscriber::add_camera after start()");
  auto key = std::make_pair(rig, camera);
  if (impl_->channels.count(key) != 0)
    return make_error(ErrorCode::kInvalidInput,
                      "rig '" + rig + "' camera '" + camera + "' is received twice");
  auto channel = std::make_unique<FrameChannel>(rig, camera, depth);
  FrameChannel* raw = channel.get();
  impl_->channels.emplace(std::move(key), std::move(channel));
  return raw;
}

Status FrameSubscriber::start() {
  if (impl_->started) return make_error(ErrorCode::kInternal, "FrameSubscriber started twice");
  impl_->started = true;
  impl_->thread = std::thread([this] { run(); });
  return {};
}

void FrameSubscriber::stop() {
  if (!impl_->thread.joinable()) return;
  impl_->stopping.store(true);
  dds_set_guardcondition(impl_->guard.get(), true);
  impl_->thread.join();
}

std::uint64_t FrameSubscriber::ignored() const {
  return impl_->ignored.load();
}
std::uint64_t FrameSubscriber::rejected() const {
  return impl_->rejected.load();
}

int FrameSubscriber::matched_publishers() const {
  dds_subscription_matched_status_t st{};
  if (dds_get_subscription_matched_status(impl_->reader.get(), &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

void FrameSubscriber::run() {
  set_current_thread_name("frames-rx");
  Impl& s = *impl_;
  constexpr int kBatch = 8;
  while (!s.stopping.load()) {
    const dds_return_t w = dds_waitset_wait(s.waitset.get(), nullptr, 0, DDS_SECS(1));
    if (w < 0) {
      spdlog::error("frame subscriber: {}", detail::classify_dds(w, "DDS wait failed").message);
      break;
    }
    while (!s.stopping.load()) {
      void* samples[kBatch] = {nullptr};
      dds_sample_info_t infos[kBatch];
      const dds_return_t n = dds_take(s.reader.get(), samples, infos, kBatch, kBatch);
      if (n < 0) {
        spdlog::error("frame subscriber: {}", detail::classify_dds(n, "DDS take failed").message);
        break;
      }
      if (n == 0) break;
      const std::int64_t now = monotonic_ns();
      for (dds_return_t i = 0; i < n; ++i) {
        const auto* wire = static_cast<const mvpd_msgs_msg_dds__CameraFrame_*>(samples[i]);
        const std::string rig = wire->rig ? wire->rig : "";
        const std::string camera = wire->camera ? wire->camera : "";
        auto it = s.channels.find({rig, camera});
        if (!infos[i].valid_data) {
          // Key-only sample: the instance lost its writer (stopped, or its lease ran out).
          if (infos[i].instance_state != DDS_IST_ALIVE && it != s.channels.end())
            it->second->writer_gone();
          continue;
        }
        if (it == s.channels.end()) {
          const std::uint64_t count = ++s.ignored;
          if (s.ignored_logged.size() < 64 && s.ignored_logged.emplace(rig, camera).second)
            spdlog::info(
                "frames of rig '{}' camera '{}' are ignored: no camera of this rig receives them "
                "({} ignored so far)",
                rig, camera, count);
          continue;
        }
        if (Status st = detail::from_wire(*wire, s.scratch); !st.ok()) {
          const std::uint64_t count = ++s.rejected;
          if (count % 1000 == 1)
            spdlog::warn("frame subscriber: refused a sample ({} so far): {}", count,
                         st.error().message);
          continue;
        }
        it->second->deliver(s.scratch, now);
      }
      dds_return_loan(s.reader.get(), samples, n);
    }
  }
}

}  // namespace mvpd::transport
