// The capture pipeline's camera threads: how a lost camera is re-opened (capture/pipeline.hpp,
// Source::reopen_backoff_max_ms()).
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include "mvpd/base/clock.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/capture/source.hpp"

namespace {

using namespace mvpd;
using namespace mvpd::capture;
using Clock = std::chrono::steady_clock;

// A camera that can be unplugged and plugged back, whose open() waits (up to 1 s, woken by a
// plug or by interrupt()) for the device to be there, as DdsSource waits for a remote camera's
// frames; it therefore asks for no re-open back-off. It records when each open() began and ended.
class PluggableSource final : public Source {
 public:
  PluggableSource() : Source("plug0", 0) {}
  void set_plugged(bool plugged) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      plugged_ = plugged;
    }
    cv_.notify_all();
  }
  void interrupt() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      interrupted_ = true;
    }
    cv_.notify_all();
  }
  int reopen_backoff_max_ms() const override { return 0; }
  struct OpenCall {
    Clock::time_point begin, end;
  };
  std::vector<OpenCall> open_calls() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return opens_;
  }

 protected:
  Status do_open() override {
    const auto begin = Clock::now();
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, std::chrono::seconds(1), [&] { return plugged_ || interrupted_; });
    interrupted_ = false;
    opens_.push_back({begin, Clock::now()});
    if (!plugged_) return error(ErrorCode::kUnavailable, "unplugged");
    geometry_ = {8, 8, PixelFormat::kGray8, 50};
    pool_ = BufferPool::create(pool_size_, 64);
    return {};
  }
  Status do_start() override { return {}; }
  Result<Frame> do_next(int timeout_ms) override {
    std::unique_lock<std::mutex> lock(mutex_);
    // One frame per 20 ms while plugged (the device's pace); an unplug ends the wait at once.
    cv_.wait_for(lock, std::chrono::milliseconds(std::min(timeout_ms, 20)),
                 [&] { return !plugged_ || interrupted_; });
    if (!plugged_) return error(ErrorCode::kUnavailable, "device lost");
    if (interrupted_) {
      interrupted_ = false;
      return error(ErrorCode::kTimeout, "interrupted");
    }
    Frame f;
    f.buffer = pool_->acquire();
    if (!f.buffer) return error(ErrorCode::kIo, "no free buffer");
    f.width = f.height = f.stride = 8;
    f.format = PixelFormat::kGray8;
    f.seq = ++seq_;
    f.host_ts_ns = f.device_ts_ns = monotonic_ns();
    return f;
  }
  void do_stop() override {}
  void do_close() override { pool_.reset(); }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool plugged_ = true;
  bool interrupted_ = false;
  std::uint64_t seq_ = 0;
  std::vector<OpenCall> opens_;
};

// Catches the pipeline ignoring a source's reopen_backoff_max_ms() of 0: its 100 ms doubling
// to 2 s back-off between re-opens would leave a remote camera whose frames are back unused for
// up to 2 s (the soak's flapping camera took 2.9 s to recover that way). The gaps between the
// failed re-opens must stay near zero (the back-off's would be 100, 200, 400 ms ...), and the
// camera must stream again as soon as it is plugged.
TEST(Pipeline, SourceThatWaitsForItsDeviceIsReopenedWithoutBackoff) {
  auto owned = std::make_unique<PluggableSource>();
  PluggableSource& src = *owned;
  std::vector<std::unique_ptr<Source>> sources;
  sources.push_back(std::move(owned));
  SynchronizerOptions so;
  PipelineOptions po;
  po.wait_timeout_ms = 100;
  CapturePipeline p(std::move(sources), so, 4, capture::RingPolicy::kKeepNewest, po);
  ASSERT_TRUE(p.start().ok());
  FrameSet set;
  ASSERT_TRUE(p.pop(set, 2000));
  src.set_plugged(false);
  const std::size_t opens_before = src.open_calls().size();
  // Long enough for three failed re-opens (each waits 1 s for the device).
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));
  EXPECT_EQ(p.camera_status()[0].state, CameraState::kLost);
  const auto calls = src.open_calls();
  ASSERT_GE(calls.size(), opens_before + 3) << "re-opens did not wait for the device";
  for (std::size_t i = opens_before + 1; i < calls.size(); ++i) {
    const auto gap = calls[i].begin - calls[i - 1].end;
    EXPECT_LT(gap, std::chrono::milliseconds(90)) << "re-open " << i << " came after a back-off";
  }
  src.set_plugged(true);
  const auto plugged_at = Clock::now();
  while (p.camera_status()[0].counters.reconnects == 0 &&
         Clock::now() - plugged_at < std::chrono::seconds(5)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(p.camera_status()[0].counters.reconnects, 1u);
  // The open() that was waiting returns with the plug: well inside its 1 s wait.
  EXPECT_LT(Clock::now() - plugged_at, std::chrono::milliseconds(700));
  ASSERT_TRUE(p.pop(set, 2000));
  p.stop();
}

