#include "mvpd/capture/pipeline.hpp"
#include "mvpd/base/thread_name.hpp"

#include <algorithm>
#include <chrono>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "mvpd/capture/v4l2.hpp"
#ifdef MVPD_CAPTURE_HAVE_GIGE
#include "mvpd/capture/gige.hpp"
#endif
#include "mvpd/capture/replay.hpp"
#include "mvpd/capture/synthetic_charuco.hpp"

namespace mvpd::capture {

namespace {

// The charuco scene of camera `camera_index`: shared with every camera of the rig that names the
// same board, seed and fps (they see the same board at the same instant), placed in front of
// all of them.
Result<std::shared_ptr<CharucoScene>> charuco_scene(
    const RigOptions& rig, int camera_index, std::vector<std::shared_ptr<CharucoScene>>* scenes) {
  const CameraOptions& cam = rig.cameras[static_cast<std::size_t>(camera_index)];
  const SyntheticOptions& y = *cam.source.synthetic();
  if (scenes != nullptr) {
    for (const auto& s : *scenes)
      if (s->board_path() == y.board && s->seed() == y.seed && s->fps() == cam.source.fps &&
          s->floor_frames() == y.floor_frames)
        return s;
  }
  auto board = calib::load_board(y.board);
  if (!board.ok())
    return make_error(ErrorCode::kInvalidInput,
                      "camera '" + cam.name + "': " + board.error().message);
  std::vector<calib::Camera> viewers;
  for (const auto& c : rig.cameras) {
    const SyntheticOptions* o = c.source.synthetic();
    if (o != nullptr && o->scene == SyntheticSceneKind::kCharuco && o->board == y.board &&
        o->seed == y.seed && c.source.fps == cam.source.fps && o->floor_frames == y.floor_frames)
      viewers.push_back(c.calibration);
  }
  MVPD_ASSIGN_OR_RETURN(auto scene, CharucoScene::create(board.value(), y.board, std::move(viewers),
                                                         y.seed, cam.source.fps, y.floor_frames));
  if (scenes != nullptr) scenes->push_back(scene);
  return scene;
}

}  // namespace

Result<std::unique_ptr<Source>> make_source(
    const RigOptions& rig, int camera_index, const PipelineOptions& options,
    std::vector<std::shared_ptr<SyntheticScene>>& scenes,
    std::vector<std::shared_ptr<CharucoScene>>* charuco_scenes) {
  const CameraOptions& cam = rig.cameras[static_cast<std::size_t>(camera_index)];
  const SourceOptions& src = cam.source;
  switch (src.type()) {
    case SourceType::kV4l2:
      return std::unique_ptr<Source>(new V4l2Source(
          cam.name, camera_index, src, options.v4l2 ? *options.v4l2 : real_v4l2_syscalls()));
    case SourceType::kSynthetic: {
      if (src.synthetic()->scene == SyntheticSceneKind::kCharuco) {
        MVPD_ASSIGN_OR_RETURN(auto scene, charuco_scene(rig, camera_index, charuco_scenes));
        return std::unique_ptr<Source>(new CharucoSource(cam.name, camera_index, cam, scene));
      }
      // One scene per (persons, seed, fps): cameras sharing it see the same people.
      const SyntheticOptions& y = *src.synthetic();
      std::shared_ptr<SyntheticScene> scene;
      for (const auto& s : scenes) {
        if (s->persons() == y.persons && s->fps() == src.fps && s->seed() == y.seed &&
            s->style() == people_style(y.scene))
          scene = s;
      }
      if (!scene) {
        scene = std::make_shared<SyntheticScene>(y.persons, y.seed, src.fps, people_style(y.scene),
                                                 options.synthetic_shared_clock);
        scenes.push_back(scene);
      }
      return std::unique_ptr<Source>(new SyntheticSource(cam.name, camera_index, cam, scene));
    }
    case SourceType::kReplay:
      return std::unique_ptr<Source>(new ReplaySource(cam.name, camera_index, *src.replay()));
    case SourceType::kDds:
      if (!options.external_sources)
        return make_error(ErrorCode::kInvalidInput,
                          "camera '" + cam.name +
                              "': source type dds needs a program that receives frames over DDS "
                              "(the mvpd daemon)");
      return options.external_sources(rig, camera_index);
    case SourceType::kGige:
#ifdef MVPD_CAPTURE_HAVE_GIGE
      return std::unique_ptr<Source>(new GigeSource(cam.name, camera_index, src));
#else
      return make_error(
          ErrorCode::kInvalidInput,
          "camera '" + cam.name + "': this build has no GigE Vision support (Aravis)");
#endif
  }
  return make_error(ErrorCode::kInternal, "unknown source type");
}

Result<std::unique_ptr<CapturePipeline>> CapturePipeline::create(const RigOptions& rig,
                                                                 const PipelineOptions& options) {
  if (rig.cameras.empty()) return make_error(ErrorCode::kInvalidInput, "the rig has no cameras");
  std::vector<std::unique_ptr<Source>> sources;
  std::vector<std::shared_ptr<SyntheticScene>> scenes;
  std::vector<std::shared_ptr<CharucoScene>> charuco_scenes;
  for (int i = 0; i < static_cast<int>(rig.cameras.size()); ++i) {
    MVPD_ASSIGN_OR_RETURN(auto s, make_source(rig, i, options, scenes, &charuco_scenes));
    sources.push_back(std::move(s));
  }
  SynchronizerOptions sync =
      SynchronizerOptions::from(rig.sync, static_cast<int>(rig.cameras.size()));
  sync.queue_depth = options.sync_queue_depth;
  bool all_fast_replay = true;
  for (const auto& c : rig.cameras) {
    all_fast_replay =
        all_fast_replay && c.source.replay() != nullptr && !c.source.replay()->realtime;
  }
  if (all_fast_replay) {
    // Files do not stall and every recorded set is complete: a camera thread that starts late
    // (a loaded machine) must not make the others' first frames expire.
    sync.max_wait_ns = std::max<std::int64_t>(sync.max_wait_ns, 10'000'000'000LL);
  }
  const auto policy = options.ring_policy.value_or(rig.sync.ring_policy);
  auto p = std::make_unique<CapturePipeline>(
      std::move(sources), sync, static_cast<std::size_t>(std::max(1, rig.sync.ring_size)), policy,
      options);
  p->scenes_ = scenes;
  p->charuco_scenes_ = charuco_scenes;
  return p;
}

CapturePipeline::CapturePipeline(std::vector<std::unique_ptr<Source>> sources,
                                 const SynchronizerOptions& sync, std::size_t ring_size,
                                 RingPolicy policy, const PipelineOptions& options)
    : options_(options) {
  SynchronizerOptions so = sync;
  so.num_cameras = static_cast<int>(sources.size());
  ring_ = std::make_unique<FrameSetRing>(ring_size, so.num_cameras, policy);
  sync_ = std::make_unique<Synchronizer>(so, *ring_);
  // Frames may sit in the synchronizer queue, its outbox (one set per camera thread), the ring,
  // the consumer's set and in flight.
  const std::size_t pool =
      so.queue_depth + ring_->stats().capacity + static_cast<std::size_t>(so.num_cameras) + 4;
  for (auto& s : sources) {
    s->set_pool_size(pool);
    auto r = std::make_unique<Runner>();
    r->source = std::move(s);
    runners_.push_back(std::move(r));
  }
}

CapturePipeline::~CapturePipeline() {
  stop();
}

Status CapturePipeline::start() {
  if (started_) return make_error(ErrorCode::kInternal, "capture pipeline started twice");
  for (auto& r : runners_) {
    Status s = r->source->open();
    if (s.ok()) s = r->source->start();
    if (!s.ok()) {
      for (auto& o : runners_) o->source->close();
      return s;
    }
  }
  started_ = true;
  double trigger_fps = 0;
  for (auto& r : runners_) {
    if (r->source->software_triggered())
      trigger_fps = std::max(trigger_fps, r->source->geometry().fps);
  }
  std::string starting = "trigger";
  try {
    for (auto& r : runners_) {
      Runner* runner = r.get();
      starting = "camera '" + r->source->name() + "'";
      r->thread = std::thread([this, runner] { run_camera(*runner); });
    }
    starting = "trigger";
    if (trigger_fps > 0)
      trigger_thread_ = std::thread([this, trigger_fps] { run_trigger(trigger_fps); });
  } catch (const std::system_error& e) {
    // No thread to be had (ulimit -u or -v, the kernel's pid limit): undo, say which.
    std::vector<Source*> unowned;  // sources whose thread never started close here
    for (auto& r : runners_)
      if (!r->thread.joinable()) unowned.push_back(r->source.get());
    stop();
    for (Source* source : unowned) source->close();
    return make_error(ErrorCode::kResourceExhausted,
                      "cannot create the capture thread of " + starting + " (" + e.what() +
                          "): the process's thread or memory limit (ulimit -u, -v) is too low");
  }
  return {};
}

void CapturePipeline::run_trigger(double fps) {
  set_current_thread_name("cap-trigger");
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / fps));
  auto next = std::chrono::steady_clock::now() + period;
  std::unique_lock<std::mutex> lock(stop_mutex_);
  while (!stop_cv_.wait_until(lock, next, [&] { return stopping_.load(); })) {
    lock.unlock();
    // Back to back, so that all cameras expose as close together as the network allows; a
    // camera that is reconnecting just misses this trigger (its frames' absence is counted).
    for (auto& r : runners_) {
      if (r->source->software_triggered() && r->source->state() == CameraState::kStreaming) {
        (void)r->source->software_trigger();
      }
    }
    next += period;
    lock.lock();
  }
}

