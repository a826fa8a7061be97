// How far a solved rig is from a reference one (`mvpctl calib compare`, and the tests' scoring):
// after the best rigid transform from the solved world to the reference world (a board defines
// its own world, so solved and true rigs differ by one rigid motion; no scale: the board's square
// size fixes it), or with none when the solved rig claims to be in the reference world already
// (`--origin board-on-floor` on a board laid at the reference origin). Pure; thread-safe.
#pragma once

#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/calibration/camera.hpp"

namespace mvpd::calib {

struct CameraAgreement {
  std::string name;
  double centre_mm = 0;     // camera centre distance
  double rotation_deg = 0;  // angle of R_ref^T R_solved (after the alignment)
  double focal_rel = 0;     // max(|fx - fx_ref| / fx_ref, |fy - fy_ref| / fy_ref)
  double principal_px = 0;  // |(cx, cy) - (cx_ref, cy_ref)|
};

struct RigAgreement {
  std::vector<CameraAgreement> cameras;  // in the reference's order
  double centre_mm = 0;                  // the worst camera's
  double rotation_deg = 0;
  double focal_rel = 0;
  double principal_px = 0;
  bool aligned = false;
  // The alignment used: X_ref = R X_solved + t (identity when not aligned), and its size.
  Mat3 R{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  Vec3 t{0, 0, 0};
  double alignment_deg = 0, alignment_mm = 0;
};

// Cameras are matched by name. `align`: the rotation that best agrees with every camera's
// orientation (the chordal mean of R_ref^T R_solved, projected onto SO(3)), then the translation
// that best agrees with the centres given that rotation. Errors (kInvalidInput): a reference
// camera the solved rig lacks, image sizes that differ, fewer than one camera.
Result<RigAgreement> compare_rigs(const std::vector<Camera>& reference,
                                  const std::vector<Camera>& solved, bool align);

// `solved` moved into the reference world by the agreement's alignment.
std::vector<Camera> apply_alignment(const std::vector<Camera>& solved, const RigAgreement& a);

// A readable table: one line per camera and the worst figures.
std::string agreement_summary(const RigAgreement& a);
// {"aligned", "alignment": {"deg", "mm"}, "worst": {...}, "cameras": [{name, centre_mm,
// rotation_deg, focal_rel, principal_px}]}
std::string agreement_json(const RigAgreement& a);

}  // namespace mvpd::calib
