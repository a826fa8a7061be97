// What the viewer's page draws besides the live stream: the rig's cameras (name, image size, K,
// distortion, R, t, centre: the calibration the daemon projects with) and the capture volume.
// Served once as JSON (GET /scene.json) by `mvpctl view`.
//
// Pure functions; thread-safe. scene_from_rig() blocks on reading the model config file when the
// rig has an inference section.
#pragma once

#include <array>
#include <string>

#include "mvpd/base/result.hpp"
#include "mvpd/config/rig.hpp"

namespace mvpd::viewer {

struct Volume {
  std::array<double, 3> center_mm{0, 0, 0};
  std::array<double, 3> size_mm{0, 0, 0};
  // "model": the model's MULTI_PERSON.SPACE_CENTER / SPACE_SIZE (where the network looks for
  // people); "cameras": the bounding box of the camera centres (no model in the rig).
  std::string source;
};

// The volume of the rig: its model's space when the rig has an inference section whose model
// config reads, else the cameras' bounding box (floor at z = 0, at least 1 m in each axis).
// Errors: kInvalidInput / kNotFound for a model config that does not read (the message names it).
Result<Volume> capture_volume(const config::RigConfig& rig);

// The scene document, a JSON object (docs/viewer.md):
//   {"rig", "units": "mm", "volume": {center, size, source},
//    "cameras": [{"name", "width", "height", "K" (3x3 rows), "dist" (k1 k2 p1 p2 k3),
//                 "R" (3x3 rows), "t", "center", "check": {"world", "pixel"}}],
//    "preview": {"enabled", "rate_hz", "width"}}
// Lengths in mm, as the calibration. "check" is the volume centre and its pixel under MvP's
// projection (calib::project_point), so the page can verify its own projection code against the
// C++ one (the browser test reads the worst difference from <body data-projection-error>).
std::string scene_json(const config::RigConfig& rig, const Volume& volume);

}  // namespace mvpd::viewer
