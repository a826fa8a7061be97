// Importers for the calibration formats users bring, converted into calib::Camera (mm, world to
// camera). All functions read one file, block on its I/O, are thread-safe, and report bad input
// as an Error naming the file and the place (JSON path or line:column).
#pragma once

#include <string>
#include <vector>

#include "mvpd/base/input_file.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/calibration/camera.hpp"

namespace mvpd::calib {

// A calibration file (the largest seen, Panoptic calibration JSON of ~500 cameras: ~1 MiB).
inline constexpr InputLimits kCalibrationInput{"calibration file", std::uint64_t{64} << 20};

// The axis change MvP applies to CMU Panoptic data (Panoptic world is y-down; MvP's is z-up):
// R_mvp = R_panoptic * M, and world points X_mvp = M^T X_panoptic.
inline constexpr Mat3 kPanopticToMvp = {{{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}};

// CMU Panoptic `calibration_<seq>.json`, as MvP's Panoptic loader converts it: R = R·M,
// t = t·10 (cm -> mm), so Camera::center() equals MvP's camera T. `names` chooses and orders
// cameras ("00_03,00_06"); empty keeps the file's order (all cameras of the file).
Result<std::vector<Camera>> import_panoptic(const std::string& path,
                                            const std::vector<std::string>& names = {});

// VoxelPose/MvP Shelf and Campus calibration JSON ({"0": {R, T, fx, fy, cx, cy, k, p}, ...},
// T = camera centre in mm). The files carry no image size: pass the dataset's (Shelf 1032x776,
// Campus 360x288), see kShelfImageSize / kCampusImageSize.
Result<std::vector<Camera>> import_voxelpose(const std::string& path, int width, int height,
                                             const std::string& name_prefix);
inline constexpr int kShelfImageSize[2] = {1032, 776};
inline constexpr int kCampusImageSize[2] = {360, 288};

// OpenCV FileStorage YAML as written by cv::calibrateCamera tools (camera_matrix / K,
// distortion_coefficients / D, R or rvec, T or tvec, image_width, image_height). One camera per
// file; `unit_to_mm` scales the translation (1 for mm, 1000 for m, 10 for cm).
Result<Camera> import_opencv(const std::string& path, const std::string& name, double unit_to_mm);

// Reads every camera's calibration from an mvpd rig YAML (inline calibrations only; use
// config::load_rig_config for rigs that reference other files).
Result<std::vector<Camera>> load_rig_cameras(const std::string& path);

// Structural checks every importer applies: positive focal lengths and size, R orthonormal
// with det +1, finite numbers. Returns the first problem as a sentence ("K: fx must be > 0").
Status validate_camera(const Camera& camera);

}  // namespace mvpd::calib
