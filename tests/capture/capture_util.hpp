// Helpers for capture tests: small synthetic rigs (in memory and as YAML), frames by hand.
#pragma once

#include <cmath>
#include <sstream>
#include <string>

#include "mvpd/capture/frame.hpp"
#include "mvpd/capture/options/options.hpp"
#include "mvpd_test/ring_camera.hpp"

namespace capture_test {

namespace cap = mvpd::capture;

// Camera i of n on a 4.5 m circle looking at (0, 0, 1 m), world z up; image w x h.
using mvpd_test::ring_camera;

inline cap::RigOptions synthetic_rig(int n, int w, int h, double fps = 30, int persons = 3,
                                     std::uint64_t seed = 7) {
  cap::RigOptions rig;
  for (int i = 0; i < n; ++i) {
    cap::CameraOptions c;
    c.name = "cam" + std::to_string(i);
    c.source.device = mvpd::capture::SyntheticOptions{persons, seed};
    c.source.width = w;
    c.source.height = h;
    c.source.fps = fps;
    c.calibration = ring_camera(i, n, w, h);
    rig.cameras.push_back(c);
  }
  return rig;
}

inline std::string yaml_matrix(const mvpd::calib::Mat3& m) {
  std::ostringstream o;
  o.precision(17);
  o << "[";
  for (int r = 0; r < 3; ++r) {
    o << (r ? ", " : "") << "[" << m[r][0] << ", " << m[r][1] << ", " << m[r][2] << "]";
  }
  o << "]";
  return o.str();
}

// The same rig as YAML (for mvpctl).
inline std::string synthetic_rig_yaml(int n, int w, int h, double fps = 30, int persons = 3,
                                      const std::string& ring_policy = "latest") {
  std::ostringstream y;
  y.precision(17);
  y << "rig: {name: test-synthetic, units: mm}\ncameras:\n";
  for (int i = 0; i < n; ++i) {
    auto c = ring_camera(i, n, w, h);
    y << "  - name: cam" << i << "\n    source: {type: synthetic, persons: " << persons
      << ", seed: 7, fps: " << fps << ", width: " << w << ", height: " << h << "}\n"
      << "    calibration:\n      width: " << w << "\n      height: " << h
      << "\n      K: " << yaml_matrix(c.K)
      << "\n      dist: [0, 0, 0, 0, 0]\n      R: " << yaml_matrix(c.R) << "\n      t: [" << c.t[0]
      << ", " << c.t[1] << ", " << c.t[2] << "]\n";
  }
  y << "sync: {tolerance_ms: 5, max_wait_ms: 100, ring_size: 4, ring_policy: " << ring_policy
    << "}\n";
  return y.str();
}

// A frame with a real pooled buffer (1 byte) and the given stamps.
inline mvpd::capture::Frame make_frame(mvpd::capture::BufferPool& pool, int camera,
                                       std::uint64_t seq, std::int64_t ts_ns) {
  mvpd::capture::Frame f;
  f.buffer = pool.acquire();
  f.width = f.height = f.stride = 1;
  f.format = mvpd::capture::PixelFormat::kGray8;
  f.camera = camera;
  f.seq = seq;
  f.device_ts_ns = ts_ns;
  f.host_ts_ns = ts_ns;
  return f;
}

}  // namespace capture_test
