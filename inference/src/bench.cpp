#include "mvpd/inference/bench.hpp"

#include <ATen/ATen.h>
#include <caffe2/serialize/inline_container.h>
#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/csrc/jit/serialization/pickle.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <utility>

#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/core/cpu_arena.hpp"
#include "mvpd/inference/core/torch_error.hpp"

namespace mvpd::inference {
namespace {

// A ring of cameras around the capture volume, looking at its centre (Panoptic-like HD).
std::vector<ViewCamera> synthetic_rig(const ModelConfig& c, int views, int width, int height) {
  std::vector<ViewCamera> cams;
  const double cx0 = c.space_center[0], cy0 = c.space_center[1];
  for (int v = 0; v < views; ++v) {
    const double a = 2 * M_PI * v / views;
    const double eye[3] = {cx0 + 3500 * std::cos(a), cy0 + 3500 * std::sin(a), 1500};
    const double target[3] = {cx0, cy0, 900};
    double z[3], x[3], y[3];
    double n = 0;
    for (int k = 0; k < 3; ++k) z[k] = target[k] - eye[k], n += z[k] * z[k];
    for (double& e : z) e /= std::sqrt(n);
    const double up[3] = {0, 0, 1};
    x[0] = z[1] * up[2] - z[2] * up[1];
    x[1] = z[2] * up[0] - z[0] * up[2];
    x[2] = z[0] * up[1] - z[1] * up[0];
    n = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    for (double& e : x) e /= n;
    // Image y points down: y = z x x.
    y[0] = z[1] * x[2] - z[2] * x[1];
    y[1] = z[2] * x[0] - z[0] * x[2];
    y[2] = z[0] * x[1] - z[1] * x[0];
    ViewCamera cam;
    for (int k = 0; k < 3; ++k) cam.R[0][k] = x[k], cam.R[1][k] = y[k], cam.R[2][k] = z[k];
    cam.T = {eye[0], eye[1], eye[2]};
    cam.fx = cam.fy = 1500.0 * width / 1920.0;
    cam.cx = width / 2.0;
    cam.cy = height / 2.0;
    cam.width = width;
    cam.height = height;
    cams.push_back(cam);
  }
  return cams;
}

// Random weights with the official shapes, written as a torch.save-compatible file so the
// Pipeline loads them through the normal checkpoint path.
Result<std::string> random_checkpoint(const ModelConfig& c) {
  at::manual_seed(1);
  c10::impl::GenericDict dict(c10::StringType::get(), c10::TensorType::get());
  for (const auto& spec : official_state_dict_layout(c)) {
    std::vector<int64_t> shape(spec.shape.begin(), spec.shape.end());
    at::Tensor t;
    if (spec.integer) {
      t = at::zeros(shape, at::kLong);
    } else if (spec.name.find("running_var") != std::string::npos) {
      t = at::ones(shape) + 0.1 * at::rand(shape);
    } else {
      t = 0.02 * at::randn(shape);
    }
    dict.insert(spec.name, t);
  }
  const auto path = std::filesystem::temp_directory_path() /
                    ("mvpd_bench_" + std::to_string(::getpid()) + ".pth");
  return torch_guard("writing random weights", [&]() -> Result<std::string> {
    // torch::pickle_save writes a plain dict (no OrderedDict), which our reader accepts.
    std::vector<char> bytes = torch::jit::pickle_save(c10::IValue(dict));
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return make_error(ErrorCode::kIo, "cannot write " + path.string());
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
    return path.string();
  });
}

StageTimes pick(std::vector<StageTimes> runs, bool median) {
  StageTimes out;
  auto stat = [&](double StageTimes::*field) {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r.*field);
    std::sort(v.begin(), v.end());
    out.*field = median ? v[v.size() / 2] : v.front();
  };
  stat(&StageTimes::preprocess_ms);
  stat(&StageTimes::backbone_ms);
  stat(&StageTimes::decoder_ms);
  stat(&StageTimes::postprocess_ms);
  stat(&StageTimes::total_ms);
  return out;
}

// Self time per (stage, operator) from the legacy profiler's push/pop events: each thread's
// events nest, so a stack gives every range its children's time to subtract. The stage of an
// operator is the innermost enclosing "mvpd::<stage>" scope (pipeline.cpp names them).
std::vector<OpProfile> summarize_profile(
    const torch::autograd::profiler::thread_event_lists& threads, int runs) {
  namespace prof = torch::autograd::profiler;
  std::map<std::pair<std::string, std::string>, OpProfile> table;
  for (const auto& events : threads) {
    struct Open {
      const prof::LegacyEvent* push;
      double child_us;
      std::string stage;
    };
    std::vector<Open> stack;
    for (const auto& e : events) {
      if (e.kind() == prof::EventKind::PushRange) {
        std::string name = e.name();
        std::string stage = stack.empty() ? "other" : stack.back().stage;
        if (name.rfind("mvpd::", 0) == 0) stage = name.substr(6);
        stack.push_back({&e, 0.0, stage});
      } else if (e.kind() == prof::EventKind::PopRange && !stack.empty()) {
        Open open = stack.back();
        stack.pop_back();
        const double total = open.push->cpuElapsedUs(e);
        if (!stack.empty()) stack.back().child_us += total;
        std::string name = open.push->name();
        // A scope's own time is the stage's work outside LibTorch operators (mvpd's fused
        // kernels, host loops).
        if (name.rfind("mvpd::", 0) == 0) name = "(outside operators)";
        auto& row = table[{open.stage, name}];
        row.stage = open.stage;
        row.op = name;
        row.calls += 1;
        row.self_ms += (total - open.child_us) / 1000.0;
      }
    }
  }
  std::vector<OpProfile> out;
  for (auto& [key, row] : table) {
    row.calls /= runs;
    row.self_ms /= runs;
    out.push_back(row);
  }
  std::sort(out.begin(), out.end(),
            [](const OpProfile& a, const OpProfile& b) { return a.self_ms > b.self_ms; });
  return out;
}

}  // namespace

