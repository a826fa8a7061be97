// Options of the tracker (mvpd::tracking): plain values with defaults, units in the names. The
// config module parses the rig YAML's `tracking:` section into this struct; validate() (or
// option_problems(), which names the field of each problem) tells it what is wrong. A target of
// its own (mvpd::tracking_options, base only) so that config/, the bottom layer, can parse into
// it without linking the tracker (the pattern of mvpd::capture_options).
//
// Pure functions: thread-safe, never block, never throw.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mvpd/base/result.hpp"

namespace mvpd::tracking {

enum class FilterType {
  kKalman,   // constant-velocity Kalman filter per joint: no lag at constant speed
  kOneEuro,  // One Euro filter per joint (Casiez et al., CHI 2012): speed-adaptive low-pass
};

// One Euro filter (Casiez, Roussel, Vogel: "1 Euro Filter", CHI 2012). The cutoff of the
// position low-pass is min_cutoff_hz + beta_per_mm * speed (speed in mm/s, the norm of the
// joint's filtered 3D velocity): slow joints are smoothed hard, fast ones follow with little lag.
struct OneEuroOptions {
  double min_cutoff_hz = 1.0;  // > 0: cutoff at rest; lower = smoother still poses
  double beta_per_mm = 0.005;  // >= 0 (Hz per mm/s): cutoff growth with speed; higher = less lag
  double d_cutoff_hz = 1.0;    // > 0: cutoff of the velocity low-pass
};

// Constant-velocity Kalman filter per joint (state: position and velocity per axis).
struct KalmanOptions {
  // > 0: standard deviation of the white-noise acceleration driving the model. Human joints
  // accelerate by a few m/s^2 when walking (wrists and feet more): higher follows faster motion,
  // lower smooths more.
  double process_noise_mm_s2 = 4000.0;
  // > 0: standard deviation of one measured joint at confidence 1; a joint of confidence c is
  // measured with noise measurement_noise_mm / sqrt(c).
  double measurement_noise_mm = 30.0;
  // > 0: standard deviation of the unknown velocity of a new track (walking is ~1400 mm/s).
  double initial_velocity_std_mm_s = 1500.0;
  // >= 0: process noise of a second filter per joint, fed the same measurements, whose estimate
  // is what the tracker publishes; 0: publish the association filter's own estimate. Association
  // wants a steady velocity (a quick filter's prediction follows the network's noise and picks
  // the wrong detection when people are close), a consumer wants little lag behind a turning
  // person: higher than process_noise_mm_s2 gives the published pose less lag for some jitter,
  // and leaves the ids as they are.
  double output_process_noise_mm_s2 = 0.0;
};

// The appearance cue (docs/tracking.md, "Appearance"): detections may carry a colour descriptor,
// 3 values (B G R, 0..1, NaN where unseen) per bone of `bones`, which mvpd::appearance samples
// from the camera images. The distance of two descriptors is the median, over the bones seen in
// both (at least min_bones), of their colours' Euclidean distance (0..1.73). Positions tell two
// people apart while they are apart; clothes tell them apart when they stand close, cross, or one
// comes back after a miss.
struct AppearanceOptions {
  // Off: descriptors are ignored (and the daemon computes none).
  bool enabled = false;
  // Association cost added per unit of distance (mm per unit): at 1000, a track whose clothes
  // differ by 0.1 must be 100 mm nearer in pose to win the same detection.
  double weight_mm = 1000.0;  // >= 0
  // Distance above which a detection is another person: never matched to the track (nor
  // rescued by it). 0: no gate. On the demo's walkers one person's descriptors differ by < 0.1
  // in nine frame sets of ten, two persons' by > 0.34 in 99 pairs of 100. The NMS and the spawn
  // check stay by pose: a badly placed detection samples other colours (docs/tracking.md).
  double gate = 0.25;  // >= 0
  int min_bones = 4;   // >= 1: fewer bones seen in both: no distance (the cue is silent)
  // A track's descriptor is the running mean of its matched detections', over about this many
  // matches (a person turning shows another side).
  double window = 20.0;  // >= 1
};

struct TrackerOptions {
  // Number of joints of every detection (15 for the Panoptic skeleton MvP predicts). Detections
  // with another count are ignored (counted in TrackerStats::ignored_detections).
  int num_joints = 15;  // >= 1

  // A joint takes part in distances (duplicate suppression, association) and in the filter
  // update only when its confidence is > 0 and >= this.
  float joint_confidence_threshold = 0.1f;  // [0, 1]

  // Duplicate suppression before association (3D pose NMS): two detections whose mean per-joint
  // distance over the joints confident in both is below this are one person; the higher score
  // wins, equal scores go to the lower index. 0 turns suppression off. Two real people stand at
  // least ~400 mm apart on average over their joints.
  double nms_distance_mm = 300.0;  // >= 0
  // Replace the kept detection's joints by the confidence-weighted mean of it and the duplicates
  // it suppressed (per joint); its score stays the highest.
  bool nms_fuse = false;

