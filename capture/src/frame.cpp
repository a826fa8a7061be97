#include "mvpd/capture/frame.hpp"

#include <time.h>

#include <algorithm>
#include <cassert>
#include <cctype>

namespace mvpd::capture {

const char* to_string(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGray8:
      return "gray8";
    case PixelFormat::kBgr8:
      return "bgr8";
    case PixelFormat::kRgb8:
      return "rgb8";
    case PixelFormat::kYuyv:
      return "yuyv";
    case PixelFormat::kNv12:
      return "nv12";
    case PixelFormat::kMjpeg:
      return "mjpeg";
    case PixelFormat::kBayerRg8:
      return "bayer_rg8";
    case PixelFormat::kBayerGr8:
      return "bayer_gr8";
    case PixelFormat::kBayerBg8:
      return "bayer_bg8";
    case PixelFormat::kUnknown:
      break;
  }
  return "unknown";
}

Result<PixelFormat> parse_pixel_format(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
  if (n == "gray8" || n == "grey" || n == "mono8" || n == "gray") return PixelFormat::kGray8;
  if (n == "bgr8" || n == "bgr24") return PixelFormat::kBgr8;
  if (n == "rgb8" || n == "rgb24") return PixelFormat::kRgb8;
  if (n == "yuyv") return PixelFormat::kYuyv;
  if (n == "nv12") return PixelFormat::kNv12;
  if (n == "mjpeg" || n == "mjpg") return PixelFormat::kMjpeg;
  if (n == "bayer_rg8" || n == "bayerrg8") return PixelFormat::kBayerRg8;
  if (n == "bayer_gr8" || n == "bayergr8") return PixelFormat::kBayerGr8;
  if (n == "bayer_bg8" || n == "bayerbg8") return PixelFormat::kBayerBg8;
  return make_error(ErrorCode::kInvalidInput,
                    "unknown pixel format '" + name +
                        "' (known: yuyv, mjpeg, grey, rgb24, nv12, mono8, bayer_rg8, bayer_gr8, "
                        "bayer_bg8, rgb8, bgr8)");
}

int bytes_per_pixel(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGray8:
    case PixelFormat::kBayerRg8:
    case PixelFormat::kBayerGr8:
    case PixelFormat::kBayerBg8:
      return 1;
    case PixelFormat::kBgr8:
    case PixelFormat::kRgb8:
      return 3;
    case PixelFormat::kYuyv:
      return 2;
    default:
      return 0;
  }
}

PooledBuffer::PooledBuffer(PooledBuffer&& other) noexcept
    : pool_(std::move(other.pool_)), data_(other.data_), capacity_(other.capacity_) {
  other.data_ = nullptr;
  other.capacity_ = 0;
}

PooledBuffer& PooledBuffer::operator=(PooledBuffer&& other) noexcept {
  if (this != &other) {
    reset();
    pool_ = std::move(other.pool_);
    data_ = other.data_;
    capacity_ = other.capacity_;
    other.data_ = nullptr;
    other.capacity_ = 0;
  }
  return *this;
}

void PooledBuffer::reset() {
  if (data_ != nullptr) {
    pool_->release(data_);
    data_ = nullptr;
    capacity_ = 0;
  }
  pool_.reset();
}

std::shared_ptr<BufferPool> BufferPool::create(std::size_t count, std::size_t bytes) {
  return std::shared_ptr<BufferPool>(new BufferPool(count, bytes));
}

BufferPool::BufferPool(std::size_t count, std::size_t bytes)
    : count_(count), bytes_(bytes), storage_(new std::uint8_t[count * bytes]) {
  free_.reserve(count);
  for (std::size_t i = 0; i < count; ++i) free_.push_back(storage_.get() + i * bytes);
}

PooledBuffer BufferPool::acquire() {
  std::uint8_t* data = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return {};
    data = free_.back();
    free_.pop_back();
  }
  return PooledBuffer(shared_from_this(), data, bytes_);
}

void BufferPool::release(std::uint8_t* data) {
  std::lock_guard<std::mutex> lock(mutex_);
  assert(free_.size() < count_);
  free_.push_back(data);  // capacity reserved: never allocates
}

std::size_t BufferPool::available() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return free_.size();
}

void FrameSet::clear() {
  for (auto& f : frames) f = Frame{};
  skew_ns = 0;
  timestamp_ns = 0;
  emitted_ns = 0;
  scene_index = -1;
}

CameraCountersSnapshot snapshot(const CameraCounters& c) {
  CameraCountersSnapshot s;
  s.frames = c.frames.load(std::memory_order_relaxed);
  s.drops = c.drops.load(std::memory_order_relaxed);
  s.decode_errors = c.decode_errors.load(std::memory_order_relaxed);
  s.reconnects = c.reconnects.load(std::memory_order_relaxed);
  s.timeouts = c.timeouts.load(std::memory_order_relaxed);
  return s;
}

}  // namespace mvpd::capture
