// Rig YAML texts several test binaries start from, so a schema change is made in one place.
#pragma once

namespace mvpd_test {

// The smallest valid rig: one synthetic camera with a calibration, nothing else. 12 lines, so a
// section appended to it starts on line 13 (tests assert diagnostics' line numbers).
inline constexpr const char* kMinimalRig = R"(rig:
  name: unit
cameras:
  - name: a
    source: {type: synthetic, fps: 30}
    calibration:
      width: 640
      height: 360
      K: [[500, 0, 320], [0, 500, 180], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
      t: [0, 0, 3000]
)";

}  // namespace mvpd_test
