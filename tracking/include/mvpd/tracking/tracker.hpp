// The tracker: turns each frame set's detections into persons with persistent ids, duplicates
// suppressed and joints smoothed. Stages per update(): duplicate suppression (3D pose NMS),
// association (optimal assignment on the mean joint distance to each track's predicted pose,
// gated; a recently matched track may take back a detection the NMS suppressed), track life
// (tentative -> confirmed -> coasting -> deleted), per-joint smoothing (Kalman or One Euro, real
// dt; optionally published from a second, quicker Kalman filter that association never reads),
// bone-length consistency, per-joint confidence. With appearance.enabled, detections' colour
// descriptors (mvpd::appearance) keep different people apart in association and rescue.
// docs/tracking.md explains each stage and its options.
//
// Thread context: a Tracker is a plain object for one thread (the daemon's inference worker,
// `mvpctl predict`'s loop); it has no locks, starts no threads, never blocks and does no I/O.
// Errors: invalid options are refused by create(); update() cannot fail (unusable detections
// are ignored and counted). Nothing throws except std::bad_alloc while buffers first grow.
// Allocation: once its buffers have grown to the largest scene seen (persons, tracks),
// update() allocates nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mvpd/base/assignment.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/tracking/filters.hpp"
#include "mvpd/tracking/options/options.hpp"

namespace mvpd::tracking {

struct Joint3 {
  float x = 0, y = 0, z = 0;  // mm, world frame
};

// One person as the network returns it.
struct Detection {
  float score = 0;                      // 0..1
  std::vector<Joint3> joints_mm;        // TrackerOptions::num_joints entries
  std::vector<float> joint_confidence;  // same length, 0..1; or empty: all 1
  // 3 values per bone of TrackerOptions::bones (NaN: unseen), or empty: none. Read only with
  // appearance.enabled; another length is ignored (TrackerStats::appearance_ignored).
  std::vector<float> appearance;
};

// The same input without a vector per person (what an inference output can point at directly):
// persons x num_joints joints, row-major. Pointers are borrowed for the duration of update().
struct DetectionBatch {
  std::size_t persons = 0;
  const float* scores = nullptr;            // persons values
  const Joint3* joints_mm = nullptr;        // persons * num_joints
  const float* joint_confidence = nullptr;  // persons * num_joints, or nullptr: all 1
  const float* appearance = nullptr;        // persons * appearance_dims, or nullptr: none
  std::size_t appearance_dims = 0;          // 3 x bones (another count is ignored)
};

enum class TrackState : std::uint8_t {
  kTentative,  // not yet confirmed by confirm_hits matches (published only with include_tentative)
  kConfirmed,  // matched in this frame set
  kCoasting,   // confirmed, not matched in this frame set: the pose is predicted forward
};

const char* to_string(TrackState state);

struct TrackedPerson {
  std::uint32_t id = 0;  // >= 1, never reused within a Tracker's life (0 means untracked)
  TrackState state = TrackState::kTentative;
  std::uint32_t age_frames = 0;   // frame sets since the track began, this one included (>= 1)
  double age_s = 0;               // stamp of this frame set minus the track's first stamp
  double since_hit_s = 0;         // time since the last matched detection (0 when matched)
  float score = 0;                // score of the last matched detection
  int detection = -1;             // index of this frame set's detection it matched; -1 if none
  std::vector<Joint3> joints_mm;  // smoothed (coasting: predicted); num_joints entries
  std::vector<float> joint_confidence;  // network score x track agreement (see options/options.hpp)
};

// Counters since create() or reset(); for logs and metrics.
struct TrackerStats {
  std::uint64_t frames = 0;                 // update() calls
  std::uint64_t detections = 0;             // detections given
  std::uint64_t ignored_detections = 0;     // wrong joint count, non-finite score, no usable joint
  std::uint64_t duplicates_suppressed = 0;  // removed by the NMS
  std::uint64_t duplicate_spawns_suppressed = 0;  // unmatched, but too close to a track
  std::uint64_t duplicates_rescued = 0;  // suppressed by the NMS, then taken by a track (rescue_s)
  std::uint64_t tracks_created = 0;
  std::uint64_t tracks_confirmed = 0;
  std::uint64_t tracks_deleted = 0;
  std::uint64_t non_monotonic_stamps = 0;  // stamps not after the previous one (taken as +1 ms)
  std::uint64_t appearance_ignored = 0;    // descriptors of the wrong length (appearance.enabled)
  std::uint64_t appearance_refused = 0;    // pairs the appearance gate kept apart
};

class Tracker {
 public:
  // Validates the options (validate()); kInvalidInput with its sentences when they are bad.
  static Result<Tracker> create(const TrackerOptions& options);

  // One frame set: its detections and its capture time (CLOCK_MONOTONIC ns; gaps and rate
  // changes are fine, the filters use the real time step). Returns the published tracks, sorted
  // by id: confirmed and coasting ones (and tentative ones with include_tentative). The
  // reference stays valid, and its contents unchanged, until the next update() or reset().
  const std::vector<TrackedPerson>& update(const std::vector<Detection>& detections,
                                           std::int64_t stamp_ns);
  const std::vector<TrackedPerson>& update(const DetectionBatch& batch, std::int64_t stamp_ns);

  // Forgets every track and restarts ids at 1 (same input afterwards -> same ids as a new
  // Tracker). Keeps the buffers.
  void reset();

