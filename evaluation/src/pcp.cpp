// Shelf.evaluate / Campus.evaluate of sail-sg/mvp (lib/dataset/shelf.py, campus.py), rule for
// rule, with numpy's rounding: norms are sqrt((x*x + y*y) + z*z), the 14-joint mean is numpy's
// pairwise sum, and the predicted hip centre is computed in float32 as numpy does for the
// float32 prediction array.
#include "mvpd/evaluation/pcp.hpp"

#include <cmath>
#include <limits>

#include "mvpd/evaluation/numpy_sum.hpp"

namespace mvpd::evaluation {

const std::array<std::array<int, 2>, 9> kPcpLimbs{
    {{0, 1}, {1, 2}, {3, 4}, {4, 5}, {6, 7}, {7, 8}, {9, 10}, {10, 11}, {12, 13}}};

const std::vector<BoneGroup>& pcp_bone_groups() {
  static const std::vector<BoneGroup> groups{{"Head", {8}},          {"Torso", {9}},
                                             {"Upper arms", {5, 6}}, {"Lower arms", {4, 7}},
                                             {"Upper legs", {1, 2}}, {"Lower legs", {0, 3}}};
  return groups;
}

namespace {

double norm(const Point3& a, const Point3& b) {
  const double dx = a[0] - b[0];
  const double dy = a[1] - b[1];
  const double dz = a[2] - b[2];
  return std::sqrt((dx * dx + dy * dy) + dz * dz);
}

bool part_correct(double error_s, double error_e, double limb_length, double alpha) {
  return (error_s + error_e) / 2.0 <= alpha * limb_length;
}

std::string frame_place(std::size_t fi, const Frame& frame) {
  return "frame " + std::to_string(fi) + " (\"frame\": " + std::to_string(frame.frame) + ")";
}

}  // namespace

Result<PcpMetrics> evaluate_pcp(const std::vector<Frame>& frames, const PcpOptions& options) {
  // Resolve actor indices and the actor count first, validating shapes on the way.
  std::size_t num_actors = options.num_actors;
  std::size_t largest = 0;
  bool any_actor = false;
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const Frame& frame = frames[fi];
    for (std::size_t k = 0; k < frame.gt.size(); ++k) {
      const GtPerson& g = frame.gt[k];
      const std::size_t actor = g.actor >= 0 ? static_cast<std::size_t>(g.actor) : k;
      if (g.present() && g.joints_mm.size() != kShelfJoints) {
        return make_error(ErrorCode::kInvalidInput,
                          frame_place(fi, frame) + ", actor " + std::to_string(actor) + ": " +
                              std::to_string(g.joints_mm.size()) +
                              " joints, but Shelf/Campus PCP needs the 14 Shelf joints");
      }
      largest = std::max(largest, actor);
      any_actor = true;
    }
    for (std::size_t r = 0; r < frame.pred.size(); ++r) {
      const PredRow& p = frame.pred[r];
      if (p.kept() && p.joints_mm.size() != kShelfJoints) {
        return make_error(ErrorCode::kInvalidInput,
                          frame_place(fi, frame) + ", pred row " + std::to_string(r) + ": " +
                              std::to_string(p.joints_mm.size()) +
                              " joints, but Shelf/Campus PCP needs the 14 Shelf joints");
      }
    }
  }
  if (num_actors == 0) num_actors = any_actor ? largest + 1 : 0;
  if (any_actor && largest >= num_actors) {
    return make_error(ErrorCode::kInvalidInput, "actor index " + std::to_string(largest) +
                                                    " is out of range for " +
                                                    std::to_string(num_actors) + " actors");
  }

  PcpMetrics m;
  m.frames = frames.size();
  m.recall_threshold_mm = options.recall_threshold_mm;
  m.correct_parts.assign(num_actors, 0.0);
  m.total_parts.assign(num_actors, 0.0);
  m.bone_correct.assign(num_actors, {});

