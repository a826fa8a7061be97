#include "mvpd/capture/gige.hpp"

#include "glib_error.hpp"

#include <arv.h>

#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include <spdlog/spdlog.h>

namespace mvpd::capture {

namespace {

// Owns one GObject reference.
template <typename T>
class GPtr {
 public:
  GPtr() = default;
  explicit GPtr(T* p) : p_(p) {}
  GPtr(GPtr&& o) noexcept : p_(o.p_) { o.p_ = nullptr; }
  GPtr& operator=(GPtr&& o) noexcept {
    if (this != &o) {
      reset();
      p_ = o.p_;
      o.p_ = nullptr;
    }
    return *this;
  }
  GPtr(const GPtr&) = delete;
  GPtr& operator=(const GPtr&) = delete;
  ~GPtr() { reset(); }
  T* get() const { return p_; }
  explicit operator bool() const { return p_ != nullptr; }
  void reset() {
    if (p_ != nullptr) g_object_unref(p_);
    p_ = nullptr;
  }

 private:
  T* p_ = nullptr;
};

// Takes a GError (freed), returns its message only: for the warnings that are not errors.
std::string take_message(GError*& err) {
  std::string m = err != nullptr ? err->message : "unknown error";
  g_clear_error(&err);
  return m;
}

// Aravis opens a device by its id ("Vendor-Model-Serial"), user id, "Vendor-Serial", MAC or
// address, but not by the bare serial number a rig gives: find the device reporting that serial
// (a discovery broadcast) and return its id. Serialised: the device list is Aravis-global and
// indexed, so two camera threads resolving at once could read each other's list.
Result<std::string> device_id_for_serial(const std::string& serial) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  arv_update_device_list();
  const unsigned int n = arv_get_n_devices();
  for (unsigned int i = 0; i < n; ++i) {
    const char* s = arv_get_device_serial_nbr(i);
    const char* id = arv_get_device_id(i);
    if (s != nullptr && id != nullptr && serial == s) return std::string(id);
  }
  return make_error(ErrorCode::kUnavailable, "no camera with serial number '" + serial +
                                                 "' answered discovery (" + std::to_string(n) +
                                                 " device" + (n == 1 ? "" : "s") + " found)");
}

const char* genicam_name(PixelFormat f) {
  switch (f) {
    case PixelFormat::kGray8:
      return "Mono8";
    case PixelFormat::kBayerRg8:
      return "BayerRG8";
    case PixelFormat::kBayerGr8:
      return "BayerGR8";
    case PixelFormat::kBayerBg8:
      return "BayerBG8";
    case PixelFormat::kRgb8:
      return "RGB8Packed";
    default:
      return nullptr;
  }
}

}  // namespace

Status convert_genicam(PixelFormat raw, const std::uint8_t* data, int w, int h, std::uint8_t* dst) {
  auto* in = const_cast<std::uint8_t*>(data);
  cv::Mat out(h, w, raw == PixelFormat::kGray8 ? CV_8UC1 : CV_8UC3, dst);
  switch (raw) {
    case PixelFormat::kGray8:
      std::memcpy(dst, in, static_cast<std::size_t>(w) * h);
      break;
    // OpenCV names Bayer patterns by the second row's first two pixels: GenICam RG (first row
    // R G) is OpenCV BG, and so on.
    case PixelFormat::kBayerRg8:
      cv::cvtColor(cv::Mat(h, w, CV_8UC1, in), out, cv::COLOR_BayerBG2BGR);
      break;
    case PixelFormat::kBayerGr8:
      cv::cvtColor(cv::Mat(h, w, CV_8UC1, in), out, cv::COLOR_BayerGB2BGR);
      break;
    case PixelFormat::kBayerBg8:
      cv::cvtColor(cv::Mat(h, w, CV_8UC1, in), out, cv::COLOR_BayerRG2BGR);
      break;
    case PixelFormat::kRgb8:
      cv::cvtColor(cv::Mat(h, w, CV_8UC3, in), out, cv::COLOR_RGB2BGR);
      break;
    default:
      return make_error(ErrorCode::kInternal, "unhandled GenICam pixel format");
  }
  return {};
}

struct GigeSource::Impl {
  GPtr<ArvCamera> camera;
  GPtr<ArvStream> stream;
  gulong lost_handler = 0;
  guint payload = 0;
  bool acquiring = false;
};

GigeSource::GigeSource(std::string name, int camera_index, const SourceOptions& config)
    : Source(std::move(name), camera_index),
      config_(config),
      gige_(config.gige() != nullptr ? *config.gige() : GigeOptions{}),
      impl_(std::make_unique<Impl>()) {}

GigeSource::~GigeSource() {
  close();
}

