// Tracker benchmarks (Google Benchmark; figures go to docs/tracking.md, never into tests).
//
//   tracking_bench [--benchmark_filter=...]
//
// One update() per iteration in steady state: 1, 10 and 50 people walking circles (so the
// sequence loops without a jump), 15 joints with 15 mm noise, the Panoptic bones checked, Kalman
// and One Euro, Kalman with the output filter, and that with the appearance cue as well (each
// person one colour with noise: demo.yaml's section); plus 10 people with a duplicate each (the
// NMS at work). Reports the time per
// frame set and `allocs`, heap allocations per update() counted by this binary's operator new
// (the goal is 0 in steady state; docs/tracking.md).
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>

#include "mvpd/tracking/tracker.hpp"
#include "mvpd_test/count_allocations.hpp"

namespace {

using namespace mvpd::tracking;

constexpr int kJoints = 15;
constexpr int kFrames = 250;  // 10 s at 25 Hz: one lap of every circle
constexpr double kDt = 0.04;
constexpr double kPi = 3.14159265358979323846;

// A standing Panoptic-15 skeleton around the origin (mm).
const Joint3 kTemplate[kJoints] = {{0, 0, 1500},   {80, 0, 1600},   {0, 0, 900},     {0, 180, 1500},
                                   {0, 180, 1220}, {0, 180, 960},   {0, 100, 900},   {0, 100, 470},
                                   {0, 100, 50},   {0, -180, 1500}, {0, -180, 1220}, {0, -180, 960},
                                   {0, -100, 900}, {0, -100, 470},  {0, -100, 50}};

// frames[f] = the detections of frame set f; person p walks a 600 mm circle on a 2 m grid.
std::vector<std::vector<Detection>> make_scene(int persons, bool duplicates) {
  std::mt19937 rng(static_cast<unsigned>(persons));
  std::normal_distribution<double> noise(0, 15);
  std::vector<std::vector<Detection>> frames(kFrames);
  const int side = static_cast<int>(std::ceil(std::sqrt(persons)));
  for (int f = 0; f < kFrames; ++f) {
    for (int p = 0; p < persons; ++p) {
      const double cx = 2000.0 * (p % side), cy = 2000.0 * (p / side);
      const double a = 2 * kPi * f / kFrames + p;
      for (int copy = 0; copy < (duplicates ? 2 : 1); ++copy) {
        Detection d;
        d.score = copy ? 0.5f : 0.8f;
        // 3 values per bone of the Panoptic skeleton: the person's colour, with noise.
        std::normal_distribution<double> shade(0, 0.03);
        for (int b = 0; b < 14; ++b)
          for (int k = 0; k < 3; ++k)
            d.appearance.push_back(
                static_cast<float>(0.5 + 0.4 * std::sin(p * 2.1 + k) + shade(rng)));
        d.joint_confidence.assign(kJoints, 0.9f);
        for (const Joint3& j : kTemplate)
          d.joints_mm.push_back({static_cast<float>(cx + 600 * std::cos(a) + j.x + noise(rng)),
                                 static_cast<float>(cy + 600 * std::sin(a) + j.y + noise(rng)),
                                 static_cast<float>(j.z + noise(rng))});
        frames[f].push_back(std::move(d));
      }
    }
  }
  return frames;
}

void BM_TrackerUpdate(benchmark::State& state) {
  const int persons = static_cast<int>(state.range(0));
  // 0: Kalman; 1: One Euro; 2: Kalman with the output filter; 3: that and the appearance cue
  // (demo.yaml's section).
  const bool one_euro = state.range(1) == 1;
  const bool output_filter = state.range(1) >= 2;
  const bool appearance = state.range(1) == 3;
  const bool duplicates = state.range(2) == 1;
  const auto frames = make_scene(persons, duplicates);
  TrackerOptions o;
  o.filter = one_euro ? FilterType::kOneEuro : FilterType::kKalman;
  o.bones = panoptic15_bones();
  if (output_filter) o.kalman.output_process_noise_mm_s2 = 16000;
  o.appearance.enabled = appearance;
  auto created = Tracker::create(o);
  if (!created.ok()) {
    state.SkipWithError(created.error().message.c_str());
    return;
  }
  Tracker t = std::move(created).value();
  std::int64_t stamp = 1'000'000'000;
  const std::int64_t step = static_cast<std::int64_t>(kDt * 1e9);
  std::size_t f = 0;
  for (int i = 0; i < kFrames; ++i, stamp += step) t.update(frames[f++ % kFrames], stamp);  // warm
  std::size_t published = 0;
  const long before = mvpd_test::allocation_count();
  for (auto _ : state) {
    const auto& out = t.update(frames[f++ % kFrames], stamp);
    stamp += step;
    published += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  const double iterations = static_cast<double>(state.iterations());
  state.counters["allocs"] =
      static_cast<double>(mvpd_test::allocation_count() - before) / iterations;
  state.counters["tracks"] = static_cast<double>(published) / iterations;
  state.SetLabel(std::string(one_euro        ? "one_euro"
                             : appearance    ? "kalman+output+appearance"
                             : output_filter ? "kalman+output"
                                             : "kalman") +
                 (duplicates ? ", duplicates" : ""));
}

BENCHMARK(BM_TrackerUpdate)
    ->ArgNames({"persons", "filter", "dup"})
    ->Args({1, 0, 0})
    ->Args({10, 0, 0})
    ->Args({50, 0, 0})
    ->Args({1, 1, 0})
    ->Args({10, 1, 0})
    ->Args({50, 1, 0})
    ->Args({1, 2, 0})
    ->Args({10, 2, 0})
    ->Args({50, 2, 0})
    ->Args({1, 3, 0})
    ->Args({10, 3, 0})
    ->Args({50, 3, 0})
    ->Args({10, 0, 1})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
