#include "frames_file.hpp"

#include <utility>

namespace mvpd::cli {

nlohmann::json gt_row(const std::array<double, 3>* joints, std::size_t count,
                      std::optional<std::int64_t> id, const std::vector<std::uint8_t>& visible) {
  nlohmann::json xyz = nlohmann::json::array();
  for (std::size_t j = 0; j < count; ++j) xyz.push_back({joints[j][0], joints[j][1], joints[j][2]});
  nlohmann::json row = {{"joints_mm", std::move(xyz)}};
  if (id) row["id"] = *id;
  if (!visible.empty()) row["vis"] = visible;
  return row;
}

nlohmann::json track_row(const tracking::TrackedPerson& track, const char* matched_key,
                         int matched) {
  nlohmann::json joints = nlohmann::json::array();
  for (const auto& j : track.joints_mm) joints.push_back({j.x, j.y, j.z});
  return {{"id", track.id},
          {"state", tracking::to_string(track.state)},
          {"age_s", track.age_s},
          {matched_key, matched},
          {"joints_mm", std::move(joints)},
          {"score", track.score},
          {"valid", 0}};
}

}  // namespace mvpd::cli