bool CapturePipeline::wait_backoff(int ms) {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  return !stop_cv_.wait_for(lock, std::chrono::milliseconds(ms), [&] { return stopping_.load(); });
}

namespace {
// A camera streaming corrupt frames logs one warning per 10 s at most (with the count since).
constexpr std::int64_t kBadFrameLogPeriodNs = 10'000'000'000;
}  // namespace

void CapturePipeline::run_camera(Runner& r) {
  Source& src = *r.source;
  set_current_thread_name("cap-" + src.name());
  int backoff_ms = 100;
  bool lost = false;
  auto set_error = [&](const std::string& msg) {
    std::lock_guard<std::mutex> lock(r.error_mutex);
    r.last_error = msg;
  };
  while (!stopping_.load(std::memory_order_acquire)) {
    if (src.state() != CameraState::kStreaming) {
      // Lost (or never streaming): close and try again with back-off; the rest of the rig runs on.
      src.close();
      Status s = src.open();
      if (s.ok()) s = src.start();
      if (!s.ok()) {
        set_error(s.error().message);
        src.close();
        const int max_backoff_ms = src.reopen_backoff_max_ms();
        if (!wait_backoff(std::min(backoff_ms, max_backoff_ms))) break;
        backoff_ms = std::min(2000, backoff_ms * 2);
        continue;
      }
      if (lost) {
        src.counters().reconnects.fetch_add(1, std::memory_order_relaxed);
        spdlog::info("camera '{}': reconnected", src.name());
      }
      lost = false;
      r.reconnecting.store(false, std::memory_order_release);
      backoff_ms = 100;
    }
    Result<Frame> f = src.next(options_.wait_timeout_ms);
    if (f.ok()) {
      sync_->push(std::move(f).value(), monotonic_ns());
      continue;
    }
    const Error& e = f.error();
    switch (e.code) {
      case ErrorCode::kTimeout:
        sync_->tick(monotonic_ns());
        break;
      case ErrorCode::kUnavailable:
        spdlog::warn("{}; retrying", e.message);
        set_error(e.message);
        lost = true;
        r.reconnecting.store(true, std::memory_order_release);
        sync_->tick(monotonic_ns());
        break;
      case ErrorCode::kNotFound:  // end of a non-looping replay: nothing more will come
        set_error(e.message);
        r.finished.store(true, std::memory_order_release);
        {
          std::unique_lock<std::mutex> lock(stop_mutex_);
          stop_cv_.wait(lock, [&] { return stopping_.load(); });
        }
        break;
      default: {  // one bad frame (counted by the source): keep streaming, say so now and then
        const std::int64_t now = monotonic_ns();
        r.last_bad_frame_ns.store(now, std::memory_order_release);
        if (r.last_bad_frame_log_ns == 0 || now - r.last_bad_frame_log_ns >= kBadFrameLogPeriodNs) {
          std::string_view what = e.message;  // without the source's own "camera 'X': "
          const std::string own = "camera '" + src.name() + "': ";
          if (what.substr(0, own.size()) == own) what.remove_prefix(own.size());
          if (r.bad_frames_unlogged > 0) {
            spdlog::warn("camera '{}': bad frame: {} ({} more since the last warning)", src.name(),
                         what, r.bad_frames_unlogged);
          } else {
            spdlog::warn("camera '{}': bad frame: {}", src.name(), what);
          }
          r.last_bad_frame_log_ns = now;
          r.bad_frames_unlogged = 0;
        } else {
          ++r.bad_frames_unlogged;
        }
        set_error(e.message);
        sync_->tick(now);
        break;
      }
    }
  }
  src.close();
}

