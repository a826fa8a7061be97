// The files a rig names besides its calibration (calib::kCalibrationInput), and the bounds the
// loader checks them against before the module that reads them opens them: the same bounds as
// those readers' (inference's kModelConfigInput and kCheckpointInput; config does not depend on
// inference). Module-private.
#pragma once

#include <cstdint>

#include "mvpd/base/input_file.hpp"

namespace mvpd::config {

// A model config (the official MvP config YAML: ~5 KiB).
inline constexpr InputLimits kModelConfigInput{"model config", std::uint64_t{16} << 20};
// A torch.save checkpoint (the official MvP ResNet-50 one: ~700 MiB).
inline constexpr InputLimits kCheckpointInput{"checkpoint", std::uint64_t{16} << 30};
// A Cyclone DDS XML file (checked only; Cyclone reads it: ~2 KiB).
inline constexpr InputLimits kDdsConfigInput{"Cyclone DDS XML file", std::uint64_t{16} << 20};

}  // namespace mvpd::config
