// The JSON input of `mvpctl eval`: a list of frames, each with its ground-truth persons and its
// predicted rows. The fixtures' frames.json (Panoptic- and Shelf-style) is accepted as is; the
// full format is in docs/evaluation.md.
//
//   [ {"frame": 0,
//      "gt":   [ {"joints_mm": [[x, y, z], ...], "vis": [1, 0, ...]}            (Panoptic)
//              | {"actor": 0, "joints_mm": [[x, y, z], ...] or null}            (Shelf/Campus)
//              | null, ... ],
//      "pred": [ {"joints_mm": [[x, y, z], ...], "score": 0.93, "valid": 0}, ... ]}, ... ]
//
// or an object {"format": "panoptic" | "shelf" | "campus", "num_actors": 4, "frames": [...]}.
// "joints_m" (metres) may stand in for "joints_mm"; "visibility" for "vis". GT persons and
// predicted rows may carry "id" (integer 0..2^32-1), which only the tracking metrics read.
//
// Parsing is a pure function (any thread); load_eval_input() reads one file. Every error is one
// sentence naming the file and the place ("preds.json: frames[3].pred[2].joints_mm: expected 15
// joints like the rest of the file, got 14").
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "mvpd/base/input_file.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/evaluation/frames.hpp"

namespace mvpd::evaluation {

// An evaluation input (the frames JSON of a long Panoptic sequence: ~300 MiB).
inline constexpr InputLimits kEvaluationInput{"evaluation input", std::uint64_t{2} << 30};

struct InputOptions {
  // The protocol; nullopt: the file's "format" key, else detected (Shelf-style when GT entries
  // carry "actor", "joints_m" or null, Panoptic-style when they carry "vis", else by the joint
  // count: 14 Shelf, anything else Panoptic).
  std::optional<Style> style;
  // For rows without "valid": valid = score > T ? 0 : -1, as validate_3d does with
  // inference_conf_thr (compared in float32, as torch compares a float32 tensor with a Python
  // float: a score of 0.3 is not above a threshold of 0.3).
  std::optional<double> score_threshold;
  // Apply score_threshold to every row, replacing any "valid" in the file (a threshold sweep).
  bool threshold_all_rows = false;
  // The official code holds predictions in float32 arrays; round joints and scores the same way
  // so that equal inputs give equal metrics. (Values on the fixtures' 1/16 mm grid are exact.)
  bool round_predictions_to_float32 = true;
};

struct EvalInput {
  Style style = Style::kPanoptic;
  std::string style_reason;  // "--format", "the file's \"format\"", or what auto-detection saw
  std::size_t num_joints = 0;
  std::size_t num_actors = 0;  // Shelf/Campus: the file's "num_actors", else 0 (= from data)
  std::vector<Frame> frames;
};

// "panoptic", "shelf", "campus" (case-sensitive); anything else is an error.
Result<Style> parse_style(std::string_view name);

// `file` only labels messages.
Result<EvalInput> parse_eval_input(std::string_view text, const std::string& file,
                                   const InputOptions& options = {});

// Reads and parses `path`; a missing or unreadable file is an error naming it.
Result<EvalInput> load_eval_input(const std::string& path, const InputOptions& options = {});

// Re-derives every row's flag from its score: valid = score > threshold ? 0 : -1, compared in
// float32 like validate_3d (for a confidence-threshold sweep over one parsed input).
void apply_score_threshold(std::vector<Frame>& frames, double threshold);

}  // namespace mvpd::evaluation
