#include <algorithm>
#include <thread>

#include "mvpd/service/check.hpp"

#include "mvpd/calibration/import.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/inference/cameras.hpp"
#include "mvpd/inference/official_config.hpp"
#include "mvpd/inference/pipeline.hpp"
#include "mvpd/service/transport_options.hpp"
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
  if (rig.inference.enabled) {
    auto model = inference::load_official_config(rig.inference.model_config);
    if (!model.ok()) {
      fail(model.error().message);
    } else {
      std::vector<inference::ViewCamera> cameras;
      for (const auto& c : rig.cameras) cameras.push_back(inference::to_view_camera(c.calibration));
      inference::PipelineOptions po;
      po.device = rig.inference.device;
      // 0 = every core (LibTorch alone would default to one thread here).
      po.threads = rig.inference.threads > 0
                       ? rig.inference.threads
                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      po.half = rig.inference.precision == "fp16";
      auto pipeline = inference::Pipeline::create(model.value(), rig.inference.checkpoint,
                                                  std::move(cameras), po);
      if (pipeline.ok()) {
        pass("checkpoint " + rig.inference.checkpoint + " matches " + rig.inference.model_config +
             " (" + std::to_string(model->num_views) + " views) on " + po.device);
      } else {
        fail(pipeline.error().message);
      }
    }
  } else {
    pass("no inference section: capture and transport only");
  }
  std::vector<std::shared_ptr<capture::SyntheticScene>> scenes;
  for (int i = 0; i < static_cast<int>(rig.cameras.size()); ++i) {
    const std::string& name = rig.cameras[static_cast<std::size_t>(i)].name;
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
         config::to_string(rig.cameras[static_cast<std::size_t>(i)].source.type) + ") opens");
  }
  if (auto s = transport::validate(to_transport_options(rig.transport)); !s.ok()) {
    fail(s.error().message);
  } else {
    pass("transport options valid (DDS domain " + std::to_string(rig.transport.domain) + ")");
  }
  return report;
}

}  // namespace mvpd::service
