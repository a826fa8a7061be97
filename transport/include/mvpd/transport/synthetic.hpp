// Deterministic synthetic pose frames for `mvpctl pub --synthetic`, client development and
// tests: persons standing on a grid, each swaying along a small circle. The same (persons, seq)
// always gives the same joints, bit for bit, so a receiver can regenerate a frame and compare.
#pragma once

#include <cstdint>
#include <string>

#include "mvpd/transport/types.hpp"

namespace mvpd::transport {

// Frame `seq` with `persons` persons of the 15 Panoptic joints (skeleton kSkeletonPanoptic15),
// person i with id i+1, state kConfirmed and age_s (seq modulo 3000) / 30 (as if at 30 frames a
// second since seq's last multiple of 3000). stamp_ns is copied; publish_ns is left 0. Pure
// function, thread-safe.
PoseFrame make_synthetic_frame(const std::string& rig, std::uint64_t seq, int persons,
                               std::int64_t stamp_ns);

}  // namespace mvpd::transport
