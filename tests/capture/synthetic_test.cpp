#include <gtest/gtest.h>

#include <cstring>

#include "capture_util.hpp"
#include "mvpd/capture/ground_truth.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/capture/synthetic.hpp"

namespace {

using namespace mvpd::capture;

std::vector<std::uint8_t> render(const mvpd::capture::RigOptions& rig, int cam,
                                 std::int64_t index) {
  auto scene = std::make_shared<SyntheticScene>(rig.cameras[cam].source.synthetic()->persons,
                                                rig.cameras[cam].source.synthetic()->seed, 30);
  SyntheticSource src("s", cam, rig.cameras[cam], scene);
  EXPECT_TRUE(src.open().ok());
  std::vector<std::uint8_t> out(static_cast<std::size_t>(src.geometry().width) *
                                src.geometry().height * 3);
  src.render(index, out.data());
  return out;
}

// Catches: nondeterminism (uninitialised memory, time or random state in the renderer).
TEST(Synthetic, DeterministicFromSeed) {
  auto rig = capture_test::synthetic_rig(2, 160, 120);
  EXPECT_EQ(render(rig, 0, 17), render(rig, 0, 17));
  EXPECT_NE(render(rig, 0, 17), render(rig, 0, 18)) << "people do not move";
  EXPECT_NE(render(rig, 0, 17), render(rig, 1, 17)) << "cameras see the same image";
  auto other = capture_test::synthetic_rig(2, 160, 120, 30, 3, 8);
  EXPECT_NE(render(rig, 0, 17), render(other, 0, 17)) << "seed ignored";
}

// Catches: ground truth that is not the rendered people: every person's joints must project
// into the image onto non-background pixels in most views, bones have plausible lengths, people
// stand (z up) and walk (positions change).
TEST(Synthetic, GroundTruthMatchesTheRenderedPeople) {
  auto rig = capture_test::synthetic_rig(5, 320, 240);
  SyntheticScene scene(3, 7, 30);
  std::vector<PersonPose> poses, later;
  scene.poses(30, poses);
  scene.poses(60, later);
  ASSERT_EQ(poses.size(), 3u);
  for (std::size_t p = 0; p < poses.size(); ++p) {
    const auto& j = poses[p].joints;
    EXPECT_GT(j[1][2], j[0][2]);  // nose above neck
    EXPECT_GT(j[0][2], j[2][2]);  // neck above mid-hip
    EXPECT_LT(j[8][2], 260.0);    // ankles near the floor (a swinging foot lifts)
    EXPECT_LT(j[14][2], 260.0);
    // Body sizes vary (0.85-1.15 with leg proportions 0.92-1.08 around a 440 mm thigh).
    const double thigh = std::hypot(j[7][0] - j[6][0], j[7][1] - j[6][1], j[7][2] - j[6][2]);
    EXPECT_GT(thigh, 330);
    EXPECT_LT(thigh, 560);
    const double moved =
        std::hypot(later[p].joints[2][0] - j[2][0], later[p].joints[2][1] - j[2][1]);
    EXPECT_GT(moved, 300) << "person " << p << " does not walk";
  }
  int hits = 0, total = 0;
  for (int c = 0; c < 5; ++c) {
    auto scene_ptr = std::make_shared<SyntheticScene>(3, 7, 30);
    SyntheticSource src("s", c, rig.cameras[c], scene_ptr);
    ASSERT_TRUE(src.open().ok());
    std::vector<std::uint8_t> img(320 * 240 * 3), empty(320 * 240 * 3);
    src.render(30, img.data());
    SyntheticScene none(0, 7, 30);
    auto none_ptr = std::make_shared<SyntheticScene>(0, 7, 30);
    SyntheticSource bg("bg", c, rig.cameras[c], none_ptr);
    ASSERT_TRUE(bg.open().ok());
    bg.render(30, empty.data());
    for (const auto& p : poses) {
      for (int k : {0, 2, 6, 12}) {  // torso joints are always inside a drawn capsule
        const auto uv = mvpd::calib::project_point(rig.cameras[c].calibration, p.joints[k]);
        const int u = static_cast<int>(uv[0]), v = static_cast<int>(uv[1]);
        if (u < 0 || v < 0 || u >= 320 || v >= 240) continue;
        ++total;
        const std::size_t off = (static_cast<std::size_t>(v) * 320 + u) * 3;
        if (std::memcmp(&img[off], &empty[off], 3) != 0) ++hits;
      }
    }
  }
  EXPECT_GT(total, 40);
  EXPECT_GE(hits, total * 9 / 10) << "joints project onto the background";
}

// Catches: people who only walk (the demo model then never sees raised arms, crouches or bends)
// and actions that break the body (bone lengths must stay those of the person).
TEST(Synthetic, PeopleActBeyondWalking) {
  SyntheticScene scene(3, 11, 30, PeopleStyle::kActors);
  std::vector<PersonPose> poses, first;
  scene.poses(0, first);
  bool wrist_above_head = false, crouched = false, bent = false;
  for (std::int64_t f = 0; f < 30 * 40; f += 3) {
    scene.poses(f, poses);
    for (std::size_t p = 0; p < poses.size(); ++p) {
      const auto& j = poses[p].joints;
      wrist_above_head |= j[5][2] > j[1][2] + 100 || j[11][2] > j[1][2] + 100;
      crouched |= j[2][2] < first[p].joints[2][2] - 200;
      // Bending: the neck ahead of the hips by more than 30 cm.
      bent |= std::hypot(j[0][0] - j[2][0], j[0][1] - j[2][1]) > 300;
      auto bone = [&](const auto& q, int a, int b) {
        return std::hypot(q[a][0] - q[b][0], q[a][1] - q[b][1], q[a][2] - q[b][2]);
      };
      for (auto [a, b] : {std::pair{3, 4}, {4, 5}, {6, 7}, {7, 8}, {0, 2}}) {
        EXPECT_NEAR(bone(j, a, b), bone(first[p].joints, a, b), 1.0)
            << "person " << p << " bone " << a << "-" << b << " at frame " << f;
      }
    }
  }
  EXPECT_TRUE(wrist_above_head);
  EXPECT_TRUE(crouched);
  EXPECT_TRUE(bent);
}

// Catches: the actors' changes leaking into the walkers (scene `people`, what the shipped demo
// model knows): walkers keep their hip height (up to the gait's bob) and standard proportions.
TEST(Synthetic, WalkersOnlyWalk) {
  SyntheticScene scene(3, 11, 30);
  std::vector<PersonPose> poses, first;
  scene.poses(0, first);
  for (std::int64_t f = 0; f < 30 * 40; f += 7) {
    scene.poses(f, poses);
    for (std::size_t p = 0; p < poses.size(); ++p) {
      const auto& j = poses[p].joints;
      EXPECT_NEAR(j[2][2], first[p].joints[2][2], 16) << "person " << p << " frame " << f;
      const double scale = (j[0][2] - j[2][2]) / 550;  // torso 550 mm at scale 1
      EXPECT_GE(scale, 0.9 - 1e-9);
      EXPECT_LE(scale, 1.1 + 1e-9);
      const double thigh = std::hypot(j[7][0] - j[6][0], j[7][1] - j[6][1], j[7][2] - j[6][2]);
      EXPECT_NEAR(thigh, 440 * scale, 1e-6);
      EXPECT_EQ(poses[p].look, 0u);
    }
  }
}

// Catches: body parts that look alike (one colour per person): the left and right forearms and
// shins must render in different colours, so a network can tell the sides apart.
TEST(Synthetic, LeftAndRightLimbsLookDifferent) {
  auto rig = capture_test::synthetic_rig(1, 640, 480);
  auto scene = std::make_shared<SyntheticScene>(1, 5, 30, PeopleStyle::kActors);
  SyntheticSource src("s", 0, rig.cameras[0], scene);
  ASSERT_TRUE(src.open().ok());
  std::vector<std::uint8_t> img(640 * 480 * 3);
  int seen = 0, differ = 0;
  for (std::int64_t f = 0; f < 300; f += 10) {
    std::vector<PersonPose> poses;
    scene->poses(f, poses);
    src.render(f, img.data());
    auto colour_at_mid = [&](int a, int b) -> std::array<int, 4> {
      const auto& j = poses[0].joints;
      const mvpd::calib::Vec3 mid = {(j[a][0] + j[b][0]) / 2, (j[a][1] + j[b][1]) / 2,
                                     (j[a][2] + j[b][2]) / 2};
      const auto uv = mvpd::calib::project_point(rig.cameras[0].calibration, mid);
      const int u = static_cast<int>(uv[0]), v = static_cast<int>(uv[1]);
      if (u < 0 || v < 0 || u >= 640 || v >= 480) return {0, 0, 0, 0};
      const std::size_t off = (static_cast<std::size_t>(v) * 640 + u) * 3;
      return {1, img[off], img[off + 1], img[off + 2]};
    };
    const auto left = colour_at_mid(4, 5), right = colour_at_mid(10, 11);
    const auto lshin = colour_at_mid(7, 8), rshin = colour_at_mid(13, 14);
    if (!left[0] || !right[0] || !lshin[0] || !rshin[0]) continue;
    ++seen;
    // A limb may be hidden behind the body (its pixel is another part's), so most, not all.
    if (left != right && lshin != rshin) ++differ;
  }
  EXPECT_GE(seen, 5);
  EXPECT_GE(differ, seen * 8 / 10) << "left and right limbs render alike";
}

// Catches: frame sets without a scene index, or a ground truth (looked up by the consumer from
// the rig) of another instant than the pixels.
TEST(Synthetic, EverySetCarriesTheSceneIndexOfItsGroundTruth) {
  auto rig = capture_test::synthetic_rig(3, 64, 48);
  rig.sync.ring_policy = mvpd::capture::RingPolicy::kBlockProducer;
  auto gt = make_ground_truth(rig);
  ASSERT_TRUE(gt.ok()) << gt.error().message;
  ASSERT_NE(*gt, nullptr);
  auto p = CapturePipeline::create(rig);
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_TRUE((*p)->start().ok());
  SyntheticScene scene(3, 7, 30);
  FrameSet set;
  std::vector<PersonPose> persons;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE((*p)->pop(set, 2000));
    ASSERT_GE(set.scene_index, 0);
    for (const auto& f : set.frames) EXPECT_EQ(f.scene_index, set.scene_index);
    ASSERT_TRUE((*gt)->poses(set.scene_index, persons));
    ASSERT_EQ(persons.size(), 3u);
    std::vector<PersonPose> expect;
    scene.poses(set.scene_index, expect);
    EXPECT_EQ(expect[1].joints[5], persons[1].joints[5]);
    EXPECT_EQ(set.skew_ns, 0);
  }
  (*p)->stop();
  // Cameras of different scenes have no one ground truth.
  rig.cameras[1].source.device = SyntheticOptions{2, 99};
  auto none = make_ground_truth(rig);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(*none, nullptr);
}

