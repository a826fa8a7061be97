// Frames and frame sets: what capture hands to its consumers.
//
// Pixels live in buffers of a per-camera BufferPool allocated when the camera is opened, so the
// steady state allocates nothing: a Frame owns one pooled buffer (move-only) and gives it back
// when destroyed. Frames travel camera thread -> Synchronizer -> FrameSetRing -> consumer by
// moving the handle; the pixels are never copied on the way.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "mvpd/base/clock.hpp"  // monotonic_ns(): the clock of every stamp
#include "mvpd/base/result.hpp"
#include "mvpd/calibration/camera.hpp"

namespace mvpd::capture {

// Formats a device may deliver (negotiated) and the two formats capture hands on (kGray8,
// kBgr8: every other format is converted or decoded in the camera thread).
enum class PixelFormat {
  kUnknown,
  kGray8,     // 8-bit luminance; V4L2 GREY, GenICam Mono8
  kBgr8,      // packed B,G,R; what OpenCV calls CV_8UC3
  kRgb8,      // packed R,G,B; V4L2 RGB24, GenICam RGB8
  kYuyv,      // V4L2 YUYV 4:2:2
  kNv12,      // V4L2 NV12 4:2:0
  kMjpeg,     // V4L2 MJPG: one JPEG per buffer
  kBayerRg8,  // GenICam BayerRG8
  kBayerGr8,
  kBayerBg8,
};

// "gray8", "bgr8", ... as used in recordings and logs.
const char* to_string(PixelFormat format);
// Parses the rig YAML spelling (yuyv, mjpeg, grey, rgb24, nv12, mono8, bayer_rg8, bayer_gr8,
// bayer_bg8, rgb8) and the recording spelling (gray8, bgr8). Errors: kInvalidInput.
Result<PixelFormat> parse_pixel_format(const std::string& name);
// Bytes per pixel of a delivered format (1 or 3); 0 for compressed or planar formats.
int bytes_per_pixel(PixelFormat format);

class BufferPool;

// One buffer of a BufferPool, exclusively owned. Move-only; returns itself to the pool when
// destroyed. The pool stays alive while any of its buffers is out (the pool is shared between
// its camera and the buffers' holders, which may outlive the camera: the one shared_ptr use).
class PooledBuffer {
 public:
  PooledBuffer() = default;
  PooledBuffer(PooledBuffer&& other) noexcept;
  PooledBuffer& operator=(PooledBuffer&& other) noexcept;
  PooledBuffer(const PooledBuffer&) = delete;
  PooledBuffer& operator=(const PooledBuffer&) = delete;
  ~PooledBuffer() { reset(); }

  explicit operator bool() const { return data_ != nullptr; }
  std::uint8_t* data() const { return data_; }
  std::size_t capacity() const { return capacity_; }
  // Gives the buffer back to its pool now.
  void reset();

 private:
  friend class BufferPool;
  PooledBuffer(std::shared_ptr<BufferPool> pool, std::uint8_t* data, std::size_t capacity)
      : pool_(std::move(pool)), data_(data), capacity_(capacity) {}
  std::shared_ptr<BufferPool> pool_;
  std::uint8_t* data_ = nullptr;
  std::size_t capacity_ = 0;
};

// A fixed number of equally sized buffers allocated up front. Thread-safe, never blocks.
class BufferPool : public std::enable_shared_from_this<BufferPool> {
 public:
  static std::shared_ptr<BufferPool> create(std::size_t count, std::size_t bytes);
  // A free buffer, or an empty handle when all are out (the caller counts a drop).
  PooledBuffer acquire();
  std::size_t available() const;
  std::size_t count() const { return count_; }
  std::size_t buffer_bytes() const { return bytes_; }

 private:
  friend class PooledBuffer;
  BufferPool(std::size_t count, std::size_t bytes);
  void release(std::uint8_t* data);

  std::size_t count_;
  std::size_t bytes_;
  std::unique_ptr<std::uint8_t[]> storage_;
  mutable std::mutex mutex_;
  std::vector<std::uint8_t*> free_;  // reserved to count_: push/pop never allocate
};

struct Frame {
  PooledBuffer buffer;  // pixels, row-major, `stride` bytes per row
  int width = 0;
  int height = 0;
  int stride = 0;
  PixelFormat format = PixelFormat::kUnknown;  // kGray8 or kBgr8 once delivered
  int camera = -1;                             // index of the camera in the rig
  std::uint64_t seq = 0;          // per-camera sequence number from the device (gaps = drops)
  std::int64_t device_ts_ns = 0;  // driver/camera timestamp (ns, the device's clock)
  std::int64_t host_ts_ns = 0;    // CLOCK_MONOTONIC when the frame reached user space
  // Synthetic and replay sources: the index of the scene frame (synthetic) or recorded set
  // (replay) this frame shows, else -1. A plain key: consumers that need ground truth look it up
  // in a GroundTruthSource of their own (ground_truth.hpp); capture never carries poses.
  std::int64_t scene_index = -1;
  // A trigger index that means the same instant on every camera of the rig, on every host (the
  // synthetic scenes' frame index; a remote camera's as its capture node sent it), else -1.
  // sync.match: trigger matches on it where every camera has one (synchronizer.hpp).
  std::int64_t trigger_index = -1;

  bool empty() const { return !buffer; }
  std::size_t bytes() const { return static_cast<std::size_t>(stride) * height; }
  const std::uint8_t* data() const { return buffer.data(); }
};

inline constexpr int kNumJoints = 15;  // Panoptic order, see synthetic.hpp
struct PersonPose {
  int id = 0;
  std::array<calib::Vec3, kNumJoints> joints{};  // mm, rig world frame
  // Appearance for the synthetic renderer (palette indices: shirt | trousers << 4 | skin << 8)
  // and body girth (limb radius scale); defaults elsewhere.
  std::uint32_t look = 0;
  double girth = 1.0;
};

// One frame per camera of the rig, matched in time.
struct FrameSet {
  std::uint64_t index = 0;        // emission counter of the synchronizer
  std::vector<Frame> frames;      // frames[i].camera == i
  std::int64_t timestamp_ns = 0;  // the matched timestamp (the earliest frame's)
  std::int64_t skew_ns = 0;       // max minus min matched timestamp
  std::int64_t emitted_ns = 0;    // CLOCK_MONOTONIC when the synchronizer completed the set
  std::int64_t scene_index = -1;  // frames[0].scene_index: the key into a GroundTruthSource

  // Releases the frames (back to their pools), keeping the vectors' capacity.
  void clear();
};

// Per-camera counters, written by the camera thread, read from anywhere.
struct CameraCounters {
  std::atomic<std::uint64_t> frames{0};         // delivered by the source
  std::atomic<std::uint64_t> drops{0};          // sequence gaps, incomplete buffers, no free buffer
  std::atomic<std::uint64_t> decode_errors{0};  // corrupt JPEG, bad buffer (EIO), wrong size
  std::atomic<std::uint64_t> reconnects{0};     // successful re-opens after a loss
  std::atomic<std::uint64_t> timeouts{0};       // waits for a frame that ran out
};

struct CameraCountersSnapshot {
  std::uint64_t frames = 0, drops = 0, decode_errors = 0, reconnects = 0, timeouts = 0;
};
CameraCountersSnapshot snapshot(const CameraCounters& counters);

}  // namespace mvpd::capture
