#include "frame_link.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>

#include "mvpd/base/clock.hpp"
#include "turbojpeg.hpp"

namespace mvpd::service {
// ---- DdsSource ----------------------------------------------------------------------------------

DdsSource::DdsSource(std::string name, int camera_index, const config::CameraConfig& camera,
                     transport::FrameChannel& channel)
    : Source(std::move(name), camera_index),
      camera_(camera),
      channel_(channel),
      loss_timeout_ns_(std::max<std::int64_t>(
          1'000'000'000, static_cast<std::int64_t>(10e9 / std::max(0.1, camera.source.fps)))) {}

DdsSource::~DdsSource() = default;

void DdsSource::interrupt() {
  channel_.interrupt();
}

Status DdsSource::do_open() {
  // A lost camera comes back when its frames do: wait for one here (woken by the subscriber's
  // delivery, or by interrupt() when the pipeline stops) instead of the pipeline's back-off, so
  // that the camera streams again within a frame of its capture node's return.
  if (lost_at_ns_ >= 0 && channel_.stats().last_receive_ns <= lost_at_ns_) {
    channel_.wait_for_frame(kReopenWait);
  }
  if (lost_at_ns_ >= 0 && channel_.stats().last_receive_ns <= lost_at_ns_) {
    return error(ErrorCode::kUnavailable, "no frames from rig '" + channel_.rig() + "' camera '" +
                                              channel_.camera() +
                                              "' since it was lost (is its capture node running?)");
  }
  geometry_.width = camera_.source.width;
  geometry_.height = camera_.source.height;
  geometry_.format = capture::PixelFormat::kBgr8;
  geometry_.fps = camera_.source.fps;
  pool_ = capture::BufferPool::create(
      pool_size_, static_cast<std::size_t>(geometry_.width) * geometry_.height * 3);
  return {};
}

std::int64_t DdsSource::loss_timeout_now_ns() const {
  // Capped so that one odd interval cannot make a dead stream look alive for minutes.
  constexpr std::int64_t kMaxObservedTimeout = 30'000'000'000;
  return std::max(loss_timeout_ns_, std::min(5 * arrival_interval_ns_, kMaxObservedTimeout));
}

Status DdsSource::do_start() {
  last_frame_ns_ = monotonic_ns();
  last_receive_ns_ = -1;
  writers_gone_seen_ = channel_.stats().writers_gone;
  return {};
}

void DdsSource::do_close() {
  pool_.reset();
}

Result<capture::Frame> DdsSource::do_next(int timeout_ms) {
  std::int64_t receive_ns = 0;
  const bool got = channel_.pop(sample_, std::chrono::milliseconds(timeout_ms), &receive_ns);
  const transport::FrameChannelStats st = channel_.stats();
  const std::uint64_t drops = st.seq_gaps + st.overflow;
  if (drops > drops_seen_) {
    counters_.drops.fetch_add(drops - drops_seen_, std::memory_order_relaxed);
    drops_seen_ = drops;
  }
  const std::int64_t now = monotonic_ns();
  if (!got) {
    const bool gone = st.writers_gone > writers_gone_seen_ && !st.writer_alive;
    if (gone || now - last_frame_ns_ > loss_timeout_now_ns()) {
      lost_at_ns_ = now;
      writers_gone_seen_ = st.writers_gone;
      return error(
          ErrorCode::kUnavailable,
          std::string(gone ? "the capture node's frame writer is gone"
                           : "no frame for " + std::to_string((now - last_frame_ns_) / 1'000'000) +
                                 " ms") +
              " (rig '" + channel_.rig() + "' camera '" + channel_.camera() + "')");
    }
    return error(ErrorCode::kTimeout, "no frame yet");
  }
  last_frame_ns_ = now;
  if (last_receive_ns_ >= 0 && receive_ns > last_receive_ns_) {
    const std::int64_t d = receive_ns - last_receive_ns_;
    arrival_interval_ns_ = arrival_interval_ns_ == 0 ? d : (7 * arrival_interval_ns_ + d) / 8;
  }
  last_receive_ns_ = receive_ns;
  capture::Frame frame;
  frame.buffer = pool_->acquire();
  if (!frame.buffer) {
    counters_.drops.fetch_add(1, std::memory_order_relaxed);
    return error(ErrorCode::kIo, "no free frame buffer (consumer too slow)");
  }
  if (Status s = decode(sample_, frame); !s.ok()) {
    counters_.decode_errors.fetch_add(1, std::memory_order_relaxed);
    return s.error();
  }
  frame.seq = sample_.seq;
  frame.device_ts_ns = sample_.device_ts_ns;
  // Onto this host's clock: the capture host's stamp plus the estimated offset (when there is
  // no estimate yet, the reception time is the best guess).
  frame.host_ts_ns = st.clock_offset_valid ? sample_.host_ts_ns + st.clock_offset_ns : receive_ns;
  frame.trigger_index = sample_.trigger_index;
  return frame;
}

Status DdsSource::decode(const transport::CameraFrame& in, capture::Frame& out) {
  if (static_cast<int>(in.width) != geometry_.width ||
      static_cast<int>(in.height) != geometry_.height) {
    return error(ErrorCode::kIo, "frame of " + std::to_string(in.width) + "x" +
                                     std::to_string(in.height) + " but the camera is " +
                                     std::to_string(geometry_.width) + "x" +
                                     std::to_string(geometry_.height) + " here");
  }
  const bool gray = in.format == transport::FramePixelFormat::kGray8;
  const int bpp = gray ? 1 : 3;
  out.width = geometry_.width;
  out.height = geometry_.height;
  out.stride = geometry_.width * bpp;
  out.format = gray ? capture::PixelFormat::kGray8 : capture::PixelFormat::kBgr8;
  if (in.encoding == transport::FrameEncoding::kRaw) {
    // from_wire() checked that the rows fill the data.
    for (int y = 0; y < out.height; ++y)
      std::memcpy(out.buffer.data() + static_cast<std::size_t>(y) * out.stride,
                  in.data.data() + static_cast<std::size_t>(y) * in.stride,
                  static_cast<std::size_t>(out.stride));
    return {};
  }
  if (!decompressor_) {
    decompressor_.reset(tjInitDecompress());
    if (!decompressor_)
      return turbojpeg_error(nullptr, TjData::kOwn, "cannot initialise the JPEG decoder");
  }
  int w = 0, h = 0, samp = 0, colorspace = 0;
  tjhandle handle = decompressor_.get();
  if (tjDecompressHeader3(handle, in.data.data(), static_cast<unsigned long>(in.data.size()), &w,
                          &h, &samp, &colorspace) != 0)
    return turbojpeg_error(handle, TjData::kForeign, "camera frame is not a JPEG");
  if (w != out.width || h != out.height)
    return error(ErrorCode::kIo, "JPEG of " + std::to_string(w) + "x" + std::to_string(h) +
                                     " in a frame that says " + std::to_string(out.width) + "x" +
                                     std::to_string(out.height));
  if (tjDecompress2(handle, in.data.data(), static_cast<unsigned long>(in.data.size()),
                    out.buffer.data(), out.width, out.stride, out.height,
                    gray ? TJPF_GRAY : TJPF_BGR, 0) != 0)
    return turbojpeg_error(handle, TjData::kForeign, "camera frame JPEG does not decode");
  return {};
}

// ---- FrameForwarder -----------------------------------------------------------------------------

FrameForwarder::FrameForwarder(const config::RigConfig& rig, transport::FramePublisher& publisher)
    : rig_name_(rig.name), config_(rig.service.frames), publisher_(publisher) {
  for (const auto& c : rig.cameras) cameras_.push_back(c.name);
}

FrameForwarder::~FrameForwarder() = default;

Result<std::unique_ptr<FrameForwarder>> FrameForwarder::create(
    const config::RigConfig& rig, transport::FramePublisher& publisher) {
  std::unique_ptr<FrameForwarder> f(new FrameForwarder(rig, publisher));
  if (f->config_.encoding == config::FrameEncoding::kJpeg) {
    f->compressor_.reset(tjInitCompress());
    if (!f->compressor_)
      return turbojpeg_error(nullptr, TjData::kOwn, "cannot initialise the JPEG encoder");
  }
  if (const char* env = std::getenv("MVPD_TEST_FRAME_CLOCK_OFFSET_MS")) {
    char* end = nullptr;
    const double ms = std::strtod(env, &end);
    if (end == env || *end != '\0' || !(ms > -1e9 && ms < 1e9))
      return make_error(ErrorCode::kInvalidInput,
                        std::string("MVPD_TEST_FRAME_CLOCK_OFFSET_MS: '") + env +
                            "' is not a number of milliseconds");
    f->test_offset_ns_ = static_cast<std::int64_t>(ms * 1e6);
    publisher.set_test_clock_shift(f->test_offset_ns_);
    spdlog::warn(
        "test only: published frame timestamps are shifted by {} ms "
        "(MVPD_TEST_FRAME_CLOCK_OFFSET_MS)",
        ms);
  }
  return f;
}

void FrameForwarder::forward(const capture::FrameSet& set) {
  for (const capture::Frame& f : set.frames) {
    if (f.empty() || f.camera < 0 || f.camera >= static_cast<int>(cameras_.size())) continue;
    transport::CameraFrame& s = sample_;
    s.rig = rig_name_;
    s.camera = cameras_[static_cast<std::size_t>(f.camera)];
    s.seq = f.seq;
    s.trigger_index = f.trigger_index;
    s.device_ts_ns = f.device_ts_ns;
    s.host_ts_ns = f.host_ts_ns + test_offset_ns_;
    s.width = static_cast<std::uint32_t>(f.width);
    s.height = static_cast<std::uint32_t>(f.height);
    s.stride = static_cast<std::uint32_t>(f.stride);
    const bool gray = f.format == capture::PixelFormat::kGray8;
    s.format = gray ? transport::FramePixelFormat::kGray8 : transport::FramePixelFormat::kBgr8;
    if (config_.encoding == config::FrameEncoding::kRaw) {
      s.encoding = transport::FrameEncoding::kRaw;
      s.borrowed = f.data();
      s.borrowed_size = f.bytes();
    } else {
      s.encoding = transport::FrameEncoding::kJpeg;
      const int samp = gray ? TJSAMP_GRAY : TJSAMP_420;
      const unsigned long bound = tjBufSize(f.width, f.height, samp);
      if (jpeg_.size() < bound) jpeg_.resize(bound);  // grown once, reused
      unsigned char* out = jpeg_.data();
      unsigned long size = bound;
      tjhandle handle = compressor_.get();
      if (tjCompress2(handle, f.data(), f.width, f.stride, f.height, gray ? TJPF_GRAY : TJPF_BGR,
                      &out, &size, samp, config_.jpeg_quality,
                      TJFLAG_NOREALLOC | TJFLAG_FASTDCT) != 0) {
        if (encode_errors_.fetch_add(1) % 1000 == 0)
          spdlog::error(
              "{}",
              turbojpeg_error(handle, TjData::kOwn, "frame of camera '" + s.camera + "'").message);
        continue;
      }
      s.borrowed = jpeg_.data();
      s.borrowed_size = size;
    }
    if (Status st = publisher_.publish(s); !st.ok()) {
      if (publish_errors_.fetch_add(1) % 1000 == 0)
        spdlog::warn("frame publish failed: {}", st.error().message);
      continue;
    }
    frames_.fetch_add(1, std::memory_order_relaxed);
  }
}

ForwarderCounters FrameForwarder::counters() const {
  return ForwarderCounters{frames_.load(), encode_errors_.load(), publish_errors_.load()};
}

}  // namespace mvpd::service