void CapturePipeline::stop() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    if (stopping_.exchange(true)) {
      // Already stopping or stopped; still join below if needed.
    }
  }
  stop_cv_.notify_all();
  ring_->close();
  for (auto& r : runners_) r->source->interrupt();
  if (trigger_thread_.joinable()) trigger_thread_.join();
  for (auto& r : runners_) {
    if (r->thread.joinable()) r->thread.join();
  }
  if (!started_) {
    for (auto& r : runners_) r->source->close();
  }
}

bool CapturePipeline::finished() const {
  for (const auto& r : runners_) {
    if (!r->finished.load(std::memory_order_acquire)) return false;
  }
  return !runners_.empty();
}

std::vector<CameraStatus> CapturePipeline::camera_status() const {
  std::vector<CameraStatus> out;
  for (const auto& r : runners_) {
    CameraStatus s;
    s.name = r->source->name();
    s.state = r->source->state();
    if (s.state != CameraState::kStreaming && r->reconnecting.load(std::memory_order_acquire))
      s.state = CameraState::kLost;
    s.counters = snapshot(r->source->counters());
    s.last_bad_frame_ns = r->last_bad_frame_ns.load(std::memory_order_acquire);
    std::lock_guard<std::mutex> lock(r->error_mutex);
    s.last_error = r->last_error;
    out.push_back(s);
  }
  return out;
}

}  // namespace mvpd::capture