Result<BenchResult> run_benchmark(ModelConfig config, const BenchCase& bench) {
  config.num_views = bench.views;
  config.num_instance = bench.instances;
  MVPD_TRY(config.validate());
  std::string checkpoint = bench.checkpoint;
  bool temporary = false;
  if (checkpoint.empty()) {
    MVPD_ASSIGN_OR_RETURN(checkpoint, random_checkpoint(config));
    temporary = true;
  }
  auto pipeline = Pipeline::create(
      config, checkpoint, synthetic_rig(config, bench.views, bench.raw_width, bench.raw_height),
      bench.options);
  if (temporary) std::filesystem::remove(checkpoint);
  if (!pipeline.ok()) return pipeline.error();
  std::vector<cv::Mat> frames;
  cv::RNG rng(7);
  for (int v = 0; v < bench.views; ++v) {
    cv::Mat f(bench.raw_height, bench.raw_width, CV_8UC3);
    rng.fill(f, cv::RNG::UNIFORM, 0, 256);
    frames.push_back(f);
  }
  std::vector<StageTimes> runs;
  BenchResult result;
  namespace prof = torch::autograd::profiler;
  bool profiling = false;
  CpuArenaStats arena_before;
  for (int i = 0; i <= bench.iterations; ++i) {
    if (i == 1) arena_before = cpu_arena_stats();
    if (i == 1 && bench.profile) {
      prof::enableProfilerLegacy(
          torch::profiler::impl::ProfilerConfig(torch::profiler::impl::ProfilerState::CPU));
      profiling = true;
    }
    auto r = pipeline.value()->run(frames, config.default_threshold());
    if (!r.ok()) {
      if (profiling) (void)prof::disableProfilerLegacy();
      return r.error();
    }
    if (i > 0) runs.push_back(r->timing);  // run 0 warms caches and the allocator
    result.persons = static_cast<int>(r->persons.size());
  }
  if (profiling)
    result.profile = summarize_profile(prof::disableProfilerLegacy(), bench.iterations);
  result.median = pick(runs, true);
  result.min = pick(runs, false);
  return result;
}

}  // namespace mvpd::inference