void GigeSource::on_control_lost(void*, void* self) {
  // Aravis heartbeat thread: only flag it; the camera thread acts on it.
  static_cast<GigeSource*>(self)->control_lost_.store(true, std::memory_order_release);
}

Status GigeSource::do_open() {
  PixelFormat want = PixelFormat::kGray8;
  if (!config_.pixel_format.empty()) {
    auto f = parse_pixel_format(config_.pixel_format);
    if (!f.ok()) return error(ErrorCode::kInvalidInput, f.error().message);
    want = *f;
  }
  if (genicam_name(want) == nullptr) {
    return error(
        ErrorCode::kInvalidInput,
        std::string("pixel format ") + to_string(want) +
            " is not supported for GigE cameras (mono8, bayer_rg8, bayer_gr8, bayer_bg8, rgb8)");
  }
  raw_format_ = want;
  std::string id;
  if (!gige_.address.empty()) {
    id = gige_.address;  // on a local subnet Aravis opens it without discovery
  } else if (!gige_.serial.empty()) {
    auto resolved = device_id_for_serial(gige_.serial);
    if (!resolved.ok()) {
      return error(resolved.error().code, "cannot open GigE camera with serial number '" +
                                              gige_.serial + "': " + resolved.error().message);
    }
    id = *resolved;
  } else {
    id = gige_.camera_name;
  }
  if (id.empty()) {
    return error(ErrorCode::kInvalidInput, "gige source needs address, serial or camera_name");
  }
  control_lost_.store(false);
  g_autoptr(GError) err = nullptr;  // freed on every path
  {
    GPtr<ArvCamera> opened(arv_camera_new(id.c_str(), &err));
    std::lock_guard<std::mutex> lock(camera_mutex_);
    impl_->camera = std::move(opened);
  }
  if (!impl_->camera) {
    Error e = take_gerror(err, "cannot open GigE camera '" + id + "'");
    // No answer at the address (or no such serial yet) is a camera that may come back: the
    // pipeline retries it. Only a refused setting is the user's to fix.
    return error(e.code == ErrorCode::kInvalidInput ? e.code : ErrorCode::kUnavailable, e.message);
  }
  ArvCamera* cam = impl_->camera.get();
  ArvDevice* device = arv_camera_get_device(cam);
  impl_->lost_handler =
      g_signal_connect(device, "control-lost", G_CALLBACK(&GigeSource::on_control_lost), this);
  const char* dev_id = arv_camera_get_device_id(cam, nullptr);
  device_id_ = dev_id != nullptr ? dev_id : id;

  auto check = [&](const std::string& what) -> Status {
    if (err == nullptr) return {};
    Error e = take_gerror(err, "camera " + id + ": " + what);
    return error(e.code, e.message);
  };

  arv_camera_set_acquisition_mode(cam, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
  MVPD_TRY(check("setting continuous acquisition"));
  arv_camera_set_pixel_format_from_string(cam, genicam_name(want), &err);
  if (err != nullptr && want == PixelFormat::kRgb8) {  // SFNC 2 spelling
    g_clear_error(&err);
    arv_camera_set_pixel_format_from_string(cam, "RGB8", &err);
  }
  MVPD_TRY(check(std::string("setting pixel format ") + genicam_name(want)));

  gint x = 0, y = 0, w = 0, h = 0;
  arv_camera_get_region(cam, &x, &y, &w, &h, &err);
  MVPD_TRY(check("reading the region"));
  const int rw = config_.width > 0 ? config_.width : w;
  const int rh = config_.height > 0 ? config_.height : h;
  arv_camera_set_region(cam, gige_.offset_x, gige_.offset_y, rw, rh, &err);
  MVPD_TRY(check("setting the region " + std::to_string(rw) + "x" + std::to_string(rh) + "+" +
                 std::to_string(gige_.offset_x) + "+" + std::to_string(gige_.offset_y)));
  arv_camera_get_region(cam, &x, &y, &w, &h, &err);
  MVPD_TRY(check("reading the region"));
  if (w != rw || h != rh) {
    return error(ErrorCode::kInvalidInput, "camera " + id + " set its region to " +
                                               std::to_string(w) + "x" + std::to_string(h) +
                                               " instead of " + std::to_string(rw) + "x" +
                                               std::to_string(rh));
  }

  // Trigger before frame rate: some cameras lock AcquisitionFrameRate while triggered.
  switch (config_.trigger) {
    case TriggerMode::kFreeRun:
      arv_camera_clear_triggers(cam, &err);
      if (err != nullptr) g_clear_error(&err);  // cameras without trigger support free-run anyway
      if (config_.fps > 0 && arv_camera_is_frame_rate_available(cam, nullptr)) {
        arv_camera_set_frame_rate(cam, config_.fps, &err);
        MVPD_TRY(check("setting the frame rate"));
      }
      break;
    case TriggerMode::kSoftware:
      arv_camera_set_trigger(cam, "Software", &err);
      MVPD_TRY(check("enabling the software trigger"));
      break;
    case TriggerMode::kHardware:
      arv_camera_set_trigger(cam, config_.trigger_line.c_str(), &err);
      MVPD_TRY(check("enabling the hardware trigger on " + config_.trigger_line));
      break;
  }
  if (config_.exposure_us) {
    if (arv_camera_is_exposure_auto_available(cam, nullptr)) {
      arv_camera_set_exposure_time_auto(cam, ARV_AUTO_OFF, &err);
      MVPD_TRY(check("disabling auto exposure"));
    }
    arv_camera_set_exposure_time(cam, *config_.exposure_us, &err);
    MVPD_TRY(check("setting the exposure time"));
  } else if (arv_camera_is_exposure_auto_available(cam, nullptr)) {
    arv_camera_set_exposure_time_auto(cam, ARV_AUTO_CONTINUOUS, &err);
    MVPD_TRY(check("enabling auto exposure"));
  }
  if (config_.gain_db) {
    if (arv_camera_is_gain_auto_available(cam, nullptr)) {
      arv_camera_set_gain_auto(cam, ARV_AUTO_OFF, &err);
      MVPD_TRY(check("disabling auto gain"));
    }
    arv_camera_set_gain(cam, *config_.gain_db, &err);
    MVPD_TRY(check("setting the gain"));
  } else if (arv_camera_is_gain_auto_available(cam, nullptr)) {
    arv_camera_set_gain_auto(cam, ARV_AUTO_CONTINUOUS, &err);
    MVPD_TRY(check("enabling auto gain"));
  }

  if (arv_camera_is_gv_device(cam)) {
    if (gige_.packet_size > 0) {
      arv_camera_gv_set_packet_size(cam, gige_.packet_size, &err);
      MVPD_TRY(check("setting the packet size"));
    } else {
      arv_camera_gv_auto_packet_size(cam, &err);
      if (err != nullptr) {
        spdlog::warn("camera '{}': packet size negotiation failed ({}); keeping the default",
                     name(), take_message(err));
      }
    }
    // PTP: device timestamps on a shared clock, when the camera has it.
    for (const char* feature : {"PtpEnable", "GevIEEE1588"}) {
      if (arv_camera_is_feature_available(cam, feature, nullptr)) {
        arv_camera_set_boolean(cam, feature, TRUE, &err);
        if (err == nullptr) {
          ptp_ = true;
          break;
        }
        g_clear_error(&err);
      }
    }
  }

  impl_->payload = arv_camera_get_payload(cam, &err);
  MVPD_TRY(check("reading the payload size"));
  impl_->stream = GPtr<ArvStream>(arv_camera_create_stream(cam, nullptr, nullptr, &err));
  if (!impl_->stream) {
    Error e = take_gerror(err, "camera " + id + ": cannot create stream");
    return error(e.code, e.message);
  }
  if (ARV_IS_GV_STREAM(impl_->stream.get())) {
    g_object_set(impl_->stream.get(), "packet-resend",
                 gige_.packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS
                                     : ARV_GV_STREAM_PACKET_RESEND_NEVER,
                 nullptr);
  }
  const int nbuf = std::max(2, config_.buffers);
  for (int i = 0; i < nbuf; ++i) {
    arv_stream_push_buffer(impl_->stream.get(), arv_buffer_new(impl_->payload, nullptr));
  }
  geometry_.width = w;
  geometry_.height = h;
  geometry_.format = want == PixelFormat::kGray8 ? PixelFormat::kGray8 : PixelFormat::kBgr8;
  geometry_.fps = config_.fps;
  if (arv_camera_is_frame_rate_available(cam, nullptr)) {
    const double fps = arv_camera_get_frame_rate(cam, nullptr);
    if (fps > 0) geometry_.fps = fps;
  }
  pool_ = BufferPool::create(pool_size_,
                             static_cast<std::size_t>(w) * h *
                                 static_cast<std::size_t>(bytes_per_pixel(geometry_.format)));
  spdlog::info("camera '{}': GigE {} {}x{} {} at {:.2f} fps, {} buffers of {} bytes{}", name(),
               device_id_, w, h, genicam_name(want), geometry_.fps, nbuf, impl_->payload,
               ptp_ ? ", PTP" : "");
  return {};
}

Status GigeSource::do_start() {
  g_autoptr(GError) err = nullptr;  // freed on every path
  arv_camera_start_acquisition(impl_->camera.get(), &err);
  if (err != nullptr) {
    Error e = take_gerror(err, "starting acquisition");
    return error(e.code, e.message);
  }
  impl_->acquiring = true;
  have_id_ = false;
  return {};
}

Status GigeSource::software_trigger() {
  if (config_.trigger != TriggerMode::kSoftware) {
    return error(ErrorCode::kInvalidInput, "not configured for software triggering");
  }
  std::lock_guard<std::mutex> lock(camera_mutex_);
  if (state() != CameraState::kStreaming || !impl_->camera) {
    return error(ErrorCode::kUnavailable,
                 std::string("software_trigger() in state ") + to_string(state()));
  }
  g_autoptr(GError) err = nullptr;  // freed on every path
  arv_camera_software_trigger(impl_->camera.get(), &err);
  if (err != nullptr) {
    Error e = take_gerror(err, "software trigger");
    return error(e.code, e.message);
  }
  return {};
}

Result<Frame> GigeSource::do_next(int timeout_ms) {
  if (control_lost_.load(std::memory_order_acquire)) {
    return error(ErrorCode::kUnavailable, "control channel lost");
  }
  ArvBuffer* buffer =
      arv_stream_timeout_pop_buffer(impl_->stream.get(), static_cast<guint64>(timeout_ms) * 1000);
  if (buffer == nullptr) {
    if (control_lost_.load(std::memory_order_acquire)) {
      return error(ErrorCode::kUnavailable, "control channel lost");
    }
    return error(ErrorCode::kTimeout, "no frame within " + std::to_string(timeout_ms) + " ms");
  }
  const std::int64_t host_ns = monotonic_ns();
  // Give the buffer back to the stream whatever happens below.
  struct Requeue {
    ArvStream* stream;
    ArvBuffer* buffer;
    ~Requeue() { arv_stream_push_buffer(stream, buffer); }
  } requeue{impl_->stream.get(), buffer};

  const std::uint64_t id = arv_buffer_get_frame_id(buffer);
  if (have_id_ && id > last_id_ + 1) {
    counters_.drops.fetch_add(id - last_id_ - 1, std::memory_order_relaxed);
  }
  have_id_ = true;
  last_id_ = id;
  const ArvBufferStatus status = arv_buffer_get_status(buffer);
  if (status != ARV_BUFFER_STATUS_SUCCESS) {
    incomplete_.fetch_add(1, std::memory_order_relaxed);
    counters_.drops.fetch_add(1, std::memory_order_relaxed);
    return error(ErrorCode::kIo, "incomplete buffer " + std::to_string(id) + " (status " +
                                     std::to_string(static_cast<int>(status)) + ")");
  }
  std::size_t size = 0;
  const auto* data = static_cast<const std::uint8_t*>(arv_buffer_get_data(buffer, &size));
  const int w = arv_buffer_get_image_width(buffer);
  const int h = arv_buffer_get_image_height(buffer);
  const int in_bpp = raw_format_ == PixelFormat::kRgb8 ? 3 : 1;
  if (w != geometry_.width || h != geometry_.height ||
      size < static_cast<std::size_t>(w) * h * in_bpp) {
    counters_.decode_errors.fetch_add(1, std::memory_order_relaxed);
    return error(ErrorCode::kIo, "buffer " + std::to_string(id) + " has an unexpected size");
  }
  Frame frame;
  frame.buffer = pool_->acquire();
  if (!frame.buffer) {
    counters_.drops.fetch_add(1, std::memory_order_relaxed);
    return error(ErrorCode::kIo, "no free frame buffer (consumer too slow)");
  }
  if (Status st = convert_genicam(raw_format_, data, w, h, frame.buffer.data()); !st.ok()) {
    return std::move(st).error();
  }
  frame.width = w;
  frame.height = h;
  frame.stride = w * bytes_per_pixel(geometry_.format);
  frame.format = geometry_.format;
  frame.seq = id;
  frame.device_ts_ns = static_cast<std::int64_t>(arv_buffer_get_timestamp(buffer));
  frame.host_ts_ns = host_ns;
  return frame;
}

void GigeSource::do_stop() {
  if (impl_->acquiring && impl_->camera) {
    g_autoptr(GError) err = nullptr;  // freed on every path
    arv_camera_stop_acquisition(impl_->camera.get(), &err);
    if (err != nullptr) g_clear_error(&err);  // a lost camera cannot be stopped: fine
  }
  impl_->acquiring = false;
}

void GigeSource::do_close() {
  do_stop();
  impl_->stream.reset();  // frees the stream buffers it holds
  if (impl_->camera && impl_->lost_handler != 0) {
    g_signal_handler_disconnect(arv_camera_get_device(impl_->camera.get()), impl_->lost_handler);
  }
  impl_->lost_handler = 0;
  std::lock_guard<std::mutex> lock(camera_mutex_);
  impl_->camera.reset();
  pool_.reset();
}

}  // namespace mvpd::capture
