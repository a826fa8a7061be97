#include "mvpd/capture/replay.hpp"

#include <chrono>

namespace mvpd::capture {

ReplaySource::ReplaySource(std::string name, int camera_index, const ReplayOptions& config)
    : Source(std::move(name), camera_index), config_(config) {}

ReplaySource::~ReplaySource() {
  close();
}

Status ReplaySource::do_open() {
  auto rec = Recording::open(config_.path);
  if (!rec.ok()) return error(rec.error().code, rec.error().message);
  recording_ = std::make_unique<Recording>(std::move(rec).value());
  const std::string& want = config_.camera.empty() ? name() : config_.camera;
  camera_ = recording_->camera_index(want);
  if (camera_ < 0) {
    std::string have;
    for (const auto& c : recording_->cameras()) have += (have.empty() ? "" : ", ") + c.name;
    return error(ErrorCode::kInvalidInput, config_.path + ": the recording has no camera '" + want +
                                               "' (it has: " + have + ")");
  }
  if (recording_->sets().empty()) {
    return error(ErrorCode::kInvalidInput, config_.path + ": the recording holds no frame sets");
  }
  const RecordedCamera& cam = recording_->cameras()[static_cast<std::size_t>(camera_)];
  const auto& sets = recording_->sets();
  double fps = 0;
  if (sets.size() > 1) {
    const double span =
        static_cast<double>(sets.back().frames[static_cast<std::size_t>(camera_)].host_ts_ns -
                            sets.front().frames[static_cast<std::size_t>(camera_)].host_ts_ns);
    if (span > 0) fps = (sets.size() - 1) * 1e9 / span;
  }
  geometry_ = {cam.width, cam.height, cam.format, fps};
  pool_ = BufferPool::create(pool_size_, static_cast<std::size_t>(cam.width) * cam.height *
                                             static_cast<std::size_t>(bytes_per_pixel(cam.format)));
  position_ = 0;
  loop_offset_ns_ = 0;
  return {};
}

Status ReplaySource::do_start() {
  std::lock_guard<std::mutex> lock(mutex_);
  interrupted_ = false;
  start_host_ns_ = monotonic_ns();
  first_ts_ns_ =
      recording_->sets()[position_].frames[static_cast<std::size_t>(camera_)].host_ts_ns +
      loop_offset_ns_;
  return {};
}

void ReplaySource::interrupt() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    interrupted_ = true;
  }
  cv_.notify_all();
}

Result<Frame> ReplaySource::do_next(int timeout_ms) {
  const auto& sets = recording_->sets();
  const auto cam = static_cast<std::size_t>(camera_);
  if (position_ >= sets.size()) {
    if (!config_.loop) return error(ErrorCode::kNotFound, "end of recording " + config_.path);
    // Next loop: shift the timestamps past the end, one mean frame interval later, so that they
    // keep increasing.
    const auto& first = sets.front().frames[cam];
    const auto& last = sets.back().frames[cam];
    const std::int64_t step = sets.size() > 1 ? (last.host_ts_ns - first.host_ts_ns) /
                                                    static_cast<std::int64_t>(sets.size() - 1)
                                              : 33'333'333;
    loop_offset_ns_ += last.host_ts_ns - first.host_ts_ns + step;
    position_ = 0;
  }
  const RecordedFrame& rf = sets[position_].frames[cam];
  if (config_.realtime) {
    const std::int64_t due = start_host_ns_ + (rf.host_ts_ns + loop_offset_ns_ - first_ts_ns_);
    const std::int64_t now = monotonic_ns();
    if (due > now) {
      std::unique_lock<std::mutex> lock(mutex_);
      const auto limit = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
      const auto when = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(due));
      if (cv_.wait_until(lock, std::min(limit, when), [&] { return interrupted_; })) {
        interrupted_ = false;
        return error(ErrorCode::kTimeout, "interrupted");
      }
      if (when > limit) return error(ErrorCode::kTimeout, "next recorded frame not due yet");
    }
  }
  Frame frame;
  frame.buffer = pool_->acquire();
  if (!frame.buffer) {
    counters_.drops.fetch_add(1, std::memory_order_relaxed);
    return error(ErrorCode::kIo, "no free frame buffer (consumer too slow)");
  }
  const std::size_t index = position_++;
  Status s = recording_->read_frame(camera_, index, frame.buffer.data(), frame.buffer.capacity());
  if (!s.ok()) {
    counters_.decode_errors.fetch_add(1, std::memory_order_relaxed);
    return std::move(s).error();
  }
  frame.width = geometry_.width;
  frame.height = geometry_.height;
  frame.format = geometry_.format;
  frame.stride = geometry_.width * bytes_per_pixel(geometry_.format);
  frame.seq = rf.seq;
  frame.device_ts_ns = rf.device_ts_ns + loop_offset_ns_;
  frame.host_ts_ns = rf.host_ts_ns + loop_offset_ns_;
  frame.scene_index = static_cast<std::int64_t>(index);
  return frame;
}

void ReplaySource::do_stop() {}

void ReplaySource::do_close() {
  pool_.reset();
  recording_.reset();
}

}  // namespace mvpd::capture
