// Capture benchmarks (Google Benchmark; figures go to docs/performance.md, never into tests).
//
//   capture_bench --benchmark_filter=...   see docs/performance.md for the recorded runs
//
// Hot-path pieces at 1920x1080 (per frame): YUYV->BGR and MJPEG decode (V4L2), Bayer debayer
// (GigE), synthetic rendering; and the whole capture path for 1-8 cameras: a source thread per
// camera delivering 1080p frames as fast as it can (a memcpy into the pooled buffer, like a DMA'd
// driver buffer), synchronizer, latest ring, a consumer; reported as sets/s, frames/s and the
// capture-to-consumer latency (frame stamped -> set popped) p50/p99.
#include <benchmark/benchmark.h>

#include <time.h>
#include <algorithm>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "mvpd/capture/jpeg.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/capture/synthetic.hpp"

namespace {

using namespace mvpd::capture;

constexpr int kW = 1920, kH = 1080;

cv::Mat test_image() {
  cv::Mat img(kH, kW, CV_8UC3);
  cv::randu(img, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(15, 15), 5);  // camera-like, compressible content
  return img;
}

void BM_YuyvToBgr(benchmark::State& state) {
  cv::Mat yuyv(kH, kW, CV_8UC2);
  cv::randu(yuyv, 0, 255);
  cv::Mat out(kH, kW, CV_8UC3);
  for (auto _ : state) {
    cv::cvtColor(yuyv, out, cv::COLOR_YUV2BGR_YUYV);
    benchmark::DoNotOptimize(out.data);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_YuyvToBgr)->Unit(benchmark::kMillisecond);

void BM_MjpegDecode(benchmark::State& state) {
  cv::Mat img = test_image();
  std::vector<std::uint8_t> jpeg;
  (void)encode_jpeg(img.data, kW, kH, kW * 3, PixelFormat::kBgr8, 90, jpeg);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(kW) * kH * 3);
  for (auto _ : state) {
    auto s = decode_jpeg(jpeg.data(), jpeg.size(), kW, kH, PixelFormat::kBgr8, out.data(), kW * 3);
    benchmark::DoNotOptimize(s.ok());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["jpeg_kB"] = static_cast<double>(jpeg.size()) / 1e3;
}
BENCHMARK(BM_MjpegDecode)->Unit(benchmark::kMillisecond);

void BM_BayerToBgr(benchmark::State& state) {
  cv::Mat raw(kH, kW, CV_8UC1);
  cv::randu(raw, 0, 255);
  cv::Mat out(kH, kW, CV_8UC3);
  for (auto _ : state) {
    cv::cvtColor(raw, out, cv::COLOR_BayerBG2BGR);
    benchmark::DoNotOptimize(out.data);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BayerToBgr)->Unit(benchmark::kMillisecond);

CameraOptions bench_camera() {
  CameraOptions c;
  c.name = "cam0";
  c.source.device = mvpd::capture::SyntheticOptions{};
  c.source.width = kW;
  c.source.height = kH;
  auto& k = c.calibration;
  k.width = kW;
  k.height = kH;
  k.K = {{{1600, 0, kW / 2.0}, {0, 1600, kH / 2.0}, {0, 0, 1}}};
  k.R = {{{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}};  // looking along +y, z up
  k.t = {0, 1000, 4500};
  return c;
}

void BM_SyntheticRender(benchmark::State& state) {
  auto scene = std::make_shared<SyntheticScene>(3, 7, 30);
  SyntheticSource src("cam0", 0, bench_camera(), scene);
  if (!src.open().ok()) {
    state.SkipWithError("open failed");
    return;
  }
  std::vector<std::uint8_t> out(static_cast<std::size_t>(kW) * kH * 3);
  std::int64_t i = 0;
  for (auto _ : state) src.render(i++, out.data());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SyntheticRender)->Unit(benchmark::kMillisecond);

// A camera that delivers a prepared 1080p frame as fast as the pipeline takes it.
class CopySource final : public Source {
 public:
  CopySource(int index, const cv::Mat& image)
      : Source("copy" + std::to_string(index), index), image_(image) {}
  ~CopySource() override { close(); }

 protected:
  mvpd::Status do_open() override {
    geometry_ = {kW, kH, PixelFormat::kBgr8, 0};
    pool_ = BufferPool::create(pool_size_, static_cast<std::size_t>(kW) * kH * 3);
    return {};
  }
  mvpd::Status do_start() override { return {}; }
  mvpd::Result<Frame> do_next(int) override {
    Frame f;
    f.buffer = pool_->acquire();
    if (!f.buffer) {
      counters_.drops.fetch_add(1);
      std::this_thread::yield();
      return mvpd::make_error(mvpd::ErrorCode::kIo, "no buffer");
    }
    std::memcpy(f.buffer.data(), image_.data, static_cast<std::size_t>(kW) * kH * 3);
    f.width = kW;
    f.height = kH;
    f.stride = kW * 3;
    f.format = PixelFormat::kBgr8;
    f.seq = seq_;
    // A virtual common clock (frame k of every camera exposed at k * 33.3 ms) so that the
    // synchronizer matches frame k of all cameras; host time is when the copy finished.
    f.device_ts_ns = static_cast<std::int64_t>(seq_) * 33'333'333;
    f.host_ts_ns = mvpd::monotonic_ns();
    ++seq_;
    return f;
  }
  void do_stop() override {}
  void do_close() override { pool_.reset(); }

 private:
  const cv::Mat& image_;
  std::shared_ptr<BufferPool> pool_;
  std::uint64_t seq_ = 0;
};

void BM_CapturePath(benchmark::State& state) {
  const int cams = static_cast<int>(state.range(0));
  static const cv::Mat image = test_image();
  std::vector<std::unique_ptr<Source>> sources;
  for (int i = 0; i < cams; ++i) sources.push_back(std::make_unique<CopySource>(i, image));
  SynchronizerOptions so;
  so.use_device_timestamps = true;
  so.tolerance_ns = 1'000'000;
  so.max_wait_ns = 1'000'000'000;
  // Lossless: cameras that run ahead wait, so the figure is the throughput of the hot path.
  CapturePipeline p(std::move(sources), so, 4, RingPolicy::kBlockProducer);
  if (!p.start().ok()) {
    state.SkipWithError("start failed");
    return;
  }
  FrameSet set;
  std::vector<double> latency_ms;  // capture (copy done) -> set in the ring
  std::uint64_t sets = 0;
  timespec c0{}, c1{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
  const auto t0 = mvpd::monotonic_ns();
  for (auto _ : state) {
    if (!p.pop(set, 2000)) continue;
    std::int64_t newest = 0;
    for (const auto& f : set.frames) newest = std::max(newest, f.host_ts_ns);
    latency_ms.push_back(static_cast<double>(set.emitted_ns - newest) / 1e6);
    ++sets;
  }
  const double seconds = static_cast<double>(mvpd::monotonic_ns() - t0) / 1e9;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
  p.stop();
  const double cpu_s = static_cast<double>(c1.tv_sec - c0.tv_sec) + (c1.tv_nsec - c0.tv_nsec) / 1e9;
  std::uint64_t frames = 0;
  for (const auto& c : p.camera_status()) frames += c.counters.frames;
  std::sort(latency_ms.begin(), latency_ms.end());
  auto pct = [&](double q) {
    return latency_ms.empty() ? 0.0
                              : latency_ms[static_cast<std::size_t>(q * (latency_ms.size() - 1))];
  };
  state.counters["sets_per_s"] = static_cast<double>(sets) / seconds;
  state.counters["frames_per_s"] = static_cast<double>(frames) / seconds;
  state.counters["cpu_us_per_frame"] = frames > 0 ? cpu_s * 1e6 / static_cast<double>(frames) : 0;
  state.counters["to_ring_p50_ms"] = pct(0.5);
  state.counters["to_ring_p99_ms"] = pct(0.99);
}
BENCHMARK(BM_CapturePath)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Arg(8)
    ->Iterations(200)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Synthetic cameras at 1080p, 30 fps: does the machine keep up, and how old is the newest set?
void BM_Synthetic1080p30(benchmark::State& state) {
  const int cams = static_cast<int>(state.range(0));
  RigOptions rig;
  for (int i = 0; i < cams; ++i) {
    auto c = bench_camera();
    c.name = "cam" + std::to_string(i);
    c.source.fps = 30;
    rig.cameras.push_back(c);
  }
  rig.sync.ring_policy = RingPolicy::kKeepNewest;
  auto p = CapturePipeline::create(rig);
  if (!p.ok() || !(*p)->start().ok()) {
    state.SkipWithError("start failed");
    return;
  }
  FrameSet set;
  std::vector<double> latency_ms, to_ring_ms;
  std::uint64_t sets = 0;
  const auto t0 = mvpd::monotonic_ns();
  for (auto _ : state) {
    if (!(*p)->pop(set, 2000)) continue;
    // Age of the newest set when the consumer gets it (frames are stamped when due, so this
    // includes rendering), and due -> in the ring.
    latency_ms.push_back(static_cast<double>(mvpd::monotonic_ns() - set.timestamp_ns) / 1e6);
    to_ring_ms.push_back(static_cast<double>(set.emitted_ns - set.timestamp_ns) / 1e6);
    ++sets;
  }
  std::sort(to_ring_ms.begin(), to_ring_ms.end());
  state.counters["to_ring_p50_ms"] = to_ring_ms.empty() ? 0 : to_ring_ms[to_ring_ms.size() / 2];
  state.counters["to_ring_p99_ms"] =
      to_ring_ms.empty() ? 0 : to_ring_ms[static_cast<std::size_t>(0.99 * (to_ring_ms.size() - 1))];
  const double seconds = static_cast<double>(mvpd::monotonic_ns() - t0) / 1e9;
  (*p)->stop();
  std::sort(latency_ms.begin(), latency_ms.end());
  state.counters["sets_per_s"] = static_cast<double>(sets) / seconds;
  state.counters["latency_p50_ms"] = latency_ms.empty() ? 0 : latency_ms[latency_ms.size() / 2];
  state.counters["latency_p99_ms"] =
      latency_ms.empty() ? 0 : latency_ms[static_cast<std::size_t>(0.99 * (latency_ms.size() - 1))];
  std::uint64_t drops = 0;
  for (const auto& c : (*p)->camera_status()) drops += c.counters.drops;
  state.counters["camera_drops"] = static_cast<double>(drops);
}
BENCHMARK(BM_Synthetic1080p30)
    ->Arg(1)
    ->Arg(4)
    ->Arg(8)
    ->Iterations(60)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
