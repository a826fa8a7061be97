// Training samples from a CMU Panoptic dataset tree, read the way the MvP authors' loader
// (lib/dataset/panoptic.py, the same as VoxelPose's) reads it:
//
//   <root>/<seq>/calibration_<seq>.json                      cameras (K, distCoef, R, t in cm)
//   <root>/<seq>/hdPose3d_stage1_coco19/body3DScene_<f>.json bodies[].joints19 (19 x x,y,z,conf cm)
//   <root>/<seq>/hdImgs/<cam>/<cam>_<f>.jpg                   one HD image per camera and frame
//
// Frames: per sequence, the pose files sorted by name, every `frame_interval`-th of them (the
// authors' `i % interval == 0` over the sorted list; they train with 3, validate with 12).
// Joints: the first `num_joints` of joints19 (the authors keep 15), visible where the
// confidence is > 0.1; a body whose root joint (DATASET.ROOTIDX, mid-hip = 2) is not visible is
// dropped, and a frame left without bodies is skipped, as the authors do. Coordinates: the axis
// change X_mvp = X_panoptic · M with M = [[1,0,0],[0,0,-1],[0,1,0]] (Panoptic's y-down world to
// MvP's z-up one), then cm -> mm (× 10). Cameras: calib::import_panoptic (R·M, t × 10), the
// conversion the authors' loader applies, in the order the caller names them.
//
// LibTorch-free (OpenCV imgcodecs, nlohmann_json). Thread context: create() and sample() block on
// file I/O; one thread at a time per object. Errors are one sentence naming the file.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/calibration/camera.hpp"
#include "mvpd/training/trainer.hpp"

namespace mvpd::training {

class PanopticSamples final : public SampleSource {
 public:
  // The authors' Panoptic camera list, (panel, node) = (0, 12), (0, 6), (0, 23), (0, 13), (0, 3);
  // a model with CAMERA_NUM = V trains on its first V entries.
  static const std::vector<std::string>& authors_camera_list();
  static constexpr int kAuthorsNumJoints = 15;  // len(JOINTS_DEF) in panoptic.py
  static constexpr int kAuthorsRootJoint = 2;   // DATASET.ROOTIDX (mid-hip)
  static constexpr int kAuthorsTrainInterval = 3;

  // The cameras the authors' loader uses for a V-view model: the first V of
  // authors_camera_list(), in the order `calibration_json` lists them (their loader keeps the
  // file's order: a dict filled while walking calib['cameras']). For the Panoptic files and V = 5
  // that is 00_03, 00_06, 00_12, 00_13, 00_23. Errors: V outside 1..5, a bad calibration file.
  static Result<std::vector<std::string>> authors_cameras(const std::string& calibration_json,
                                                          int views);

  // Indexes the frames of `sequences` (in that order) that have a pose file with at least one
  // body and an image for every camera; frames missing an image are skipped and counted.
  // `cameras` names the views in model order ("00_03"). Errors (one sentence naming the file or
  // directory): a missing root, sequence, calibration, hdPose3d_stage1_coco19 or hdImgs/<cam>
  // directory, an unknown camera, malformed JSON, a body whose joints19 is not 19 x 4 numbers,
  // no usable frame at all; bad arguments (interval < 1, num_joints outside 1..19, root joint
  // outside the kept joints, no or repeated cameras).
  static Result<std::unique_ptr<PanopticSamples>> create(const std::string& root,
                                                         const std::vector<std::string>& sequences,
                                                         const std::vector<std::string>& cameras,
                                                         int frame_interval = kAuthorsTrainInterval,
                                                         int num_joints = kAuthorsNumJoints,
                                                         int root_joint = kAuthorsRootJoint);

  // The (index mod size())-th indexed frame: the camera images (BGR, read as the authors do:
  // IMREAD_COLOR | IMREAD_IGNORE_ORIENTATION) in camera order, the persons (mm, MvP world) and
  // their joint visibility. Errors: an unreadable image, or one whose size is not the camera's
  // calibrated resolution (naming the file).
  Result<TrainSample> sample(std::int64_t index) override;

  std::int64_t size() const { return static_cast<std::int64_t>(frames_.size()); }
  const std::vector<std::string>& sequences() const { return sequences_; }
  const std::vector<std::string>& camera_names() const { return camera_names_; }
  // The chosen cameras as sequence `s`'s calibration gives them (mm, MvP world, view order).
  const std::vector<calib::Camera>& cameras(std::size_t s) const { return cameras_[s]; }
  // Which sequence frame (index mod size()) comes from, and its pose file.
  std::size_t sequence_of(std::int64_t index) const;
  const std::string& pose_file(std::int64_t index) const;
  // Frames picked by the interval but left out: no body with a visible root / a missing image.
  std::int64_t frames_without_people() const { return without_people_; }
  std::int64_t frames_missing_images() const { return missing_images_; }

 private:
  struct Frame {
    std::size_t sequence = 0;
    std::string pose_file;
    std::vector<std::string> images;  // per camera
    std::vector<std::vector<std::array<float, 3>>> persons_mm;
    std::vector<std::vector<float>> vis;
  };
  PanopticSamples() = default;
  const Frame& frame(std::int64_t index) const;

  std::vector<std::string> sequences_, camera_names_;
  std::vector<std::vector<calib::Camera>> cameras_;  // per sequence, per view
  std::vector<Frame> frames_;
  std::int64_t without_people_ = 0, missing_images_ = 0;
};

}  // namespace mvpd::training
