// The files the trainer reads and the most bytes it accepts of each (base's input hygiene,
// mvpd/base/input_file.hpp). Module-private.
#pragma once

#include <cstdint>

#include "mvpd/base/input_file.hpp"

namespace mvpd::training {

// A training YAML (~2 KiB).
inline constexpr InputLimits kTrainingConfigInput{"training config", std::uint64_t{16} << 20};
// A Panoptic hdPose3d JSON of one frame (~10 KiB).
inline constexpr InputLimits kDatasetAnnotationInput{"dataset annotation", std::uint64_t{1} << 30};
// The trainer's state and metrics files (~1 MiB).
inline constexpr InputLimits kTextStateInput{"state file", std::uint64_t{64} << 20};

}  // namespace mvpd::training