// Catches: recordings of the actors scene (the next demo model's data) written without ground
// truth, or a ground truth of walkers for actors (same seed, other poses), or one for a rig whose
// cameras mix the two scenes or show a ChArUco board.
TEST(Synthetic, ActorsHaveTheirOwnGroundTruth) {
  auto rig = capture_test::synthetic_rig(3, 64, 48);
  for (auto& c : rig.cameras) {
    c.source.device = SyntheticOptions{3, 7, mvpd::capture::SyntheticSceneKind::kActors};
  }
  auto gt = make_ground_truth(rig);
  ASSERT_TRUE(gt.ok()) << gt.error().message;
  ASSERT_NE(*gt, nullptr);
  SyntheticScene actors(3, 7, 30, PeopleStyle::kActors), walkers(3, 7, 30);
  std::vector<PersonPose> got, expect, walking;
  // From the start to 6.7 s in (30 fps): across the actors' action cycles of 2.5-5 s.
  for (std::int64_t index : {0, 45, 90, 200}) {
    ASSERT_TRUE((*gt)->poses(index, got));
    actors.poses(index, expect);
    walkers.poses(index, walking);
    ASSERT_EQ(got.size(), 3u);
    for (std::size_t p = 0; p < 3; ++p) {
      EXPECT_EQ(got[p].joints, expect[p].joints) << "set " << index << ", person " << p;
      EXPECT_NE(got[p].joints, walking[p].joints) << "set " << index << ", person " << p;
    }
  }
  rig.cameras[1].source.device = SyntheticOptions{3, 7};  // walkers on one camera
  auto mixed = make_ground_truth(rig);
  ASSERT_TRUE(mixed.ok());
  EXPECT_EQ(*mixed, nullptr);
  for (auto& c : rig.cameras) {
    c.source.device = SyntheticOptions{3, 7, mvpd::capture::SyntheticSceneKind::kCharuco};
  }
  auto board = make_ground_truth(rig);
  ASSERT_TRUE(board.ok());
  EXPECT_EQ(*board, nullptr);
}

// Catches: an image size that is not the calibrated one being accepted silently.
TEST(Synthetic, BadSizeIsRejected) {
  auto rig = capture_test::synthetic_rig(1, 64, 48);
  rig.cameras[0].source.width = -5;
  rig.cameras[0].calibration.width = 0;
  auto scene = std::make_shared<SyntheticScene>(1, 1, 30);
  SyntheticSource src("s", 0, rig.cameras[0], scene);
  auto s = src.open();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, mvpd::ErrorCode::kInvalidInput);
}

}  // namespace
