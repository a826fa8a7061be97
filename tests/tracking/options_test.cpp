// TrackerOptions validation: one sentence per bad field, named by its YAML key.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "mvpd/tracking/options/options.hpp"
#include "mvpd/tracking/tracker.hpp"

using namespace mvpd::tracking;

namespace {

std::vector<std::string> fields(const TrackerOptions& o) {
  std::vector<std::string> out;
  for (const auto& p : option_problems(o)) out.push_back(p.field);
  return out;
}

}  // namespace

// Catches a default that its own validation refuses (the config module relies on defaults).
TEST(Options, DefaultsAreValid) {
  EXPECT_TRUE(option_problems(TrackerOptions{}).empty());
  EXPECT_TRUE(validate(TrackerOptions{}).ok());
  TrackerOptions o;
  o.bones = panoptic15_bones();
  EXPECT_TRUE(validate(o).ok());
  EXPECT_EQ(o.bones.size(), 14u);
}

// Catches a range check that is missing or has the wrong bound, field by field.
TEST(Options, EachBadFieldIsNamed) {
  struct Case {
    const char* field;
    void (*spoil)(TrackerOptions&);
  };
  const Case cases[] = {
      {"num_joints", [](TrackerOptions& o) { o.num_joints = 0; }},
      {"joint_confidence_threshold",
       [](TrackerOptions& o) { o.joint_confidence_threshold = 1.5f; }},
      {"nms_distance_mm", [](TrackerOptions& o) { o.nms_distance_mm = -1; }},
      {"gate_mm", [](TrackerOptions& o) { o.gate_mm = 0; }},
      {"gate_growth_mm_per_s", [](TrackerOptions& o) { o.gate_growth_mm_per_s = -3; }},
      {"rescue_s", [](TrackerOptions& o) { o.rescue_s = -0.1; }},
      {"new_track_min_score", [](TrackerOptions& o) { o.new_track_min_score = -0.1f; }},
      {"confirm_hits",
       [](TrackerOptions& o) {
         o.confirm_hits = 0;
         o.confirm_window = 0;
       }},
      {"confirm_window", [](TrackerOptions& o) { o.confirm_window = 2; }},
      {"coast_s",
       [](TrackerOptions& o) {
         o.coast_s = -1;
         o.delete_s = -1;
       }},
      {"delete_s", [](TrackerOptions& o) { o.delete_s = 0.5; }},
      {"coast_age_ratio", [](TrackerOptions& o) { o.coast_age_ratio = -1; }},
      {"extrapolate_s", [](TrackerOptions& o) { o.extrapolate_s = -0.5; }},
      {"filter", [](TrackerOptions& o) { o.filter = static_cast<FilterType>(7); }},
      {"one_euro.min_cutoff_hz", [](TrackerOptions& o) { o.one_euro.min_cutoff_hz = 0; }},
      {"one_euro.beta_per_mm", [](TrackerOptions& o) { o.one_euro.beta_per_mm = -1; }},
      {"one_euro.d_cutoff_hz", [](TrackerOptions& o) { o.one_euro.d_cutoff_hz = -1; }},
      {"kalman.process_noise_mm_s2", [](TrackerOptions& o) { o.kalman.process_noise_mm_s2 = 0; }},
      {"kalman.measurement_noise_mm", [](TrackerOptions& o) { o.kalman.measurement_noise_mm = 0; }},
      {"kalman.initial_velocity_std_mm_s",
       [](TrackerOptions& o) { o.kalman.initial_velocity_std_mm_s = -5; }},
      {"kalman.output_process_noise_mm_s2",
       [](TrackerOptions& o) { o.kalman.output_process_noise_mm_s2 = -1; }},
      {"bones[1]",
       [](TrackerOptions& o) {
         o.bones = {{0, 1}, {3, 15}};
       }},
      {"bones[0]",
       [](TrackerOptions& o) {
         o.bones = {{4, 4}};
       }},
      {"bone_tolerance", [](TrackerOptions& o) { o.bone_tolerance = 0; }},
      {"bone_outlier_weight", [](TrackerOptions& o) { o.bone_outlier_weight = 2; }},
      {"bone_warmup_hits", [](TrackerOptions& o) { o.bone_warmup_hits = 0; }},
      {"agreement_mm", [](TrackerOptions& o) { o.agreement_mm = -100; }},
      {"confidence_time_constant_s", [](TrackerOptions& o) { o.confidence_time_constant_s = 0; }},
      {"appearance.weight_mm", [](TrackerOptions& o) { o.appearance.weight_mm = -1; }},
      {"appearance.gate", [](TrackerOptions& o) { o.appearance.gate = -0.1; }},
      {"appearance.min_bones", [](TrackerOptions& o) { o.appearance.min_bones = 0; }},
      {"appearance.window", [](TrackerOptions& o) { o.appearance.window = 0.5; }},
      {"appearance.enabled", [](TrackerOptions& o) { o.appearance.enabled = true; }},  // no bones
      {"appearance.min_bones",
       [](TrackerOptions& o) {
         o.appearance.enabled = true;
         o.bones = {{0, 1}, {0, 2}};
         o.appearance.min_bones = 3;
       }},
  };
  for (const auto& c : cases) {
    TrackerOptions o;
    c.spoil(o);
    const auto problems = option_problems(o);
    ASSERT_EQ(problems.size(), 1u) << c.field;
    EXPECT_EQ(problems[0].field, c.field);
    // The sentence names the field so that a located config message is self-explaining.
    EXPECT_NE(problems[0].message.find(c.field), std::string::npos) << problems[0].message;
    const auto status = validate(o);
    ASSERT_FALSE(status.ok());
    EXPECT_EQ(status.error().code, mvpd::ErrorCode::kInvalidInput);
  }
}

// NaN passes every `v < 0` check: catches a validator that only compares.
TEST(Options, NonFiniteNumbersAreRefused) {
  TrackerOptions o;
  o.gate_mm = std::numeric_limits<double>::quiet_NaN();
  o.coast_s = std::numeric_limits<double>::infinity();
  o.delete_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(fields(o), (std::vector<std::string>{"gate_mm", "coast_s", "delete_s"}));
  EXPECT_NE(option_problems(o)[0].message.find("finite"), std::string::npos);
}

// Several bad fields give one sentence each, all in the error: catches a validator that stops at
// the first problem (the user would fix them one run at a time).
TEST(Options, AllProblemsReportedAtOnce) {
  TrackerOptions o;
  o.gate_mm = -1;
  o.confirm_hits = 4;
  o.confirm_window = 3;
  o.kalman.measurement_noise_mm = -2;
  EXPECT_EQ(fields(o),
            (std::vector<std::string>{"gate_mm", "confirm_window", "kalman.measurement_noise_mm"}));
  const auto status = validate(o);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().message,
            "tracking: gate_mm must be > 0 (got -1); confirm_window must be >= confirm_hits (4), "
            "got 3; kalman.measurement_noise_mm must be > 0 (got -2)");
}

// Catches a Tracker built from options nobody validated.
TEST(Options, CreateRefusesBadOptions) {
  TrackerOptions o;
  o.delete_s = 0.1;
  const auto t = Tracker::create(o);
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.error().code, mvpd::ErrorCode::kInvalidInput);
  EXPECT_NE(t.error().message.find("delete_s must be >= coast_s"), std::string::npos);
  EXPECT_TRUE(Tracker::create(TrackerOptions{}).ok());
}
