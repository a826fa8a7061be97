// The one place where the rig's tracking section and cameras become an appearance::Describer
// (used by the daemon's inference worker and by `mvpctl predict`, so that both describe the same
// way). Internal to service/.
#pragma once

#include <utility>
#include <vector>

#include "mvpd/appearance/describer.hpp"
#include "mvpd/config/rig.hpp"

namespace mvpd::service {

// The tracker's bones and joint threshold in the rig's cameras (the views, in order, that the
// model sees). kInvalidInput when the tracking section has no bones. Pure; never blocks.
inline Result<appearance::Describer> make_describer(const config::RigConfig& rig) {
  const tracking::TrackerOptions& t = rig.tracking.options;
  appearance::DescriberOptions o;
  o.bones = t.bones;
  o.num_joints = t.num_joints;
  o.min_joint_confidence = t.joint_confidence_threshold;
  std::vector<calib::Camera> cameras;
  for (const auto& c : rig.cameras) cameras.push_back(c.calibration);
  return appearance::Describer::create(std::move(o), std::move(cameras));
}

}  // namespace mvpd::service
