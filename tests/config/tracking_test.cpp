// The rig YAML's `tracking:` section: defaults when absent, every key read into the tracker's
// options, `config show` printing it back, every kind of bad value refused at its place with the
// tracker's own sentence, and exit 2 from `mvpctl config check` and `mvpd --check`.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <string>

#include "mvpd/config/compare.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd_test/process.hpp"
#include "mvpd_test/rigs.hpp"

namespace mvpd::config {
namespace {

namespace fs = std::filesystem;

// 12 lines; a section appended starts on line 13.
const char* const kRig = mvpd_test::kMinimalRig;

// Every key, none at its default.
const char* kEveryKey = R"(tracking:
  enabled: false
  num_joints: 15
  joint_confidence_threshold: 0.25
  nms_distance_mm: 350
  nms_fuse: true
  gate_mm: 650
  gate_growth_mm_per_s: 150
  rescue_s: 0.3
  new_track_min_score: 0.3
  confirm_hits: 2
  confirm_window: 4
  coast_s: 0.5
  delete_s: 3
  coast_age_ratio: 0.75
  extrapolate_s: 2.5
  include_tentative: true
  filter: one_euro
  one_euro: {min_cutoff_hz: 0.5, beta_per_mm: 0.01, d_cutoff_hz: 2}
  kalman: {process_noise_mm_s2: 5000, measurement_noise_mm: 40, initial_velocity_std_mm_s: 1000,
           output_process_noise_mm_s2: 12000}
  bones: [[0, 1], [1, 2]]
  bone_tolerance: 0.3
  bone_outlier_weight: 0.2
  bone_warmup_hits: 7
  agreement_mm: 120
  confidence_time_constant_s: 0.4
  appearance: {enabled: true, weight_mm: 700, gate: 0.3, min_bones: 2, window: 12}
)";

Result<RigConfig> load_text(mvpd_test::TempDir& dir, const std::string& yaml, Diagnostics& d) {
  return load_rig_config(dir.write("rig.yaml", yaml), d);
}

// Catches a missing section that disables tracking or leaves the bone check off (the daemon
// would publish untracked or unchecked poses on every rig written before the section existed).
TEST(TrackingSection, AbsentMeansEnabledWithDefaults) {
  mvpd_test::TempDir dir;
  Diagnostics d;
  auto rig = load_text(dir, kRig, d);
  ASSERT_TRUE(rig.ok()) << d.format();
  EXPECT_TRUE(rig->tracking.enabled);
  const tracking::TrackerOptions& o = rig->tracking.options;
  const tracking::TrackerOptions defaults;
  EXPECT_EQ(o.gate_mm, defaults.gate_mm);
  EXPECT_EQ(o.confirm_hits, defaults.confirm_hits);
  EXPECT_EQ(o.filter, tracking::FilterType::kKalman);
  EXPECT_EQ(o.bones, tracking::panoptic15_bones());
  EXPECT_TRUE(tracking::validate(o).ok());
  // An empty mapping is the same as no section.
  Diagnostics d2;
  auto empty = load_text(dir, std::string(kRig) + "tracking: {}\n", d2);
  ASSERT_TRUE(empty.ok()) << d2.format();
  EXPECT_TRUE(
      compare(*rig, *empty).changes.empty() ||
      (compare(*rig, *empty).changes.size() == 1 && compare(*rig, *empty).changed("source_file")));
}

// Catches a key that is accepted but not applied (or applied to the wrong field).
TEST(TrackingSection, EveryKeyIsRead) {
  mvpd_test::TempDir dir;
  Diagnostics d;
  auto rig = load_text(dir, std::string(kRig) + kEveryKey, d);
  ASSERT_TRUE(rig.ok()) << d.format();
  EXPECT_FALSE(rig->tracking.enabled);
  const tracking::TrackerOptions& o = rig->tracking.options;
  EXPECT_EQ(o.num_joints, 15);
  EXPECT_FLOAT_EQ(o.joint_confidence_threshold, 0.25f);
  EXPECT_DOUBLE_EQ(o.nms_distance_mm, 350);
  EXPECT_TRUE(o.nms_fuse);
  EXPECT_DOUBLE_EQ(o.gate_mm, 650);
  EXPECT_DOUBLE_EQ(o.gate_growth_mm_per_s, 150);
  EXPECT_DOUBLE_EQ(o.rescue_s, 0.3);
  EXPECT_FLOAT_EQ(o.new_track_min_score, 0.3f);
  EXPECT_EQ(o.confirm_hits, 2);
  EXPECT_EQ(o.confirm_window, 4);
  EXPECT_DOUBLE_EQ(o.coast_s, 0.5);
  EXPECT_DOUBLE_EQ(o.delete_s, 3);
  EXPECT_DOUBLE_EQ(o.coast_age_ratio, 0.75);
  EXPECT_DOUBLE_EQ(o.extrapolate_s, 2.5);
  EXPECT_TRUE(o.include_tentative);
  EXPECT_EQ(o.filter, tracking::FilterType::kOneEuro);
  EXPECT_DOUBLE_EQ(o.one_euro.min_cutoff_hz, 0.5);
  EXPECT_DOUBLE_EQ(o.one_euro.beta_per_mm, 0.01);
  EXPECT_DOUBLE_EQ(o.one_euro.d_cutoff_hz, 2);
  EXPECT_DOUBLE_EQ(o.kalman.process_noise_mm_s2, 5000);
  EXPECT_DOUBLE_EQ(o.kalman.measurement_noise_mm, 40);
  EXPECT_DOUBLE_EQ(o.kalman.initial_velocity_std_mm_s, 1000);
  EXPECT_DOUBLE_EQ(o.kalman.output_process_noise_mm_s2, 12000);
  EXPECT_EQ(o.bones, (std::vector<std::pair<int, int>>{{0, 1}, {1, 2}}));
  EXPECT_DOUBLE_EQ(o.bone_tolerance, 0.3);
  EXPECT_DOUBLE_EQ(o.bone_outlier_weight, 0.2);
  EXPECT_EQ(o.bone_warmup_hits, 7);
  EXPECT_DOUBLE_EQ(o.agreement_mm, 120);
  EXPECT_DOUBLE_EQ(o.confidence_time_constant_s, 0.4);
  EXPECT_TRUE(o.appearance.enabled);
  EXPECT_DOUBLE_EQ(o.appearance.weight_mm, 700);
  EXPECT_DOUBLE_EQ(o.appearance.gate, 0.3);
  EXPECT_EQ(o.appearance.min_bones, 2);
  EXPECT_DOUBLE_EQ(o.appearance.window, 12);

  // The bone list's other spellings.
  Diagnostics d2;
  auto skeleton = load_text(dir, std::string(kRig) + "tracking: {bones: skeleton}\n", d2);
  ASSERT_TRUE(skeleton.ok()) << d2.format();
  EXPECT_EQ(skeleton->tracking.options.bones, tracking::panoptic15_bones());
  Diagnostics d3;
  auto none = load_text(dir, std::string(kRig) + "tracking: {bones: []}\n", d3);
  ASSERT_TRUE(none.ok()) << d3.format();
  EXPECT_TRUE(none->tracking.options.bones.empty());
  // Another skeleton has no default bones (the 15-joint ones would not fit it).
  Diagnostics d4;
  auto other = load_text(dir, std::string(kRig) + "tracking: {num_joints: 10}\n", d4);
  ASSERT_TRUE(other.ok()) << d4.format();
  EXPECT_TRUE(other->tracking.options.bones.empty());
}

// `config show` prints the section so that it reads back to the same options: catches a field
// left out of the output, and float values printed in a form that does not read back.
TEST(TrackingSection, ShowRoundTrips) {
  mvpd_test::TempDir dir;
  for (const std::string section : {std::string(kEveryKey), std::string()}) {
    Diagnostics d;
    auto rig = load_text(dir, std::string(kRig) + section, d);
    ASSERT_TRUE(rig.ok()) << d.format();
    const std::string shown = to_yaml(*rig);
    EXPECT_NE(shown.find("tracking:"), std::string::npos) << shown;
    Diagnostics d2;
    auto again = load_rig_config(dir.write("again.yaml", shown), d2);
    ASSERT_TRUE(again.ok()) << d2.format() << shown;
    const RigDiff diff = compare(*rig, *again);
    for (const auto& c : diff.changes) {
      EXPECT_EQ(c.field, "source_file") << c.field << " differs after config show:\n" << shown;
    }
  }
  Diagnostics d;
  auto rig = load_text(dir, std::string(kRig) + kEveryKey, d);
  ASSERT_TRUE(rig.ok()) << d.format();
  const std::string shown = to_yaml(*rig);
  EXPECT_NE(shown.find("joint_confidence_threshold: 0.25"), std::string::npos) << shown;
  EXPECT_NE(shown.find("new_track_min_score: 0.3\n"), std::string::npos) << shown;
  Diagnostics d2;
  EXPECT_NE(to_yaml(*load_text(dir, kRig, d2)).find("bones: skeleton"), std::string::npos);
}

struct BadTracking {
  const char* name;
  std::string section;  // appended to kRig, so its first line is line 13
  const char* place;    // "line:column" of the message
  const char* message;  // regex the message must match
};

class BadTrackingValue : public ::testing::TestWithParam<BadTracking> {};

// Each kind of bad value (unknown key, wrong type, out of range, cross-field, bad choice, bad
// bone) is refused with the file, line and column of the key to fix and the tracker's sentence:
// catches silent acceptance (the tracker would refuse to start, or run with nonsense), messages
// placed at the section instead of the key, and a second, diverging statement of the ranges.
TEST_P(BadTrackingValue, RefusedAtItsPlace) {
  mvpd_test::TempDir dir;
  const std::string path = dir.write("bad.yaml", std::string(kRig) + GetParam().section);
  Diagnostics d;
  auto rig = load_rig_config(path, d);
  ASSERT_FALSE(rig.ok()) << "accepted:\n" << GetParam().section;
  bool found = false;
  for (const auto& item : d.items()) {
    const std::string place = std::to_string(item.line) + ":" + std::to_string(item.column);
    if (place == GetParam().place &&
        std::regex_search(item.message, std::regex(GetParam().message)))
      found = true;
  }
  EXPECT_TRUE(found) << "wanted " << GetParam().place << " /" << GetParam().message << "/ in:\n"
                     << d.format();
}

INSTANTIATE_TEST_SUITE_P(
    Values, BadTrackingValue,
    ::testing::Values(
        BadTracking{"not_a_map", "tracking: yes\n", "13:11", "tracking must be a mapping"},
        BadTracking{"unknown_key", "tracking:\n  gate_m: 400\n", "14:3",
                    "unknown key 'gate_m' in tracking.*did you mean 'gate_mm'"},
        BadTracking{"wrong_type", "tracking:\n  gate_mm: wide\n", "14:12",
                    "^tracking.gate_mm must be a number, not 'wide'"},
        BadTracking{"negative_gate", "tracking:\n  enabled: true\n  gate_mm: -5\n", "15:12",
                    "^tracking\\.gate_mm: must be > 0 \\(got -5\\)$"},
        BadTracking{"unit_range", "tracking: {joint_confidence_threshold: 1.5}\n", "13:40",
                    "^tracking\\.joint_confidence_threshold: must be between 0 and 1 \\(got 1\\.5"},
        BadTracking{"zero_hits", "tracking:\n  confirm_hits: 0\n", "14:17",
                    "^tracking\\.confirm_hits: must be >= 1 \\(got 0\\)"},
        BadTracking{"not_whole", "tracking:\n  confirm_hits: 2.5\n", "14:17",
                    "tracking.confirm_hits must be a whole number"},
        BadTracking{"window_below_hits", "tracking:\n  confirm_hits: 4\n  confirm_window: 3\n",
                    "15:19", "^tracking\\.confirm_window: must be >= confirm_hits \\(4\\), got 3"},
        // The window left at its default (5): the problem is placed at the key that was written.
        BadTracking{"default_window_below_hits", "tracking:\n  confirm_hits: 6\n", "14:17",
                    "^tracking\\.confirm_window: must be >= confirm_hits \\(6\\), got 5"},
        BadTracking{"delete_before_coast", "tracking:\n  coast_s: 2\n  delete_s: 1\n", "15:13",
                    "^tracking\\.delete_s: must be >= coast_s \\(2\\), got 1"},
        BadTracking{"bad_filter", "tracking:\n  filter: kalmann\n", "14:11",
                    "tracking.filter must be one of kalman, one_euro.*did you mean 'kalman'"},
        BadTracking{"kalman_unknown_key", "tracking:\n  kalman: {noise: 3}\n", "14:12",
                    "unknown key 'noise' in tracking.kalman"},
        BadTracking{"kalman_range", "tracking:\n  kalman:\n    measurement_noise_mm: 0\n", "15:27",
                    "^tracking\\.kalman\\.measurement_noise_mm: must be > 0 \\(got 0\\)"},
        BadTracking{"one_euro_range", "tracking:\n  one_euro: {beta_per_mm: -1}\n", "14:27",
                    "^tracking\\.one_euro\\.beta_per_mm: must be >= 0 \\(got -1\\)"},
        BadTracking{"one_euro_not_map", "tracking:\n  one_euro: 3\n", "14:13",
                    "tracking.one_euro must be a mapping"},
        BadTracking{"bone_out_of_range", "tracking:\n  bones: [[0, 1], [3, 15]]\n", "14:19",
                    "^tracking\\.bones\\[1\\]: must join two joints between 0 and num_joints - 1 "
                    "\\(14\\), got \\[3, 15\\]"},
        BadTracking{"bone_same_joint", "tracking:\n  bones:\n    - [2, 2]\n", "15:7",
                    "^tracking\\.bones\\[0\\]: must join two different joints"},
        BadTracking{"bone_not_pair", "tracking:\n  bones: [[0, 1, 2]]\n", "14:11",
                    "tracking.bones\\[0\\] must be a pair \\[a, b\\] of joint indices"},
        BadTracking{"bones_word", "tracking:\n  bones: skeletons\n", "14:10",
                    "must be one of skeleton.*did you mean 'skeleton'"},
        // The skeleton's bones do not fit a 10-joint skeleton: placed at `bones`.
        BadTracking{"skeleton_too_big", "tracking:\n  num_joints: 10\n  bones: skeleton\n", "15:10",
                    "^tracking\\.bones\\[6\\]: must join two joints between 0 and num_joints - 1 "
                    "\\(9\\), got \\[9, 10\\]"},
        BadTracking{"huge", "tracking:\n  coast_s: 1e999\n", "14:12",
                    "tracking.coast_s '1e999' is not a finite number"},
        BadTracking{"bad_bool", "tracking:\n  enabled: maybe\n", "14:12",
                    "tracking.enabled must be true or false"},
        BadTracking{"appearance_unknown_key", "tracking:\n  appearance: {enable: true}\n", "14:16",
                    "unknown key"},
        BadTracking{"appearance_gate", "tracking:\n  appearance:\n    gate: -0.5\n", "15:11",
                    "^tracking\\.appearance\\.gate: must be >= 0 \\(got -0\\.5\\)"},
        BadTracking{"appearance_without_bones",
                    "tracking:\n  bones: []\n  appearance: {enabled: true}\n", "15:25",
                    "^tracking\\.appearance\\.enabled: needs bones"},
        BadTracking{"appearance_min_bones",
                    "tracking:\n  bones: [[0, 1], [0, 2]]\n  appearance: {enabled: true, "
                    "min_bones: 3}\n",
                    "15:42",
                    "^tracking\\.appearance\\.min_bones: must be <= the number of bones "
                    "\\(2\\), got 3"}),
    [](const auto& info) { return std::string(info.param.name); });

// The CLI contract for the section: `mvpctl config check` and `mvpd --check` exit 2 (the exit
// table's bad input) with the located message, and accept a good section. Catches a program
// that reports the problem but exits 1 (a runtime failure to systemd) or starts anyway.
TEST(TrackingSection, BadSectionExitsTwo) {
  mvpd_test::TempDir dir;
  const std::string good = dir.write("good.yaml", std::string(kRig) + kEveryKey);
  const std::string bad =
      dir.write("bad.yaml", std::string(kRig) + "tracking:\n  enabled: true\n  gate_mm: -5\n");
  const std::string wanted = "bad.yaml:15:12: tracking.gate_mm: must be > 0 (got -5)";
  auto ok = mvpd_test::run({MVPCTL_PATH, "config", "check", good});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  auto fail = mvpd_test::run({MVPCTL_PATH, "config", "check", bad});
  EXPECT_EQ(fail.exit_code, 2) << fail.err;
  EXPECT_NE(fail.err.find(wanted), std::string::npos) << fail.err;
  auto show = mvpd_test::run({MVPCTL_PATH, "config", "show", good});
  EXPECT_EQ(show.exit_code, 0) << show.err;
  EXPECT_NE(show.out.find("filter: one_euro"), std::string::npos) << show.out;
#ifdef MVPD_PATH
  auto daemon = mvpd_test::run({MVPD_PATH, "--config", bad, "--check"});
  EXPECT_EQ(daemon.exit_code, 2) << daemon.out << daemon.err;
  EXPECT_NE((daemon.out + daemon.err).find(wanted), std::string::npos) << daemon.err;
  auto daemon_ok = mvpd_test::run({MVPD_PATH, "--config", good, "--check"});
  EXPECT_EQ(daemon_ok.exit_code, 0) << daemon_ok.out << daemon_ok.err;
#endif
}

}  // namespace
}  // namespace mvpd::config
