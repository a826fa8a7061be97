// What a rig asks of inference (its `inference:` section): which model to run, on which device,
// at which precision, the score threshold of the persons it reports, and the optional steps after
// the network (heatmap refinement, duplicate suppression). Inference owns the type;
// config/ parses the rig YAML into it (docs/configuration.md), and the frame stage turns it into a
// Pipeline (stage/setup.hpp). Header-only (standard library and base's InputLimits), so that the
// bottom layer (config) can include it without linking inference. Plain data; thread safety as for
// any value type.
#pragma once

#include <cstdint>
#include <string>

#include "mvpd/base/input_file.hpp"

namespace mvpd::inference {

// The bounds of the two files a rig names for inference, which the model readers
// (mvpd/inference/model/) and config's loader (before the daemon starts) both check.
// A model config (the official MvP config YAML: ~5 KiB).
inline constexpr InputLimits kModelConfigInput{"model config", std::uint64_t{16} << 20};
// A torch.save checkpoint (the official MvP ResNet-50 one: ~700 MiB).
inline constexpr InputLimits kCheckpointInput{"checkpoint", std::uint64_t{16} << 30};

// Moving the decoder's joints onto the point where the heatmaps of several views agree: a
// classical 2-D -> 3-D step after MvP (off by default; the authors' poses are the network's).
// Each joint is projected into every present view, the peak of its heatmap sought within
// `search_px`, and the peaks that reach `min_peak` triangulated by consensus. The joint moves
// there when at least `min_views` views agree within `inlier_px` and the point lies within
// `max_shift_mm` of the decoder's; a joint that did not move gets a second try with the wider
// `retry_search_px` and `retry_max_shift_mm` (0: none), for the joints the decoder put farther
// off. Otherwise it stays.
struct HeatmapRefinement {
  bool enabled = false;
  int search_px = 2;                // heatmap pixels each way around the projected joint
  double inlier_px = 1.5;           // heatmap pixels
  int min_views = 3;                // agreeing views needed to move a joint
  float min_peak = 0.2f;            // heatmap height below which a view does not see the joint
  double max_shift_mm = 250;        // farther than this from the decoder's joint: kept as it was
  int retry_search_px = 3;          // the second try's window; 0: no second try
  double retry_max_shift_mm = 450;  // and its farthest move
};

// Dropping the persons a higher-scored person already covers: the network (queries trained one
// to one, scored alike) reports many people two or three times. A person is a duplicate when at
// least `joint_fraction` of its joints lie within `joint_mm` of the same joints of a person with
// a higher score. After the heatmap refinement, a person's duplicates share its refined joints.
struct DuplicateSuppression {
  bool enabled = false;
  double joint_mm = 50;
  double joint_fraction = 0.5;
};

struct RunOptions {
  bool enabled = false;            // false when the section is absent
  std::string model_config;        // official MvP config YAML (absolute path)
  std::string checkpoint;          // official state-dict file (absolute path)
  std::string device = "cpu";      // cpu | cuda | cuda:N
  std::string precision = "fp32";  // fp32 | fp16 (CUDA only) | bf16 (backbone; AVX512_BF16 or CUDA)
  double score_threshold = 0.1;
  int threads = 0;  // CPU intra-op threads; 0 = number of cores
  HeatmapRefinement refine;
  DuplicateSuppression duplicates;
  // Views the model was built for: filled in by LoadOptions::model_views when the caller gives
  // one (config does not read the model file); 0 = not read.
  int model_views = 0;
};

}  // namespace mvpd::inference
