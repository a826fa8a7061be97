// Appearance descriptors: what a person looks like in the cameras, as the mean colour of each of
// their bones. A tracker that only compares positions cannot tell two people apart once they
// stand close or one of them is missed for a while; their clothes tell them apart at once.
//
// For each bone (a pair of joints, normally the tracker's skeleton) three points along it are
// projected into every camera; a point counts in a view when it lands inside the image, in
// front of the camera, and no other person's bone covers it from nearer the camera (the other
// detections of the same frame set are the occluders; near-duplicates of the person itself are
// not). Each point's colour is the mean of a small patch; a bone's colour in a view is the
// median of its points, and its descriptor the per-channel median over the views that saw it.
// Bones no view saw are NaN.
//
// Layout: persons x dims() floats, dims() = 3 x bones, B G R in 0..1 per bone. The tracker
// compares two descriptors by the median colour distance over the bones seen in both
// (tracking::AppearanceOptions in mvpd/tracking/options/options.hpp).
//
// Thread context: a Describer belongs to one thread at a time (describe() reuses its scratch
// buffers: the daemon's inference worker, `mvpctl predict`'s loop). It never blocks, does no I/O
// and throws nothing but std::bad_alloc while its buffers first grow; once they have grown to
// the largest scene seen, describe() allocates nothing.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "mvpd/base/result.hpp"
#include "mvpd/calibration/camera.hpp"

namespace mvpd::appearance {

struct DescriberOptions {
  std::vector<std::pair<int, int>> bones;  // joint index pairs; each gives 3 descriptor values
  int num_joints = 15;
  // Radius of a body part as an occluder (mm): a point within it, in the image, of another
  // person's bone nearer the camera is hidden. Limbs are 40-80 mm, the torso about 150.
  double occluder_radius_mm = 110;
  // Two detections whose mean joint distance is below this are one person (the network's
  // duplicates): they do not hide each other.
  double same_person_mm = 400;
  // Patch radius as a fraction of a 60 mm limb's radius in pixels, at least 1 px.
  double patch_fraction = 0.35;
  // Joints with a lower confidence are not sampled (nor their bones used as occluders).
  float min_joint_confidence = 0.1f;
};

class Describer {
 public:
  // kInvalidInput when a bone names a joint outside 0..num_joints-1, there are no bones or no
  // cameras, or a number is out of range.
  static Result<Describer> create(DescriberOptions options, std::vector<calib::Camera> cameras);

  int dims() const { return 3 * static_cast<int>(options_.bones.size()); }
  int num_joints() const { return options_.num_joints; }  // joints per person describe() reads
  std::size_t cameras() const { return cameras_.size(); }

  // views: one 8-bit BGR image (CV_8UC3) per camera, in the cameras' order and at their size (a
  // view of another type or size, or an empty one, is skipped). joints_mm: persons x num_joints
  // x 3 (world, mm); joint_confidence: persons x num_joints, or nullptr (all usable). Writes
  // persons x dims() values to `out` (resized). Never fails.
  void describe(const std::vector<cv::Mat>& views, const float* joints_mm,
                const float* joint_confidence, std::size_t persons, std::vector<float>& out) const;

 private:
  Describer(DescriberOptions options, std::vector<calib::Camera> cameras);

  DescriberOptions options_;
  std::vector<calib::Camera> cameras_;
  // Scratch, reused by describe() (sizes: persons^2, persons x bones x views x 3, ...).
  mutable std::vector<char> same_;
  mutable std::vector<float> seen_;
  mutable std::vector<int> seen_n_;
  mutable std::vector<double> world_, pixels_;
  mutable std::vector<float> channel_;
  struct Segment {
    bool valid = false;
    double u0 = 0, v0 = 0, u1 = 0, v1 = 0;  // pixels
    double z0 = 0, z1 = 0;                  // camera depth, mm
  };
  mutable std::vector<Segment> segments_;
  struct Box {  // a person's footprint in one view: pixels, and its nearest depth (mm)
    double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300, z = 1e300;
  };
  mutable std::vector<Box> boxes_;
};

}  // namespace mvpd::appearance
