// Benchmark support for `mvpctl bench`: times the Pipeline's stages for one configuration on a
// synthetic rig and synthetic frames. Weights come from the checkpoint when one is given (its
// shapes must fit the config) or are random (shapes from the official layout), so any view and
// instance count can be timed. LibTorch-free header; run_benchmark blocks for the whole run.
#pragma once

#include <string>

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
};

struct BenchResult {
  StageTimes median;
  StageTimes min;
  int persons = 0;  // persons above the config threshold in the last run (sanity only)
};

Result<BenchResult> run_benchmark(ModelConfig config, const BenchCase& bench);

}  // namespace mvpd::inference
