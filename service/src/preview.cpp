#include "preview.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "mvpd/base/clock.hpp"
#include "mvpd/base/thread_name.hpp"
#include "mvpd/transport/preview.hpp"
#include "turbojpeg.hpp"

namespace mvpd::service {

struct PreviewEncoder::Slot {
  cv::Mat image;  // downscaled view, BGR or gray
  bool full = false;
  std::uint64_t seq = 0;
  std::int64_t stamp_ns = 0;
  std::uint32_t source_width = 0;
  std::uint32_t source_height = 0;
};

namespace {

// Encodes `image` (8-bit BGR or gray) into out.jpeg, reusing its capacity: the buffer is grown
// to libturbojpeg's worst case once and never reallocated by the library (TJFLAG_NOREALLOC).
Status encode(tjhandle handle, const cv::Mat& image, int quality, transport::CameraPreview& out) {
  const bool gray = image.channels() == 1;
  const int samp = gray ? TJSAMP_GRAY : TJSAMP_420;
  const unsigned long bound = tjBufSize(image.cols, image.rows, samp);
  if (bound == static_cast<unsigned long>(-1))
    return turbojpeg_error(handle, TjData::kOwn, "preview size");
  out.jpeg.resize(bound);
  unsigned char* buffer = out.jpeg.data();
  unsigned long size = bound;
  const int rc = tjCompress2(handle, image.data, image.cols, static_cast<int>(image.step[0]),
                             image.rows, gray ? TJPF_GRAY : TJPF_BGR, &buffer, &size, samp, quality,
                             TJFLAG_NOREALLOC | TJFLAG_FASTDCT);
  if (rc != 0) return turbojpeg_error(handle, TjData::kOwn, "preview encoding");
  out.jpeg.resize(size);  // shrinks: the capacity stays for the next image
  out.width = static_cast<std::uint32_t>(image.cols);
  out.height = static_cast<std::uint32_t>(image.rows);
  return {};
}

}  // namespace

Result<std::unique_ptr<PreviewEncoder>> PreviewEncoder::create(
    const config::RigConfig& rig, const transport::Options& transport) {
  std::unique_ptr<PreviewEncoder> e(new PreviewEncoder());
  e->rig_name_ = rig.name;
  e->config_ = rig.service.preview;
  e->period_ns_ = static_cast<std::int64_t>(1e9 / std::max(0.1, e->config_.rate_hz));
  for (const auto& c : rig.cameras) {
    e->cameras_.push_back(c.name);
    e->slots_.push_back(std::make_unique<Slot>());
  }
  e->next_due_ns_.assign(e->cameras_.size(), 0);
  e->scratch_.resize(e->cameras_.size());
  // Checked here so that a broken library is a start-up error, not a silent encoder thread.
  TjHandle probe(tjInitCompress());
  if (!probe)
    return turbojpeg_error(nullptr, TjData::kOwn, "cannot initialise the preview encoder");
  MVPD_ASSIGN_OR_RETURN(e->publisher_, transport::PreviewPublisher::create(transport));
  return e;
}

PreviewEncoder::~PreviewEncoder() {
  stop();
}

void PreviewEncoder::start() {
  thread_ = std::thread([this] { run(); });
}

void PreviewEncoder::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void PreviewEncoder::offer(std::uint64_t seq, std::int64_t stamp_ns,
                           const std::vector<cv::Mat>& views) {
  const std::int64_t now = monotonic_ns();
  bool any = false;
  for (std::size_t i = 0; i < views.size() && i < slots_.size(); ++i) {
    if (now < next_due_ns_[i] || views[i].empty()) continue;
    // The next one is due a period after this one was due (not after now), so the rate holds
    // on average when frame sets come at a rate that is not a multiple of it; after a gap (or
    // the first time) a period from now, so a gap is never followed by a burst.
    next_due_ns_[i] =
        next_due_ns_[i] + period_ns_ > now ? next_due_ns_[i] + period_ns_ : now + period_ns_;
    const cv::Mat& view = views[i];
    const int width = std::min(config_.width, view.cols);
    const int height = std::max(1, static_cast<int>(std::lround(static_cast<double>(view.rows) *
                                                                width / std::max(1, view.cols))));
    cv::resize(view, scratch_[i], cv::Size(width, height), 0, 0, cv::INTER_AREA);
    taken_.fetch_add(1, std::memory_order_relaxed);
    std::lock_guard<std::mutex> lock(mutex_);
    Slot& slot = *slots_[i];
    if (slot.full) overwritten_.fetch_add(1, std::memory_order_relaxed);
    cv::swap(slot.image, scratch_[i]);
    slot.full = true;
    slot.seq = seq;
    slot.stamp_ns = stamp_ns;
    slot.source_width = static_cast<std::uint32_t>(view.cols);
    slot.source_height = static_cast<std::uint32_t>(view.rows);
    any = true;
  }
  if (any) cv_.notify_one();
}

void PreviewEncoder::run() {
  set_current_thread_name("mvpd-preview");
  TjHandle handle(tjInitCompress());
  if (!handle) {
    spdlog::error(
        "previews off: {}",
        turbojpeg_error(nullptr, TjData::kOwn, "cannot initialise the preview encoder").message);
    return;
  }
  cv::Mat work;
  transport::CameraPreview out;
  out.rig = rig_name_;
  std::size_t next = 0;  // round robin, so one busy camera cannot starve the others
  std::int64_t last_error_log_ns = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    cv_.wait(lock, [this] {
      if (stopping_) return true;
      for (const auto& s : slots_)
        if (s->full) return true;
      return false;
    });
    if (stopping_) break;
    std::size_t i = next;
    while (!slots_[i]->full) i = (i + 1) % slots_.size();
    next = (i + 1) % slots_.size();
    Slot& slot = *slots_[i];
    cv::swap(work, slot.image);
    slot.full = false;
    out.camera = cameras_[i];
    out.seq = slot.seq;
    out.stamp_ns = slot.stamp_ns;
    out.source_width = slot.source_width;
    out.source_height = slot.source_height;
    lock.unlock();
    Status st = encode(handle.get(), work, config_.quality, out);
    if (st.ok()) {
      st = publisher_->publish(out);
      if (st.ok()) {
        published_.fetch_add(1, std::memory_order_relaxed);
      } else {
        publish_errors_.fetch_add(1, std::memory_order_relaxed);
      }
    } else {
      encode_errors_.fetch_add(1, std::memory_order_relaxed);
    }
    // One line per second at most: a persistent fault must not flood the journal.
    if (!st.ok() && monotonic_ns() - last_error_log_ns > 1'000'000'000) {
      spdlog::warn("camera preview of {} dropped: {}", out.camera, st.error().message);
      last_error_log_ns = monotonic_ns();
    }
    lock.lock();
  }
}

PreviewCounters PreviewEncoder::counters() const {
  PreviewCounters c;
  c.taken = taken_.load(std::memory_order_relaxed);
  c.overwritten = overwritten_.load(std::memory_order_relaxed);
  c.published = published_.load(std::memory_order_relaxed);
  c.encode_errors = encode_errors_.load(std::memory_order_relaxed);
  c.publish_errors = publish_errors_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace mvpd::service
