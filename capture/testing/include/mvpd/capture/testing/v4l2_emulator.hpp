// An in-process V4L2 capture device behind the V4l2Syscalls seam: the real V4l2Source code runs
// against it where no /dev/video exists (tests, benchmarks, demos).
//
// It implements the parts of the ioctl protocol a capture application uses: QUERYCAP, ENUM_FMT,
// G_FMT/S_FMT/TRY_FMT (adjusting unsupported requests the way drivers do), G_PARM/S_PARM,
// QUERYCTRL/G_CTRL/S_CTRL (exposure_auto, exposure_absolute, autogain, gain), REQBUFS, QUERYBUF,
// mmap, QBUF, DQBUF (non-blocking and blocking), STREAMON/STREAMOFF, and poll. The sensor
// produces one frame per frame interval (CLOCK_MONOTONIC), fills the oldest queued buffer, and
// drops the frame (the sequence number still advances) when no buffer is queued, like vb2.
//
// Failure injection, each thread-safe and callable while a camera thread streams:
// spurious EAGAIN, EIO from DQBUF, buffers flagged V4L2_BUF_FLAG_ERROR, corrupt JPEG payloads,
// sensor stall, sequence gaps, unplug (ENODEV mid-stream, POLLERR, open() fails) and replug.
#pragma once

#include <linux/videodev2.h>

#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "mvpd/capture/v4l2.hpp"

namespace mvpd::capture::testing {

struct EmulatedFormat {
  std::uint32_t fourcc;
  int width;
  int height;
};

struct V4l2EmulatorOptions {
  std::string path = "/dev/video0";
  std::string card = "mvpd emulated camera";
  std::vector<EmulatedFormat> formats = {{V4L2_PIX_FMT_YUYV, 64, 48},
                                         {V4L2_PIX_FMT_MJPEG, 64, 48},
                                         {V4L2_PIX_FMT_GREY, 64, 48},
                                         {V4L2_PIX_FMT_RGB24, 64, 48},
                                         {V4L2_PIX_FMT_NV12, 64, 48}};
  double max_fps = 120;
  double default_fps = 30;
  std::uint32_t max_buffers = 32;
  bool has_exposure = true;
  bool has_gain = true;
};

class V4l2Emulator final : public V4l2Syscalls {
 public:
  explicit V4l2Emulator(V4l2EmulatorOptions options = {});
  ~V4l2Emulator() override;

  // V4l2Syscalls (thread-safe).
  int open(const char* path, int flags) override;
  int close(int fd) override;
  int ioctl(int fd, unsigned long request, void* arg) override;
  void* mmap(void* addr, std::size_t length, int prot, int flags, int fd, off_t offset) override;
  int munmap(void* addr, std::size_t length) override;
  int poll(struct pollfd* fds, nfds_t nfds, int timeout_ms) override;
  ssize_t read(int fd, void* buffer, std::size_t count) override;

  // Failure injection.
  void inject_eagain(int count);         // next DQBUFs fail with EAGAIN although a frame is ready
  void inject_dqbuf_eio(int count);      // next DQBUFs fail with EIO (the buffer stays queued)
  void inject_buffer_error(int count);   // next frames come back with V4L2_BUF_FLAG_ERROR
  void inject_corrupt_jpeg(int count);   // next MJPEG payloads are damaged after the SOI marker
  void inject_sequence_gap(int frames);  // the sensor skips this many frames
  void set_stalled(bool stalled);        // the sensor stops / resumes producing frames
  void unplug();                         // the device disappears (ENODEV) until replug()
  void replug();

  // Inspection.
  int open_count() const;     // file descriptors open now
  int mapping_count() const;  // buffers mapped now
  bool streaming() const;
  std::uint32_t current_fourcc() const;
  double current_fps() const;
  std::int32_t control(std::uint32_t id) const;
  std::uint64_t frames_produced() const;  // by the sensor, including frames it had to drop

  // The deterministic test pattern: byte value at (x, y) of frame `sequence` for one plane.
  static std::uint8_t pattern(std::uint32_t sequence, int x, int y);

 private:
  struct Buffer {
    std::vector<std::uint8_t> memory;
    bool queued = false;
    bool done = false;
    bool mapped = false;
    v4l2_buffer info{};
  };
  struct Control {
    v4l2_queryctrl query{};
    std::int32_t value = 0;
  };

  int do_ioctl(unsigned long request, void* arg, bool nonblocking,
               std::unique_lock<std::mutex>& lock);
  void adjust_format(v4l2_pix_format& pix) const;
  void advance(std::int64_t now_ns);
  void fill(Buffer& buffer, std::uint32_t sequence);
  bool frame_ready() const;
  std::int64_t period_ns() const;

  const V4l2EmulatorOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<int, int> fds_;  // fd -> open flags
  int next_fd_ = 1000;
  int owner_fd_ = -1;  // the fd that allocated buffers
  bool present_ = true;
  v4l2_pix_format format_{};
  v4l2_fract timeperframe_{1, 30};
  std::map<std::uint32_t, Control> controls_;
  std::vector<Buffer> buffers_;
  std::vector<std::uint32_t> done_order_;
  bool streaming_ = false;
  std::int64_t next_frame_ns_ = 0;
  std::uint32_t sequence_ = 0;
  std::uint64_t produced_ = 0;
  int mapped_ = 0;
  int eagain_ = 0, eio_ = 0, buffer_error_ = 0, corrupt_jpeg_ = 0, gap_ = 0;
  bool stalled_ = false;
  std::uint32_t queue_order_ = 0;
  std::vector<std::uint8_t> scratch_;
};

}  // namespace mvpd::capture::testing
