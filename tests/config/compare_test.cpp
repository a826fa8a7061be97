// The reload classification beside the schema (mvpd/config/compare.hpp).
#include "mvpd/config/compare.hpp"

#include <gtest/gtest.h>

#include <cstddef>
#include <utility>

namespace mvpd::config {
namespace {

// The number of fields of an aggregate, counted at compile time: the largest N for which
// T{x1, ..., xN} compiles, each x converting to any member type.
struct AnyField {
  template <typename T>
  operator T&() const&& noexcept;  // declared only: used in unevaluated contexts
};
template <typename T, std::size_t... I>
constexpr auto brace_constructible(std::index_sequence<I...>, int)
    -> decltype(T{(void(I), AnyField{})...}, true) {
  return true;
}
template <typename T, std::size_t... I>
constexpr bool brace_constructible(std::index_sequence<I...>, ...) {
  return false;
}
template <typename T, std::size_t N = 0>
constexpr std::size_t field_count() {
  if constexpr (N > 64) {
    return N;
  } else if constexpr (brace_constructible<T>(std::make_index_sequence<N + 1>{}, 0)) {
    return field_count<T, N + 1>();
  } else {
    return N;
  }
}

// The counter itself must count: catches a counting trick that stopped working (it would make
// the completeness test below pass or fail for the wrong reason).
struct Three {
  std::optional<double> a;
  std::string b;
  std::vector<int> c;
};
static_assert(field_count<Three>() == 3);

// Catches a field added to any schema struct without being classified for reload: it would be
// silently ignored by SIGHUP (the bug of the old hand-written diff in the daemon).
TEST(Compare, EverySchemaFieldIsClassified) {
  const auto counts = classified_field_counts();
  auto classified = [&](const char* name) {
    auto it = counts.find(name);
    return it == counts.end() ? 0 : it->second;
  };
  // A base class counts as one initializer: RigConfig's fields are its own and capture's
  // RigOptions', TransportConfig's its own and transport's Options'.
  EXPECT_EQ(classified("RigConfig"),
            static_cast<int>(field_count<RigConfig>() - 1 + field_count<capture::RigOptions>()));
  EXPECT_EQ(classified("CameraConfig"), static_cast<int>(field_count<CameraConfig>()));
  EXPECT_EQ(classified("SourceOptions"), static_cast<int>(field_count<capture::SourceOptions>()));
  EXPECT_EQ(classified("V4l2Options"), static_cast<int>(field_count<capture::V4l2Options>()));
  EXPECT_EQ(classified("GigeOptions"), static_cast<int>(field_count<capture::GigeOptions>()));
  EXPECT_EQ(classified("ReplayOptions"), static_cast<int>(field_count<capture::ReplayOptions>()));
  EXPECT_EQ(classified("SyntheticOptions"),
            static_cast<int>(field_count<capture::SyntheticOptions>()));
  EXPECT_EQ(classified("calib::Camera"), static_cast<int>(field_count<calib::Camera>()));
  EXPECT_EQ(classified("SyncOptions"), static_cast<int>(field_count<capture::SyncOptions>()));
  EXPECT_EQ(classified("InferenceConfig"), static_cast<int>(field_count<InferenceConfig>()));
  EXPECT_EQ(classified("TrackingConfig"), static_cast<int>(field_count<TrackingConfig>()));
  EXPECT_EQ(classified("TrackerOptions"),
            static_cast<int>(field_count<tracking::TrackerOptions>()));
  EXPECT_EQ(classified("OneEuroOptions"),
            static_cast<int>(field_count<tracking::OneEuroOptions>()));
  EXPECT_EQ(classified("KalmanOptions"), static_cast<int>(field_count<tracking::KalmanOptions>()));
  EXPECT_EQ(classified("AppearanceOptions"),
            static_cast<int>(field_count<tracking::AppearanceOptions>()));
  EXPECT_EQ(classified("TransportConfig"), static_cast<int>(field_count<TransportConfig>() - 1 +
                                                            field_count<transport::Options>()));
  EXPECT_EQ(classified("QosConfig"), static_cast<int>(field_count<QosConfig>()));
  EXPECT_EQ(classified("ServiceConfig"), static_cast<int>(field_count<ServiceConfig>()));
  EXPECT_EQ(classified("PreviewConfig"), static_cast<int>(field_count<PreviewConfig>()));
  EXPECT_EQ(classified("DdsOptions"), static_cast<int>(field_count<capture::DdsOptions>()));
  EXPECT_EQ(classified("FramesConfig"), static_cast<int>(field_count<FramesConfig>()));
  EXPECT_EQ(classified("HeatmapRefinement"),
            static_cast<int>(field_count<inference::HeatmapRefinement>()));
  EXPECT_EQ(classified("DuplicateSuppression"),
            static_cast<int>(field_count<inference::DuplicateSuppression>()));
  EXPECT_EQ(counts.size(), 23u) << "a struct is classified that this test does not count";
}

RigConfig two_camera_rig() {
  RigConfig rig;
  rig.name = "r";
  rig.cameras.resize(2);
  rig.cameras[0].name = "a";
  rig.cameras[1].name = "b";
  rig.cameras[1].source.device = capture::GigeOptions{"10.0.0.2", "", "", 0, true, 0, 0};
  return rig;
}

// Catches hot settings that would demand a restart, and the daemon's message changing.
TEST(Compare, HotFieldsNeedNoRestart) {
  const RigConfig old = two_camera_rig();
  RigConfig now = old;
  now.service.log_level = "debug";
  now.inference.score_threshold = 0.5;
  now.service.watchdog_s = 3;
  now.service.metrics_interval_s = 1;
  now.source_file = "/elsewhere.yaml";
  const RigDiff d = compare(old, now);
  EXPECT_FALSE(d.restart_needed());
  EXPECT_FALSE(restart_needed(old, now));
  EXPECT_TRUE(d.changed("service.log_level"));
  EXPECT_TRUE(d.changed("inference.score_threshold"));
  EXPECT_EQ(d.restart_sentence(), "");
  EXPECT_FALSE(compare(old, old).restart_needed());
  EXPECT_TRUE(compare(old, old).changes.empty());
}

// Catches restart fields treated as hot, including the ones the old diff missed (a GigE
// camera's exposure, sync.max_wait_ms, transport.publish_timeout_ms), and the sentence the
// daemon logs (groups once each, in the order the daemon has always used).
TEST(Compare, BakedInFieldsNeedRestart) {
  const RigConfig old = two_camera_rig();
  RigConfig now = old;
  now.cameras[1].source.exposure_us = 1000;
  EXPECT_TRUE(restart_needed(old, now));
  EXPECT_TRUE(compare(old, now).changed("cameras[1].source.exposure_us"));
  now = old;
  std::get<capture::GigeOptions>(now.cameras[1].source.device).address = "10.0.0.3";
  EXPECT_TRUE(compare(old, now).changed("cameras[1].source.address"));
  now.sync.max_wait_ms = 50;
  now.transport.publish_timeout_ms = 9;
  now.name = "other";
  now.cameras[0].calibration.t[2] = 1;
  EXPECT_EQ(compare(old, now).restart_sentence(),
            "changes to cameras/calibration, sync, transport (DDS QoS is fixed when a writer is "
            "created), rig name need a restart");
  now = old;
  now.cameras[0].source.device = capture::V4l2Options{"/dev/video0"};
  EXPECT_TRUE(compare(old, now).changed("cameras[0].source.type"));
  now = old;
  now.cameras.pop_back();
  EXPECT_EQ(compare(old, now).restart_sentence(), "changes to cameras/calibration need a restart");
  now = old;
  now.inference.checkpoint = "/other.pth";
  EXPECT_EQ(compare(old, now).restart_sentence(),
            "changes to inference model/device need a restart");
  // The duplicate-publisher policy is decided when the daemon starts watching discovery.
  now = old;
  now.transport.allow_redundant_publishers = true;
  EXPECT_TRUE(compare(old, now).changed("transport.allow_redundant_publishers"));
  EXPECT_TRUE(restart_needed(old, now));
}

// Catches a tracking setting applied (or ignored) on SIGHUP although the worker builds its tracker
// once: each kind of field (the switch, a top-level option, a sub-map's, the bone list) must ask
// for a restart naming the tracker.
TEST(Compare, TrackingChangesNeedRestart) {
  const RigConfig old = two_camera_rig();
  const char* sentence = "changes to tracking (the tracker is built at start) need a restart";
  RigConfig now = old;
  now.tracking.enabled = false;
  EXPECT_TRUE(compare(old, now).changed("tracking.enabled"));
  EXPECT_EQ(compare(old, now).restart_sentence(), sentence);
  now = old;
  now.tracking.options.gate_mm = 700;
  EXPECT_TRUE(compare(old, now).changed("tracking.gate_mm"));
  EXPECT_EQ(compare(old, now).restart_sentence(), sentence);
  now = old;
  now.tracking.options.kalman.measurement_noise_mm = 10;
  EXPECT_TRUE(compare(old, now).changed("tracking.kalman.measurement_noise_mm"));
  now.tracking.options.one_euro.beta_per_mm = 0.01;
  EXPECT_TRUE(compare(old, now).changed("tracking.one_euro.beta_per_mm"));
  now.tracking.options.bones.pop_back();
  EXPECT_TRUE(compare(old, now).changed("tracking.bones"));
  EXPECT_EQ(compare(old, now).changes.size(), 3u);
  EXPECT_TRUE(compare(old, now).restart_needed());
}

// Catches a hot field that reload applies but does not remember (the next SIGHUP would apply and
// log it again) and a restart field copied as if it were live (its change would never be named).
TEST(Compare, TakeHotCopiesExactlyTheHotFields) {
  RigConfig running;
  RigConfig now;
  now.service.log_level = "debug";
  now.service.watchdog_s = 3;
  now.service.metrics_interval_s = 2;
  now.inference.score_threshold = 0.7;
  now.transport.domain = 9;
  now.sync.tolerance_ms = 1;
  now.service.preview.rate_hz = 5;
  ASSERT_EQ(compare(running, now).changes.size(), 7u);
  take_hot(running, now);
  const RigDiff left = compare(running, now);
  ASSERT_EQ(left.changes.size(), 3u);
  EXPECT_EQ(left.changes[0].field, "sync.tolerance_ms");
  EXPECT_EQ(left.changes[1].field, "transport.domain");
  EXPECT_EQ(left.changes[2].field, "service.preview.rate_hz");
  EXPECT_EQ(running.service.log_level, "debug");
  EXPECT_EQ(running.inference.score_threshold, 0.7);
  EXPECT_EQ(running.transport.domain, 0);
}

}  // namespace
}  // namespace mvpd::config
