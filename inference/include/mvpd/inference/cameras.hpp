// Adapter from mvpd's calibration model to the per-view camera MvP's network consumes.
// LibTorch-free, pure, thread-safe.
#pragma once

#include "mvpd/calibration/camera.hpp"
#include "mvpd/inference/model/view_geometry.hpp"

namespace mvpd::inference {

// R as is, T = camera centre (-R^T t, mm), fx fy cx cy from K, k = (k1, k2, k3),
// p = (p1, p2), raw size. For a Panoptic import this equals what MvP's panoptic.py builds.
ViewCamera to_view_camera(const calib::Camera& camera);

}  // namespace mvpd::inference
