#include "mvpd/service/check.hpp"

#include "mvpd/calibration/import.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/stage/setup.hpp"
#include "mvpd/transport/options.hpp"

namespace mvpd::service {

CheckReport check_rig(const config::RigConfig& rig) {
  CheckReport report;
  auto pass = [&](const std::string& line) { report.lines.push_back("ok: " + line); };
  auto fail = [&](const std::string& line) {
    report.lines.push_back("FAIL: " + line);
    report.ok = false;
  };
  pass(rig.source_file + ": configuration valid");
  for (const auto& c : rig.cameras) {
    if (auto s = calib::validate_camera(c.calibration); !s.ok()) {
      fail("camera " + c.name + " calibration: " + s.error().message);
    }
  }
  if (rig.service.role == config::ServiceRole::kCapture) {
    pass("service.role capture: no model is loaded");
  } else if (rig.inference.enabled) {
    auto pipeline = stage::make_inference_pipeline(rig, nullptr);
    if (pipeline.ok()) {
      pass("checkpoint " + rig.inference.checkpoint + " matches " + rig.inference.model_config +
           " (" + std::to_string((*pipeline)->config().num_views) + " views) on " +
           rig.inference.device);
    } else {
      fail(pipeline.error().message);
    }
  } else {
    pass("no inference section: capture and transport only");
  }
  std::vector<std::shared_ptr<capture::SyntheticScene>> scenes;
  for (int i = 0; i < static_cast<int>(rig.cameras.size()); ++i) {
    const std::string& name = rig.cameras[static_cast<std::size_t>(i)].name;
    if (const auto* d = rig.cameras[static_cast<std::size_t>(i)].source.dds()) {
      // Its capture node may not run yet: nothing to open here.
      pass("camera " + name + " (dds) receives rig '" + d->rig + "' camera '" + d->camera + "'");
      continue;
    }
    auto source = capture::make_source(rig, i, {}, scenes);
    if (!source.ok()) {
      fail("camera " + name + ": " + source.error().message);
      continue;
    }
    if (auto s = (*source)->open(); !s.ok()) {
      fail("camera " + name + " is not reachable: " + s.error().message);
      continue;
    }
    (*source)->close();
    pass("camera " + name + " (" +
         config::to_string(rig.cameras[static_cast<std::size_t>(i)].source.type()) + ") opens");
  }
  if (auto s = transport::validate(rig.transport); !s.ok()) {
    fail(s.error().message);
  } else {
    pass("transport options valid (DDS domain " + std::to_string(rig.transport.domain) + ")");
  }
  return report;
}

}  // namespace mvpd::service