  std::vector<const PredRow*> pred;
  std::vector<const GtPerson*> by_actor(num_actors);
  std::vector<double> joint_errors(kShelfJoints);
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const Frame& frame = frames[fi];
    pred.clear();
    for (const PredRow& p : frame.pred) {
      if (p.kept()) {
        pred.push_back(&p);
        ++m.kept_rows;
      } else {
        ++m.dropped_rows;
      }
    }
    std::fill(by_actor.begin(), by_actor.end(), nullptr);
    for (std::size_t k = 0; k < frame.gt.size(); ++k) {
      const GtPerson& g = frame.gt[k];
      const std::size_t actor = g.actor >= 0 ? static_cast<std::size_t>(g.actor) : k;
      if (!g.present()) continue;
      if (by_actor[actor] != nullptr) {
        return make_error(ErrorCode::kInvalidInput, frame_place(fi, frame) + ": actor " +
                                                        std::to_string(actor) + " appears twice");
      }
      by_actor[actor] = &g;
    }
    bool counted_empty = false;
    for (std::size_t a = 0; a < num_actors; ++a) {
      const GtPerson* gt_person = by_actor[a];
      if (gt_person == nullptr) continue;
      const std::vector<Point3>& gt = gt_person->joints_mm;
      m.total_gt += 1;
      if (pred.empty()) {
        // The official code crashes here; we count a miss with every part wrong.
        if (!counted_empty) ++m.frames_without_predictions;
        counted_empty = true;
        m.total_parts[a] += static_cast<double>(kPcpParts);
        continue;
      }
      // mpjpes = np.mean(np.sqrt(np.sum((gt[np.newaxis] - pred) ** 2, axis=-1)), axis=-1);
      // min_n = np.argmin(mpjpes) (first minimum).
      std::size_t min_n = 0;
      double min_mpjpe = 0.0;
      for (std::size_t n = 0; n < pred.size(); ++n) {
        for (std::size_t j = 0; j < kShelfJoints; ++j) {
          joint_errors[j] = norm(gt[j], pred[n]->joints_mm[j]);
        }
        const double d = numpy_mean(joint_errors);
        if (n == 0 || (std::isnan(d) && !std::isnan(min_mpjpe)) ||
            (!std::isnan(min_mpjpe) && d < min_mpjpe)) {
          min_n = n;
          min_mpjpe = d;
        }
      }
      if (min_mpjpe < options.recall_threshold_mm) m.match_gt += 1;

      // Parts are judged with the nearest pred even when it is farther than the threshold.
      const std::vector<Point3>& p = pred[min_n]->joints_mm;
      for (std::size_t j = 0; j < kPcpLimbs.size(); ++j) {
        const int s = kPcpLimbs[j][0];
        const int e = kPcpLimbs[j][1];
        m.total_parts[a] += 1.0;
        const double error_s = norm(p[s], gt[s]);
        const double error_e = norm(p[e], gt[e]);
        const double limb_length = norm(gt[s], gt[e]);
        if (part_correct(error_s, error_e, limb_length, options.alpha)) {
          m.correct_parts[a] += 1.0;
          m.bone_correct[a][j] += 1.0;
        }
      }
      // pred_hip = (pred[min_n, 2] + pred[min_n, 3]) / 2.0 on a float32 array stays float32.
      Point3 pred_hip, gt_hip;
      for (int c = 0; c < 3; ++c) {
        const float sum = add_float32(to_float32(p[2][c]), to_float32(p[3][c]));
        pred_hip[c] = static_cast<double>(sum / 2.0f);  // halving is exact
        gt_hip[c] = (gt[2][c] + gt[3][c]) / 2.0;
      }
      m.total_parts[a] += 1.0;
      const double error_s = norm(pred_hip, gt_hip);
      const double error_e = norm(p[12], gt[12]);
      const double limb_length = norm(gt_hip, gt[12]);
      if (part_correct(error_s, error_e, limb_length, options.alpha)) {
        m.correct_parts[a] += 1.0;
        m.bone_correct[a][9] += 1.0;
      }
    }
  }

  m.actor_pcp.resize(num_actors);
  for (std::size_t a = 0; a < num_actors; ++a) {
    m.actor_pcp[a] = m.correct_parts[a] / (m.total_parts[a] + 1e-8);
  }
  m.average_actors = std::min(options.average_actors, num_actors);
  m.avg_pcp = numpy_mean(m.actor_pcp.data(), m.average_actors);
  for (const BoneGroup& group : pcp_bone_groups()) {
    std::vector<double> row(num_actors);
    for (std::size_t a = 0; a < num_actors; ++a) {
      // np.sum(bone_correct_parts[:, v], axis=-1) / (total_parts / 10 * len(v) + 1e-8)
      double correct = 0.0;
      for (int b : group.bones) correct += m.bone_correct[a][b];
      row[a] = correct / (m.total_parts[a] / 10.0 * static_cast<double>(group.bones.size()) + 1e-8);
    }
    m.bone_person_pcp.push_back(std::move(row));
  }
  m.recall_500mm = static_cast<double>(m.match_gt) / (static_cast<double>(m.total_gt) + 1e-8);
  return m;
}

}  // namespace mvpd::evaluation
