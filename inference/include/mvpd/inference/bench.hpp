// Benchmark support for `mvpctl bench`: times the Pipeline's stages for one configuration on a
// synthetic rig and synthetic frames. Weights come from the checkpoint when one is given (its
// shapes must fit the config) or are random (shapes from the official layout), so any view and
// instance count can be timed. LibTorch-free header; run_benchmark blocks for the whole run.
#pragma once

#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/inference/model/model_config.hpp"
#include "mvpd/inference/pipeline.hpp"

namespace mvpd::inference {

struct BenchCase {
  int views = 5;
  int instances = 10;
  int iterations = 3;  // timed runs (after one warm-up run)
  int raw_width = 1920, raw_height = 1080;
  PipelineOptions options;
  std::string checkpoint;  // empty: random weights
  // Records LibTorch's operator events (the legacy CPU profiler, calling thread only) during the
  // timed runs and returns each operator's self time per stage in BenchResult::profile.
  bool profile = false;
};

// One operator's share of a stage: self time (its own time minus the operators it called), per
// timed run. `stage` is the pipeline's scope ("preprocess", "backbone", "decoder",
// "postprocess") or "other".
struct OpProfile {
  std::string stage;
  std::string op;
  double calls = 0;    // per timed run
  double self_ms = 0;  // per timed run
};

struct BenchResult {
  StageTimes median;
  StageTimes min;
  int persons = 0;  // persons above the config threshold in the last run (sanity only)
  std::vector<OpProfile> profile;  // with BenchCase::profile: every (stage, op), largest first
  // CPU arena (cpu_arena.hpp) over the timed runs, per run: large blocks that mapped new memory
  // (0 in steady state) and those served from the cache.
  double arena_misses_per_run = 0;
  double arena_hits_per_run = 0;
};

Result<BenchResult> run_benchmark(ModelConfig config, const BenchCase& bench);

}  // namespace mvpd::inference
