// Replay cameras (`source: replay`): one camera of a recording, with its recorded timestamps
// (device and host), each frame stamped with its sets index as scene_index, paced in real time by
// the recorded host times or as fast as the consumer takes frames (realtime: false), optionally
// looping (timestamps keep increasing across loops).
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>

#include "mvpd/capture/options/options.hpp"
#include "mvpd/capture/recording.hpp"
#include "mvpd/capture/source.hpp"

namespace mvpd::capture {

class ReplaySource final : public Source {
 public:
  // Plays camera options.camera (default: `name`) of the recording at options.path.
  ReplaySource(std::string name, int camera_index, const ReplayOptions& options);
  ~ReplaySource() override;
  void interrupt() override;

 protected:
  Status do_open() override;
  Status do_start() override;
  Result<Frame> do_next(int timeout_ms) override;
  void do_stop() override;
  void do_close() override;

 private:
  ReplayOptions config_;
  std::unique_ptr<Recording> recording_;
  int camera_ = -1;
  std::size_t position_ = 0;
  std::int64_t loop_offset_ns_ = 0;
  std::int64_t start_host_ns_ = 0;
  std::int64_t first_ts_ns_ = 0;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool interrupted_ = false;
};

}  // namespace mvpd::capture