  // Association: a detection and a track whose predicted pose is further than gate_mm (mean
  // per-joint distance) apart are never matched. The gate widens by gate_growth_mm_per_s for
  // every second the track has not been seen, because its predicted pose grows less certain.
  double gate_mm = 500.0;               // > 0
  double gate_growth_mm_per_s = 300.0;  // >= 0
  // Two people closer than nms_distance_mm arrive as one cluster of detections, and the NMS keeps
  // one of them. So a confirmed track matched within the last rescue_s seconds that finds no
  // detection may take one the NMS suppressed, when its cluster's kept detection went to another
  // track and the suppressed one lies nearer this track's predicted pose than that track's
  // (within this track's gate). A duplicate of one person stays suppressed: it lies nearer the
  // track of its person. 0 turns this off.
  double rescue_s = 0.3;  // >= 0

  // A detection that matches no track starts a tentative track when its score is at least this
  // and its pose is not within nms_distance_mm of an existing track's (a duplicate the NMS let
  // through would otherwise become a second track of the same person).
  float new_track_min_score = 0.0f;  // [0, 1]

  // Track life. A new track is tentative; it is confirmed once it has been matched confirm_hits
  // times within its first confirm_window frame sets, deleted if it has not.
  int confirm_hits = 3;    // >= 1
  int confirm_window = 5;  // >= confirm_hits
  // A confirmed track that is not matched coasts (published as kCoasting, its pose predicted
  // forward at constant velocity) for up to coast_s seconds since its last match; after that it
  // is hidden but can still take its id back until delete_s, when it is deleted.
  double coast_s = 1.0;   // >= 0
  double delete_s = 2.0;  // >= coast_s
  // A track coasts at most coast_age_ratio x the time it was seen (its first to its last match),
  // and never longer than coast_s: a track a few frame sets old, often born on a false or
  // duplicate detection, is hidden soon, while a person followed for seconds is published through
  // a longer miss. 0: no such limit (every confirmed track coasts coast_s).
  double coast_age_ratio = 0.0;  // >= 0
  // An unmatched track's pose is predicted forward (the body at its velocity, the limbs' own
  // motion fading) for up to extrapolate_s since each joint's last measurement, published or
  // hidden; after that it waits where it was heading. Separate from coast_s so that a track can
  // be hidden soon (a coasting pose is a guess) and still be found where its person walked on.
  double extrapolate_s = 1.0;  // >= 0
  // Publish tentative tracks too (state kTentative). Off: only confirmed and coasting tracks.
  bool include_tentative = false;

  FilterType filter = FilterType::kKalman;
  OneEuroOptions one_euro;
  KalmanOptions kalman;

  // Bone-length consistency: pairs of joint indices (< num_joints, distinct). A track keeps a
  // running length per bone; once it has bone_warmup_hits measurements, a measured joint that
  // changes one of its bones by more than bone_tolerance (a fraction of the running length) is
  // weighted by bone_outlier_weight in the filter update. Empty: no bone check.
  std::vector<std::pair<int, int>> bones;
  double bone_tolerance = 0.25;      // > 0
  double bone_outlier_weight = 0.1;  // [0, 1]
  int bone_warmup_hits = 5;          // >= 1

  // Published per-joint confidence = the network's joint score (smoothed over hits) x the track's
  // agreement, exp(-r^2 / (2 agreement_mm^2)) of the distance r between the measured and the
  // predicted joint (smoothed), x a linear fall to 0 over the track's coasting time (coast_s, or
  // less by coast_age_ratio) while the track coasts. Both
  // averages have the time constant confidence_time_constant_s.
  double agreement_mm = 100.0;              // > 0
  double confidence_time_constant_s = 0.2;  // > 0

  // Appearance descriptors (needs bones: one colour per bone).
  AppearanceOptions appearance;
};

// The fields, in YAML key form, of the one sentence each that validate() reports.
struct OptionProblem {
  std::string field;    // e.g. "gate_mm", "kalman.process_noise_mm_s2", "bones[2]"
  std::string message;  // e.g. "gate_mm must be > 0 (got -5)"
};

// Every problem, in field order; empty when the options are valid.
std::vector<OptionProblem> option_problems(const TrackerOptions& options);

// kInvalidInput with the problems' sentences joined by "; ", or OK.
Status validate(const TrackerOptions& options);

// The skeleton MvP predicts (Panoptic's 15 joints): its 14 bones, for TrackerOptions::bones.
std::vector<std::pair<int, int>> panoptic15_bones();

}  // namespace mvpd::tracking
