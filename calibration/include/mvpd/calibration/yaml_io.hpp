// The calibration part of mvpd rig YAML: reading one camera's inline calibration (with exact
// file:line:column diagnostics) and writing cameras back. Shared by calibration importers and
// config/ so the schema lives in one place.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/calibration/camera.hpp"

namespace mvpd::calib {

// Keys allowed in an inline calibration mapping.
const std::vector<std::string>& inline_calibration_keys();

// Parses {width, height, K, dist, R, t} from `node`. Problems go to `diagnostics` (with `file`
// and the node's mark); returns false if there were any. `unit_to_mm` scales t.
bool parse_inline_calibration(const YAML::Node& node, const std::string& file, double unit_to_mm,
                              Camera& camera, Diagnostics& diagnostics);

// Emits {width, height, K, dist, R, t} (t in mm) with round-trip precision.
void emit_inline_calibration(YAML::Emitter& out, const Camera& camera);

// Writes a complete, loadable rig YAML holding `cameras` (each with a synthetic placeholder
// source at the calibrated image size, to be replaced by the real one).
std::string write_rig_yaml(const std::string& rig_name, const std::vector<Camera>& cameras,
                           const std::string& provenance);

}  // namespace mvpd::calib
