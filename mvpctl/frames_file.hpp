// The rows of the frames file that `mvpctl predict` and `mvpctl track` write and `mvpctl eval`
// reads (evaluation/input.hpp; format in docs/evaluation.md): one writer for both commands.
// Pure; never blocks, never fails.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "mvpd/tracking/tracker.hpp"

namespace mvpd::cli {

// A ground-truth person: {"id" (when known), "joints_mm", "vis" (when not empty)}; `joints` holds
// `count` x, y, z millimetre triples.
nlohmann::json gt_row(const std::array<double, 3>* joints, std::size_t count,
                      std::optional<std::int64_t> id, const std::vector<std::uint8_t>& visible);

// A published track: the smoothed (coasting: predicted) pose under its id, "score" that of its
// last matched detection, valid 0 (kept). `matched_key` names what `matched` is: the network
// query of the detection it matched in this frame ("query", predict) or that detection's row in
// the input frame's "pred" list ("row", track); the caller passes -1 while coasting.
nlohmann::json track_row(const tracking::TrackedPerson& track, const char* matched_key,
                         int matched);

}  // namespace mvpd::cli