// A camera whose every other frame is corrupt (what ReplaySource returns for a frame failing
// its CRC or its PNG header): kInvalidInput from next().
class CorruptingSource final : public Source {
 public:
  CorruptingSource() : Source("bad0", 0) {}

 protected:
  Status do_open() override {
    geometry_ = {8, 8, PixelFormat::kGray8, 50};
    pool_ = BufferPool::create(pool_size_, 64);
    return {};
  }
  Status do_start() override { return {}; }
  Result<Frame> do_next(int) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (++calls_ % 2 == 0) {
      counters_.decode_errors.fetch_add(1, std::memory_order_relaxed);
      return error(ErrorCode::kInvalidInput, "frame 7: checksum mismatch");
    }
    Frame f;
    f.buffer = pool_->acquire();
    if (!f.buffer) return error(ErrorCode::kIo, "no free buffer");
    f.width = f.height = f.stride = 8;
    f.format = PixelFormat::kGray8;
    f.seq = calls_;
    f.host_ts_ns = f.device_ts_ns = monotonic_ns();
    return f;
  }
  void do_stop() override {}
  void do_close() override { pool_.reset(); }

 private:
  std::uint64_t calls_ = 0;
};

// Catches corrupt frames during a replay going unlogged (counted in decode_errors, a debug line
// at most) and unseen by health: the camera's status carries the time of its last bad frame,
// and the warning comes once, not once per frame (about 100 bad frames in the second here).
TEST(Pipeline, BadFramesAreWarnedAboutAtALimitedRateAndStamped) {
  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(1000);
  auto logger = std::make_shared<spdlog::logger>("capture-test", sink);
  auto previous = spdlog::default_logger();
  spdlog::set_default_logger(logger);
  std::vector<std::unique_ptr<Source>> sources;
  sources.push_back(std::make_unique<CorruptingSource>());
  SynchronizerOptions so;
  PipelineOptions po;
  po.wait_timeout_ms = 100;
  CapturePipeline p(std::move(sources), so, 4, capture::RingPolicy::kKeepNewest, po);
  const std::int64_t started = monotonic_ns();
  ASSERT_TRUE(p.start().ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const CameraStatus status = p.camera_status()[0];
  p.stop();
  spdlog::set_default_logger(previous);
  EXPECT_GE(status.counters.decode_errors, 10u);
  EXPECT_GT(status.last_bad_frame_ns, started);
  int warnings = 0;
  for (const std::string& line : sink->last_formatted()) {
    if (line.find("camera 'bad0': bad frame: frame 7: checksum mismatch\n") != std::string::npos)
      ++warnings;
  }
  std::string all;
  for (const std::string& line : sink->last_formatted()) all += line;
  EXPECT_EQ(warnings, 1) << "one warning per 10 s, not one per bad frame:\n" << all;
}

}  // namespace
