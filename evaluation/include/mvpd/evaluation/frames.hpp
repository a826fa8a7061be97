// The data every metric works on: per frame, the ground-truth persons and the predicted rows, as
// the official MvP evaluation code sees them (Panoptic.evaluate / Shelf.evaluate /
// Campus.evaluate in sail-sg/mvp, the same code as VoxelPose).
//
// Plain value types; no threads, no I/O. Units are millimetres throughout.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mvpd::evaluation {

using Point3 = std::array<double, 3>;

// One ground-truth person (Panoptic) or one actor slot (Shelf/Campus).
struct GtPerson {
  // Empty means "absent in this frame" (a Shelf/Campus actor missing from actorsGT.mat, i.e.
  // len(gt[0]) == 0). Panoptic-style evaluation ignores absent entries.
  std::vector<Point3> joints_mm;
  // Per-joint visibility (Panoptic: joints_3d_vis[:, 0] > 0). Empty means every joint visible.
  // Shelf/Campus PCP never reads it, as the official code does not.
  std::vector<std::uint8_t> visible;
  // Shelf/Campus actor index (column of actorsGT.mat); -1 when the input did not name one.
  int actor = -1;
  // The person's identity across frames ("id" in the file), for the tracking metrics; -1 when the
  // file gave none. Every value >= 0 is an identity: the synthetic source and recordings number
  // their people from 0, unlike predictions, where 0 is the wire type's "untracked".
  std::int64_t id = -1;

  bool present() const { return !joints_mm.empty(); }
  bool has_id() const { return id >= 0; }
};

// One predicted person row (one query of the network after the confidence threshold).
struct PredRow {
  std::vector<Point3> joints_mm;
  // pred[0, 4]: the person confidence. Panoptic AP orders by it; PCP ignores it.
  double score = 0.0;
  // pred[0, 3]: validate_3d writes (score > inference_conf_thr) - 1, so 0 = kept and -1 =
  // dropped. The official evaluate keeps a row iff this value is >= 0 and never looks at the
  // score for that decision.
  double valid = 0.0;
  // The track id the tracker published ("id" in the file); 0 (or no "id") = untracked, as in the
  // wire type (PersonPose_.id). Only the tracking metrics read it.
  std::int64_t id = 0;
  // Per-joint confidences of the network ("joint_scores" in the file, each 0..1, one per joint);
  // empty when the file gave none. No metric reads them; `mvpctl track` feeds them to the tracker
  // as the daemon does.
  std::vector<double> joint_scores;
  // The colour descriptor the tracker reads with tracking.appearance ("appearance" in the file:
  // 3 values 0..1 per bone, null where no camera saw the bone, stored here as NaN); empty when
  // the file gave none. No metric reads it; `mvpctl track` feeds it to the tracker.
  std::vector<double> appearance;

  bool kept() const { return valid >= 0.0; }
  bool tracked() const { return id > 0; }
};

struct Frame {
  // The input's label, for messages and per-entry reports; the tracking metrics also require it
  // to increase along the file and use its spacing for accelerations.
  std::int64_t frame = 0;
  // The frame set's capture time ("stamp_ns", CLOCK_MONOTONIC ns, what the tracker was fed); -1
  // when the file gave none. No metric reads it; `mvpctl track` replays the tracker on it.
  std::int64_t stamp_ns = -1;
  std::vector<GtPerson> gt;
  std::vector<PredRow> pred;
};

// Which of the paper's protocols a data set follows.
enum class Style {
  kPanoptic,  // AP@25..150 mm, Recall@500 mm, MPJPE (CMU Panoptic, any joint count)
  kShelf,     // PCP per actor, average over actors 1-3, per bone group (14 Shelf joints)
  kCampus,    // identical rules to Shelf (Campus.evaluate is the same code), 3 actors normally
};

const char* style_name(Style style);  // "panoptic", "shelf", "campus"

// The float32 value nearest to v (round to nearest even), as numpy/torch store predictions.
// Out of line and through a volatile on purpose: GCC 12.2 at -O3 (SLP vectorizer) drops a plain
// static_cast<double>(static_cast<float>(c)) over a std::array<double, 3> (seen on Debian 12).
float to_float32(double v);
// float32 a + b, rounded to float32 (numpy adds two float32 arrays in float32).
float add_float32(float a, float b);

// Joint order of the Shelf/Campus protocol (the PCP limbs index it).
inline constexpr std::size_t kShelfJoints = 14;
extern const std::array<const char*, kShelfJoints> kShelfJointNames;

}  // namespace mvpd::evaluation
