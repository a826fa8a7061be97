#include "mvpd/viewer/scene.hpp"

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>

#include "mvpd/calibration/camera.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::viewer {
namespace {

nlohmann::json rows(const calib::Mat3& m) {
  return nlohmann::json::array(
      {{m[0][0], m[0][1], m[0][2]}, {m[1][0], m[1][1], m[1][2]}, {m[2][0], m[2][1], m[2][2]}});
}

nlohmann::json vec(const std::array<double, 3>& v) {
  return nlohmann::json::array({v[0], v[1], v[2]});
}

}  // namespace

Result<Volume> capture_volume(const config::RigConfig& rig) {
  Volume v;
  if (rig.inference.enabled) {
    MVPD_ASSIGN_OR_RETURN(inference::ModelConfig model,
                          inference::load_official_config(rig.inference.model_config));
    v.center_mm = model.space_center;
    v.size_mm = model.space_size;
    v.source = "model";
    return v;
  }
  std::array<double, 3> lo{}, hi{};
  lo.fill(std::numeric_limits<double>::max());
  hi.fill(std::numeric_limits<double>::lowest());
  for (const auto& c : rig.cameras) {
    const calib::Vec3 p = c.calibration.center();
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  if (rig.cameras.empty()) lo = hi = {0, 0, 0};
  lo[2] = 0;  // the floor
  for (int k = 0; k < 3; ++k) {
    const double size = std::max(1000.0, hi[k] - lo[k]);
    v.center_mm[k] = k == 2 ? lo[2] + size / 2 : (lo[k] + hi[k]) / 2;
    v.size_mm[k] = size;
  }
  v.source = "cameras";
  return v;
}

std::string scene_json(const config::RigConfig& rig, const Volume& volume) {
  nlohmann::json doc;
  doc["rig"] = rig.name;
  doc["units"] = "mm";
  doc["volume"] = {
      {"center", vec(volume.center_mm)}, {"size", vec(volume.size_mm)}, {"source", volume.source}};
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& cc : rig.cameras) {
    const calib::Camera& c = cc.calibration;
    const calib::Vec2 pixel = calib::project_point(c, volume.center_mm);
    cams.push_back(
        {{"name", cc.name},
         {"width", c.width},
         {"height", c.height},
         {"K", rows(c.K)},
         {"dist", nlohmann::json::array({c.dist[0], c.dist[1], c.dist[2], c.dist[3], c.dist[4]})},
         {"R", rows(c.R)},
         {"t", vec(c.t)},
         {"center", vec(c.center())},
         {"check", {{"world", vec(volume.center_mm)}, {"pixel", {pixel[0], pixel[1]}}}}});
  }
  doc["cameras"] = std::move(cams);
  const config::PreviewConfig& p = rig.service.preview;
  doc["preview"] = {{"enabled", p.enabled}, {"rate_hz", p.rate_hz}, {"width", p.width}};
  return doc.dump();
}

}  // namespace mvpd::viewer