  const TrackerOptions& options() const { return options_; }
  const TrackerStats& stats() const { return stats_; }
  // Tracks alive (tentative, confirmed, coasting or hidden before deletion).
  std::size_t live_tracks() const { return order_.size(); }
  // The running bone lengths (mm, one per TrackerOptions::bones entry, 0 until measured) of the
  // live track with this id; nullptr if there is none. Valid until the next update()/reset().
  const std::vector<double>* bone_lengths(std::uint32_t id) const;

 private:
  // Per joint of a track: its filter (the one the options select), when it was last measured,
  // and the two averages its published confidence is made of.
  struct JointTrack {
    OneEuroFilter euro;
    KalmanCvFilter kalman;
    KalmanCvFilter output;     // the published estimate (kalman.output_process_noise_mm_s2 > 0)
    std::int64_t last_ns = 0;  // last measurement; meaningless until initialised
    float net_conf = 0;        // network confidence, averaged over measurements
    float agreement = 1;       // measurement vs prediction agreement, averaged
    bool initialised = false;  // measured at least once
    Vec3d pred{};              // predicted position at this frame set's stamp
    Vec3d shown{};             // published position at this frame set's stamp
    double weight = 1;         // this frame set's measurement weight (bone check)
  };
  struct Track {
    std::uint32_t id = 0;
    bool confirmed = false;
    std::uint32_t hits = 0, age_frames = 0;
    std::int64_t first_ns = 0, last_hit_ns = 0;
    float score = 0;
    int detection = -1;  // this frame set's matched detection (working index), -1 if none
    std::vector<JointTrack> joints;
    std::vector<double> bone_len;  // running bone lengths, mm
    std::vector<std::uint32_t> bone_n;
    Vec3d centroid{};         // of the predicted joints
    bool all_usable = false;  // every joint initialised and confident enough to compare
    std::vector<float> look;  // appearance: running mean descriptor (NaN: bone never seen)
    std::vector<std::uint32_t> look_n;  // per bone: measurements in the mean (capped at window)
  };

  explicit Tracker(const TrackerOptions& options);

  void begin_frame(std::size_t persons);
  void add_detection(int source, float score, const Joint3* joints, const float* conf,
                     const float* appearance);
  const std::vector<TrackedPerson>& run(std::int64_t stamp_ns);
  void predict(Track& t, std::int64_t stamp_ns);
  void refresh_centroid(Track& t) const;
  void suppress_duplicates();
  void associate();
  void rescue_suppressed();
  // The association gate of a track at this frame set: gate_mm, widened while it is unseen.
  double gate_mm(const Track& t) const;
  // How long a confirmed track is published while coasting (coast_s, or less by coast_age_ratio).
  double coast_limit_s(const Track& t) const;
  void update_track(Track& t, int det, std::int64_t stamp_ns);
  void start_track(int det, std::int64_t stamp_ns);
  void publish(std::int64_t stamp_ns);
  // Mean per-joint distance over the joints usable in both (+inf if none). When every joint of
  // both is usable the centroid distance is a lower bound; a result above `limit` may be that
  // bound instead of the distance (callers only compare it with `limit`).
  double det_distance(int a, int b, double limit) const;
  double track_distance(const Track& t, int det, double limit) const;
  bool usable(float conf) const;
  // Appearance distance (AppearanceOptions) of a track and a detection; NaN when the cue is off
  // or silent (too few bones seen in both).
  double track_appearance(const Track& t, int det) const;
  double appearance_distance(const float* a, const float* b) const;
  // The gate: true when the distance says they are different persons.
  bool apart(double appearance) const {
    return options_.appearance.gate > 0 && appearance > options_.appearance.gate;
  }

  TrackerOptions options_;
  KalmanOptions output_kalman_;  // options_.kalman with the output filter's process noise
  bool output_filter_ = false;   // a Kalman tracker with output_process_noise_mm_s2 > 0
  TrackerStats stats_;
  std::uint32_t next_id_ = 1;
  std::int64_t last_stamp_ns_ = 0;
  bool have_stamp_ = false;
  std::vector<std::vector<int>> joint_bones_;  // per joint: indices into options_.bones

  // This frame set's usable detections (flat arrays: det * num_joints + joint).
  std::vector<float> det_score_;
  std::vector<int> det_source_;  // index in the caller's input
  std::vector<Vec3d> det_pos_;
  std::vector<float> det_conf_;  // 0 where the joint is unusable
  std::vector<Vec3d> det_centroid_;
  std::vector<char> det_all_usable_;
  std::vector<float> det_look_;               // appearance: det * look_dims_ values (NaN: unseen)
  std::size_t look_dims_ = 0;                 // 3 x bones with appearance.enabled, else 0
  mutable std::vector<double> look_scratch_;  // per-bone distances for the median
  std::vector<int> det_order_;                // by score, descending
  std::vector<int> det_owner_;                // NMS: -1 kept, else the detection that suppressed it
  std::vector<int> kept_;                     // detections surviving the NMS
  std::vector<int> det_track_;                // per detection: the slot it was matched to, or -1
  std::vector<int> rescue_rows_;              // rescue_suppressed(): candidate track slots
  std::vector<int> rescue_cols_;              // ... and suppressed detections

  // Tracks live in recycled slots, so their per-joint buffers survive deletion; order_ lists the
  // live slots by id (ids only grow, so appending keeps it sorted).
  std::vector<Track> slots_;
  std::vector<int> free_slots_;
  std::vector<int> order_;
  std::vector<int> order_scratch_;

  std::vector<double> cost_;
  AssignmentSolver solver_;
  std::vector<TrackedPerson> out_;
  std::vector<TrackedPerson> spare_;  // entries shrunk off out_, kept with their buffers
};

}  // namespace mvpd::tracking
