// Describer benchmark (Google Benchmark; figures go to docs/tracking.md, never into tests).
//
//   appearance_bench [--benchmark_filter=...]
//
// One describe() per iteration: 1, 3, 10 and 30 standing people on a 1.5 m grid seen by 5
// cameras of 640 x 480 (the demo rig's size) in a ring 4.5 m out, the 14 bones of the Panoptic
// skeleton. The cost grows with persons x bones x views for the sampling and persons^2 x bones^2
// x views for the occlusion test. Reports `allocs`, heap allocations per describe() counted by
// this binary's operator new (0 once the buffers have grown).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "mvpd/appearance/describer.hpp"
#include "mvpd_test/count_allocations.hpp"
#include "mvpd_test/ring_camera.hpp"

namespace {

using mvpd::appearance::Describer;

void BM_Describe(benchmark::State& state) {
  const int persons = static_cast<int>(state.range(0));
  std::vector<mvpd::calib::Camera> cams;
  std::vector<cv::Mat> views;
  for (int c = 0; c < 5; ++c) {
    cams.push_back(mvpd_test::ring_camera(c, 5, 640, 480));
    cv::Mat img(480, 640, CV_8UC3);
    cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
    views.push_back(img);
  }
  mvpd::appearance::DescriberOptions o;
  o.bones = {{0, 1},   {0, 2}, {0, 3},  {3, 4}, {4, 5}, {0, 9},   {9, 10},
             {10, 11}, {2, 6}, {2, 12}, {6, 7}, {7, 8}, {12, 13}, {13, 14}};
  auto created = Describer::create(o, cams);
  if (!created.ok()) {
    state.SkipWithError(created.error().message.c_str());
    return;
  }
  const Describer d = std::move(created).value();
  const float z[15] = {1500, 1650, 1000, 1450, 1200, 1000, 1000, 550,
                       100,  1450, 1200, 1000, 1000, 550,  100};
  const float dx[15] = {0, 0, 0, -180, -200, -210, -100, -100, -100, 180, 200, 210, 100, 100, 100};
  std::vector<float> joints;
  const int side = static_cast<int>(std::ceil(std::sqrt(persons)));
  for (int p = 0; p < persons; ++p) {
    const float cx = 1500.0f * (p % side - (side - 1) / 2.0f);
    const float cy = 1500.0f * (p / side - (side - 1) / 2.0f);
    for (int j = 0; j < 15; ++j) {
      joints.push_back(cx + dx[j]);
      joints.push_back(cy);
      joints.push_back(z[j]);
    }
  }
  std::vector<float> out;
  d.describe(views, joints.data(), nullptr, static_cast<std::size_t>(persons), out);  // warm
  const long before = mvpd_test::allocation_count();
  for (auto _ : state) {
    d.describe(views, joints.data(), nullptr, static_cast<std::size_t>(persons), out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["allocs"] = static_cast<double>(mvpd_test::allocation_count() - before) /
                             static_cast<double>(state.iterations());
}

BENCHMARK(BM_Describe)
    ->ArgName("persons")
    ->Arg(1)
    ->Arg(3)
    ->Arg(10)
    ->Arg(30)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
