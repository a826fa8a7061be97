#include <cmath>
#include <sstream>

#include "mvpd/tracking/options/options.hpp"

namespace mvpd::tracking {
namespace {

// "%g"-like, but exact enough to recognise the value the user wrote.
std::string show(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

class Checker {
 public:
  explicit Checker(std::vector<OptionProblem>& out) : out_(out) {}

  void add(std::string field, std::string message) {
    out_.push_back({std::move(field), std::move(message)});
  }
  // Non-finite values fail every range, with their own wording.
  bool finite(const std::string& field, double v) {
    if (std::isfinite(v)) return true;
    add(field, field + " must be a finite number (got " + show(v) + ")");
    return false;
  }
  void positive(const std::string& field, double v) {
    if (finite(field, v) && !(v > 0)) add(field, field + " must be > 0 (got " + show(v) + ")");
  }
  void non_negative(const std::string& field, double v) {
    if (finite(field, v) && !(v >= 0)) add(field, field + " must be >= 0 (got " + show(v) + ")");
  }
  void unit(const std::string& field, double v) {
    if (finite(field, v) && !(v >= 0 && v <= 1))
      add(field, field + " must be between 0 and 1 (got " + show(v) + ")");
  }
  void at_least(const std::string& field, long long v, long long min) {
    if (v < min)
      add(field, field + " must be >= " + std::to_string(min) + " (got " + std::to_string(v) + ")");
  }

 private:
  std::vector<OptionProblem>& out_;
};

}  // namespace

std::vector<OptionProblem> option_problems(const TrackerOptions& o) {
  std::vector<OptionProblem> out;
  Checker c(out);
  c.at_least("num_joints", o.num_joints, 1);
  c.unit("joint_confidence_threshold", o.joint_confidence_threshold);
  c.non_negative("nms_distance_mm", o.nms_distance_mm);
  c.positive("gate_mm", o.gate_mm);
  c.non_negative("gate_growth_mm_per_s", o.gate_growth_mm_per_s);
  c.non_negative("rescue_s", o.rescue_s);
  c.unit("new_track_min_score", o.new_track_min_score);
  c.at_least("confirm_hits", o.confirm_hits, 1);
  if (o.confirm_window < o.confirm_hits)
    c.add("confirm_window", "confirm_window must be >= confirm_hits (" +
                                std::to_string(o.confirm_hits) + "), got " +
                                std::to_string(o.confirm_window));
  c.non_negative("coast_s", o.coast_s);
  if (c.finite("delete_s", o.delete_s) && std::isfinite(o.coast_s) && o.delete_s < o.coast_s)
    c.add("delete_s",
          "delete_s must be >= coast_s (" + show(o.coast_s) + "), got " + show(o.delete_s));
  c.non_negative("coast_age_ratio", o.coast_age_ratio);
  c.non_negative("extrapolate_s", o.extrapolate_s);
  if (o.filter != FilterType::kKalman && o.filter != FilterType::kOneEuro)
    c.add("filter", "filter must be kalman or one_euro");
  c.positive("one_euro.min_cutoff_hz", o.one_euro.min_cutoff_hz);
  c.non_negative("one_euro.beta_per_mm", o.one_euro.beta_per_mm);
  c.positive("one_euro.d_cutoff_hz", o.one_euro.d_cutoff_hz);
  c.positive("kalman.process_noise_mm_s2", o.kalman.process_noise_mm_s2);
  c.positive("kalman.measurement_noise_mm", o.kalman.measurement_noise_mm);
  c.positive("kalman.initial_velocity_std_mm_s", o.kalman.initial_velocity_std_mm_s);
  c.non_negative("kalman.output_process_noise_mm_s2", o.kalman.output_process_noise_mm_s2);
  for (std::size_t i = 0; i < o.bones.size(); ++i) {
    const auto [a, b] = o.bones[i];
    const std::string field = "bones[" + std::to_string(i) + "]";
    if (a < 0 || b < 0 || a >= o.num_joints || b >= o.num_joints)
      c.add(field, field + " must join two joints between 0 and num_joints - 1 (" +
                       std::to_string(o.num_joints - 1) + "), got [" + std::to_string(a) + ", " +
                       std::to_string(b) + "]");
    else if (a == b)
      c.add(field, field + " must join two different joints, got [" + std::to_string(a) + ", " +
                       std::to_string(b) + "]");
  }
  c.positive("bone_tolerance", o.bone_tolerance);
  c.unit("bone_outlier_weight", o.bone_outlier_weight);
  c.at_least("bone_warmup_hits", o.bone_warmup_hits, 1);
  c.positive("agreement_mm", o.agreement_mm);
  c.positive("confidence_time_constant_s", o.confidence_time_constant_s);
  c.non_negative("appearance.weight_mm", o.appearance.weight_mm);
  c.non_negative("appearance.gate", o.appearance.gate);
  c.at_least("appearance.min_bones", o.appearance.min_bones, 1);
  if (c.finite("appearance.window", o.appearance.window) && !(o.appearance.window >= 1))
    c.add("appearance.window",
          "appearance.window must be >= 1 (got " + show(o.appearance.window) + ")");
  if (o.appearance.enabled && o.bones.empty())
    c.add("appearance.enabled",
          "appearance.enabled needs bones (the descriptor has one colour per bone)");
  else if (o.appearance.enabled && o.appearance.min_bones > static_cast<int>(o.bones.size()))
    c.add("appearance.min_bones", "appearance.min_bones must be <= the number of bones (" +
                                      std::to_string(o.bones.size()) + "), got " +
                                      std::to_string(o.appearance.min_bones));
  return out;
}

Status validate(const TrackerOptions& options) {
  const auto problems = option_problems(options);
  if (problems.empty()) return {};
  std::string message;
  for (const auto& p : problems) {
    if (!message.empty()) message += "; ";
    message += p.message;
  }
  return make_error(ErrorCode::kInvalidInput, "tracking: " + message);
}

std::vector<std::pair<int, int>> panoptic15_bones() {
  // Same list as the transport's panoptic15 Skeleton (joint order of the MvP Panoptic models).
  return {{0, 1},   {0, 2}, {0, 3},  {3, 4}, {4, 5}, {0, 9},   {9, 10},
          {10, 11}, {2, 6}, {2, 12}, {6, 7}, {7, 8}, {12, 13}, {13, 14}};
}

}  // namespace mvpd::tracking
