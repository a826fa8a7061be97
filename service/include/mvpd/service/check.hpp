// `mvpd --check`: everything the daemon would need, verified without streaming.
#pragma once

#include <string>
#include <vector>

#include "mvpd/config/rig.hpp"

namespace mvpd::service {

struct CheckReport {
  bool ok = true;
  std::vector<std::string> lines;  // one per check: "ok: ..." or "FAIL: ..."
};

// Checks calibration sanity, the model config and checkpoint (loaded and validated against each
// other), every camera (opened and closed again), and the transport options. Blocking: opens
// devices and reads the checkpoint. Never throws.
CheckReport check_rig(const config::RigConfig& rig);

}  // namespace mvpd::service
