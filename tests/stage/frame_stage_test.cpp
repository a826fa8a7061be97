// The frame stage (mvpd::stage) on the demo model and rig with blank views: what the daemon's
// worker and `mvpctl predict` both rely on. In-process, no DDS.
#include "mvpd/stage/frame_stage.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/stage/setup.hpp"

namespace mvpd::stage {
namespace {

const std::string kDemo = std::string(MVPD_SOURCE_DIR) + "/config/examples/demo.yaml";

config::RigConfig demo_rig() {
  Diagnostics diagnostics;
  auto rig = config::load_rig_config(kDemo, diagnostics);
  EXPECT_TRUE(rig.ok()) << (rig.ok() ? "" : rig.error().message);
  config::RigConfig r = std::move(rig).value();
  r.inference.threads = 1;
  return r;
}

std::vector<cv::Mat> blank_views(const config::RigConfig& rig) {
  std::vector<cv::Mat> views;
  for (const auto& c : rig.cameras)
    views.emplace_back(c.calibration.height, c.calibration.width, CV_8UC3, cv::Scalar(40, 80, 120));
  return views;
}

// Without tracker and describer the stage is the pipeline alone: persons, no descriptors, no
// tracks. A bad frame set is the pipeline's error and leaves no persons. Catches a stage that
// tracks or describes with parts it was not given, or keeps a failed run's persons.
TEST(FrameStage, PipelineAloneNeitherTracksNorDescribes) {
  const config::RigConfig rig = demo_rig();
  auto pipeline = make_inference_pipeline(rig, nullptr);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  FrameStage stage(**pipeline, std::nullopt, std::nullopt);
  ASSERT_TRUE(stage.infer(blank_views(rig), 0.0).ok());
  EXPECT_GT(stage.persons().size(), 0);  // score > 0: every query
  EXPECT_FALSE(stage.described());
  EXPECT_EQ(stage.descriptor(0), nullptr);
  EXPECT_FALSE(stage.has_tracker());
  EXPECT_EQ(stage.track(0), nullptr);
  std::vector<cv::Mat> too_few = blank_views(rig);
  too_few.pop_back();
  auto bad = stage.infer(too_few, 0.0);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidInput) << bad.error().message;
  EXPECT_TRUE(stage.persons().empty());
}

// With the rig's tracker and describer, the stage's tracks are exactly what the same tracker
// makes of the same persons (and descriptors) given as Detection records, frame after frame.
// Catches the in-place DetectionBatch reading the wrong persons' joints or scores. (Blank views
// give uniform colours, so a descriptor that never reached the tracker would go unnoticed here.)
TEST(FrameStage, TracksWhatTheTrackerMakesOfTheSamePersons) {
  config::RigConfig rig = demo_rig();
  ASSERT_TRUE(rig.tracking.enabled);
  // Blank views give the untrained-looking joint confidences of an empty scene: let every joint
  // count, so that the tracker has persons to track.
  rig.tracking.options.joint_confidence_threshold = 0.0f;
  ASSERT_TRUE(rig.tracking.options.appearance.enabled);
  auto pipeline = make_inference_pipeline(rig, nullptr);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  auto tracker = tracking::Tracker::create(rig.tracking.options);
  ASSERT_TRUE(tracker.ok()) << tracker.error().message;
  auto describer = make_describer(rig);
  ASSERT_TRUE(describer.ok()) << describer.error().message;
  const int dims = describer->dims();
  FrameStage stage(**pipeline, std::move(tracker).value(), std::move(describer).value());
  auto reference = tracking::Tracker::create(rig.tracking.options);
  ASSERT_TRUE(reference.ok());
  const std::vector<cv::Mat> views = blank_views(rig);
  std::size_t persons_seen = 0, tracks_seen = 0;
  for (int k = 0; k < 4; ++k) {
    const std::int64_t stamp = k * 100'000'000LL;
    ASSERT_TRUE(stage.infer(views, 0.0).ok());
    ASSERT_TRUE(stage.described());
    ASSERT_EQ(stage.descriptor_dims(), dims);
    const inference::PoseBatch& persons = stage.persons();
    std::vector<tracking::Detection> detections;
    for (int p = 0; p < persons.size(); ++p) {
      tracking::Detection d;
      d.score = persons.score(p);
      const int joints = persons.joints_per_person();
      for (int j = 0; j < joints; ++j) {
        const float* xyz = persons.joints_mm(p) + 3 * j;
        d.joints_mm.push_back({xyz[0], xyz[1], xyz[2]});
        d.joint_confidence.push_back(persons.joint_scores(p)[j]);
      }
      d.appearance.assign(stage.descriptor(p), stage.descriptor(p) + dims);
      detections.push_back(std::move(d));
    }
    const std::vector<tracking::TrackedPerson> expected = reference->update(detections, stamp);
    const std::vector<tracking::TrackedPerson>* tracks = stage.track(stamp);
    ASSERT_NE(tracks, nullptr);
    persons_seen += static_cast<std::size_t>(persons.size());
    tracks_seen += tracks->size();
    ASSERT_EQ(tracks->size(), expected.size()) << "frame " << k;
    for (std::size_t t = 0; t < expected.size(); ++t) {
      EXPECT_EQ((*tracks)[t].id, expected[t].id);
      EXPECT_EQ((*tracks)[t].detection, expected[t].detection);
      EXPECT_EQ((*tracks)[t].score, expected[t].score);
      ASSERT_EQ((*tracks)[t].joints_mm.size(), expected[t].joints_mm.size());
      EXPECT_EQ(std::memcmp((*tracks)[t].joints_mm.data(), expected[t].joints_mm.data(),
                            expected[t].joints_mm.size() * sizeof(tracking::Joint3)),
                0)
          << "frame " << k << " track " << t;
    }
  }
  EXPECT_EQ(stage.tracker().stats().frames, 4u);
  EXPECT_GT(persons_seen, 0u);  // score > 0: every query, so the comparison is not vacuous
  const tracking::TrackerStats& st = stage.tracker().stats();
  EXPECT_GT(tracks_seen, 0u) << "detections " << st.detections << " ignored "
                             << st.ignored_detections << " created " << st.tracks_created
                             << " confirmed " << st.tracks_confirmed << " nms "
                             << st.duplicates_suppressed << " refused " << st.appearance_refused;
}

}  // namespace
}  // namespace mvpd::stage
