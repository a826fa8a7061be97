// GigE Vision cameras through Aravis (`source: gige`).
//
// Opened by IP address (no discovery traffic), or by serial number / device id (Aravis then
// BROADCASTS a discovery packet: only inside a private network namespace in tests). Sets pixel
// format (Mono8, BayerRG8/GR8/BG8 debayered to bgr8, RGB8), ROI, frame rate, exposure, gain,
// trigger mode (free-run, software, hardware line), packet size and resend; pushes a stream
// buffer pool of `buffers` buffers; enables PTP when the camera offers it. Incomplete and
// timed-out buffers and frame-id gaps count as drops. A lost control channel (Aravis'
// "control-lost" signal, from its heartbeat thread: the handler only sets a flag) makes next()
// report kUnavailable, and the camera thread reconnects.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "mvpd/capture/options/options.hpp"
#include "mvpd/capture/source.hpp"

namespace mvpd::capture {

// Converts one GenICam image (Mono8, BayerRG8/GR8/BG8, RGB8; `width` x `height`, packed rows)
// into `out` (gray8 for Mono8, else bgr8, packed rows). Pure; thread-safe.
// Errors: kInternal for another format.
Status convert_genicam(PixelFormat raw, const std::uint8_t* in, int width, int height,
                       std::uint8_t* out);

class GigeSource final : public Source {
 public:
  // `options` must hold GigeOptions (options.gige() != nullptr).
  GigeSource(std::string name, int camera_index, const SourceOptions& options);
  ~GigeSource() override;

  // Fires the camera's software trigger (trigger: software). Any thread; thread-safe with
  // next(). Errors: kInvalidInput when the camera is not software-triggered, kUnavailable.
  Status software_trigger() override;
  bool software_triggered() const override { return config_.trigger == TriggerMode::kSoftware; }
  // Statistics from the Aravis stream since open().
  std::uint64_t incomplete_buffers() const { return incomplete_.load(); }
  bool ptp_enabled() const { return ptp_; }
  std::string device_id() const { return device_id_; }

 protected:
  Status do_open() override;
  Status do_start() override;
  Result<Frame> do_next(int timeout_ms) override;
  void do_stop() override;
  void do_close() override;

 private:
  struct Impl;
  static void on_control_lost(void* device, void* self);
  SourceOptions config_;
  GigeOptions gige_;  // config_'s GigE part
  std::unique_ptr<Impl> impl_;
  std::mutex
      camera_mutex_;  // the ArvCamera's lifetime vs. software_trigger() from the trigger thread
  std::atomic<bool> control_lost_{false};
  std::atomic<std::uint64_t> incomplete_{0};
  bool have_id_ = false;
  std::uint64_t last_id_ = 0;
  bool ptp_ = false;
  std::string device_id_;
  PixelFormat raw_format_ = PixelFormat::kGray8;
};

}  // namespace mvpd::capture
