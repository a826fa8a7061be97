#include "mvpd/viewer/hub.hpp"

#include <spdlog/spdlog.h>

#include "mvpd/base/clock.hpp"
#include "mvpd/transport/subscriber.hpp"
#include "mvpd/viewer/messages.hpp"

namespace mvpd::viewer {

Result<std::unique_ptr<ViewerHub>> ViewerHub::create(const transport::Options& options, Sink sink) {
  transport::ReaderTopics topics;
  topics.skeleton = true;
  topics.status = true;
  topics.preview = true;
  MVPD_ASSIGN_OR_RETURN(auto reader, transport::PoseReader::create(options, topics));
  return std::unique_ptr<ViewerHub>(new ViewerHub(std::move(reader), std::move(sink)));
}

ViewerHub::ViewerHub(std::unique_ptr<transport::PoseReader> reader, Sink sink)
    : reader_(std::move(reader)), sink_(std::move(sink)), thread_([this] { run(); }) {}

ViewerHub::~ViewerHub() {
  reader_->interrupt();
  thread_.join();
}

std::string ViewerHub::snapshot_json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string s = "[";
  auto add = [&](const std::string& m) {
    if (m.empty()) return;
    if (s.size() > 1) s += ',';
    s += m;
  };
  add(skeleton_message_);
  add(status_message_);
  for (const auto& [camera, p] : previews_) add(p.message);
  s += ']';
  return s;
}

std::optional<std::vector<std::uint8_t>> ViewerHub::latest_preview(
    const std::string& camera) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = previews_.find(camera);
  if (it == previews_.end()) return std::nullopt;
  return it->second.jpeg;
}

HubCounters ViewerHub::counters() const {
  HubCounters c;
  c.frames = frames_.load();
  c.skeletons = skeletons_.load();
  c.statuses = statuses_.load();
  c.previews = previews_taken_.load();
  c.rejected = reader_->rejected_frames() + reader_->rejected_previews();
  c.persons_last = persons_last_.load();
  return c;
}

void ViewerHub::run() {
  constexpr auto kNoWait = std::chrono::nanoseconds::zero();
  // A sink that throws must not end the thread (std::terminate) nor the stream.
  auto deliver = [this](const std::string& message) {
    try {
      sink_(message);
    } catch (const std::exception& e) {
      spdlog::error("viewer: stream sink threw: {}", e.what());
    }
  };
  // Logs a DDS failure once per kind and second at most; the loop goes on (a transient DDS
  // error must not end the viewer), waiting on the reader's waitset, never spinning.
  std::int64_t last_log_ns = 0;
  auto report = [&](const Error& e) {
    if (monotonic_ns() - last_log_ns > 1'000'000'000) {
      spdlog::warn("viewer: {}", e.message);
      last_log_ns = monotonic_ns();
    }
  };
  while (true) {
    auto woke = reader_->wait(std::chrono::nanoseconds::max());
    if (!woke.ok()) {
      spdlog::error("viewer: DDS wait failed, stream stopped: {}", woke.error().message);
      return;
    }
    if (!*woke) {
      if (reader_->interrupted()) return;
      continue;
    }
    while (true) {
      auto s = reader_->take_skeleton(kNoWait);
      if (!s.ok()) report(s.error());
      if (!s.ok() || !*s) break;
      std::string m = skeleton_json(**s);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        skeleton_message_ = m;
      }
      ++skeletons_;
      deliver(m);
    }
    while (true) {
      auto s = reader_->take_status(kNoWait);
      if (!s.ok()) report(s.error());
      if (!s.ok() || !*s) break;
      std::string m = status_json(**s);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        status_message_ = m;
      }
      ++statuses_;
      deliver(m);
    }
    while (true) {
      auto p = reader_->take_preview(kNoWait);
      if (!p.ok()) report(p.error());
      if (!p.ok() || !*p) break;
      transport::CameraPreview& preview = **p;
      std::string m = preview_json(preview);
      bool kept = true;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        auto it = previews_.find(preview.camera);
        if (it == previews_.end() && previews_.size() >= max_cameras_) {
          kept = false;  // a peer inventing camera names must not grow the map without bound
        } else {
          Preview& slot = previews_[preview.camera];
          slot.message = m;
          slot.jpeg = std::move(preview.jpeg);
        }
      }
      ++previews_taken_;
      if (kept) deliver(m);
    }
    while (true) {
      auto f = reader_->take_frame(kNoWait);
      if (!f.ok()) report(f.error());
      if (!f.ok() || !*f) break;
      ++frames_;
      persons_last_.store((*f)->frame.persons.size());
      deliver(frame_json((*f)->frame, (*f)->receive_ns));
    }
  }
}

}  // namespace mvpd::viewer
