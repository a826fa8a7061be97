#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "capture_util.hpp"
#include "mvpd/appearance/describer.hpp"
#include "mvpd/capture/synthetic.hpp"

namespace {

using mvpd::appearance::Describer;
using mvpd::appearance::DescriberOptions;
namespace capture = mvpd::capture;

// The Panoptic skeleton's 14 bones (the tracker's `bones: skeleton`).
const std::vector<std::pair<int, int>> kBones = {{0, 1}, {0, 2},  {0, 3},   {3, 4},  {4, 5},
                                                 {0, 9}, {9, 10}, {10, 11}, {2, 6},  {2, 12},
                                                 {6, 7}, {7, 8},  {12, 13}, {13, 14}};

Describer make(std::vector<mvpd::calib::Camera> cameras) {
  DescriberOptions o;
  o.bones = kBones;
  auto d = Describer::create(o, std::move(cameras));
  EXPECT_TRUE(d.ok()) << (d.ok() ? "" : d.error().message);
  return std::move(d).value();
}

// The median, over bones seen in both, of the colour distance (the tracker's measure).
double distance(const float* a, const float* b, int dims) {
  std::vector<double> d;
  for (int i = 0; i < dims; i += 3) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
    d.push_back(std::hypot(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2]));
  }
  if (d.empty()) return NAN;
  std::sort(d.begin(), d.end());
  return d.size() % 2 ? d[d.size() / 2] : 0.5 * (d[d.size() / 2 - 1] + d[d.size() / 2]);
}

struct Rendered {
  std::vector<cv::Mat> views;
  std::vector<float> joints;  // persons x 15 x 3
  std::size_t persons = 0;
};

// The synthetic scene (walkers, one colour each) in a ring of cameras at frame `index`, with
// its ground-truth poses as the detections.
Rendered render(const mvpd::capture::RigOptions& rig, std::int64_t index,
                const std::vector<capture::PersonPose>* poses_override = nullptr) {
  const auto& syn = *rig.cameras[0].source.synthetic();
  auto scene = std::make_shared<capture::SyntheticScene>(syn.persons, syn.seed, 30);
  std::vector<capture::PersonPose> poses;
  if (poses_override) {
    poses = *poses_override;
  } else {
    scene->poses(index, poses);
  }
  Rendered r;
  for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
    capture::SyntheticSource src("s", static_cast<int>(c), rig.cameras[c], scene);
    EXPECT_TRUE(src.open().ok());
    cv::Mat img(src.geometry().height, src.geometry().width, CV_8UC3);
    src.render_poses(poses, img.data);
    r.views.push_back(img);
  }
  for (const auto& p : poses)
    for (const auto& j : p.joints)
      for (double v : j) r.joints.push_back(static_cast<float>(v));
  r.persons = poses.size();
  return r;
}

std::vector<mvpd::calib::Camera> cameras(const mvpd::capture::RigOptions& rig) {
  std::vector<mvpd::calib::Camera> out;
  for (const auto& c : rig.cameras) out.push_back(c.calibration);
  return out;
}

// Catches: a descriptor that does not tell people in differently coloured clothes apart, or
// that changes with the frame for one person (sampling off the body, views mixed up, no
// occlusion handling as people pass each other): over 20 frames of three walkers, every person
// stays within 0.15 of their own first descriptor, and is further than 0.3 from the others'.
TEST(Describer, SeparatesPeopleAndStaysSteadyOverFrames) {
  const auto rig = capture_test::synthetic_rig(5, 320, 240, 30, 3, 11);
  Describer d = make(cameras(rig));
  ASSERT_EQ(d.dims(), 42);
  std::vector<float> first, now;
  const Rendered r0 = render(rig, 0);
  d.describe(r0.views, r0.joints.data(), nullptr, r0.persons, first);
  ASSERT_EQ(first.size(), 3u * 42u);
  for (int k = 1; k <= 20; ++k) {
    const Rendered r = render(rig, 6 * k);
    d.describe(r.views, r.joints.data(), nullptr, r.persons, now);
    for (int p = 0; p < 3; ++p) {
      const double own = distance(&now[p * 42], &first[p * 42], 42);
      EXPECT_LT(own, 0.15) << "person " << p << " at frame " << 6 * k;
      for (int q = 0; q < 3; ++q) {
        if (q == p) continue;
        EXPECT_GT(distance(&now[p * 42], &first[q * 42], 42), 0.3)
            << "person " << p << " looks like " << q << " at frame " << 6 * k;
      }
    }
  }
}

// Two cameras looking along +y and along -x at the origin from 4 m, 400 x 300 px.
std::vector<mvpd::calib::Camera> two_cameras() {
  std::vector<mvpd::calib::Camera> cams(2);
  for (auto& c : cams) {
    c.width = 400;
    c.height = 300;
    c.K = {{{400, 0, 200}, {0, 400, 150}, {0, 0, 1}}};
  }
  // Camera 0 at (0, -4000, 1000), looking +y: x_cam = X, y_cam = -(Z - 1000), z_cam = Y + 4000.
  cams[0].R = {{{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}};
  cams[0].t = {0, 1000, 4000};
  // Camera 1 at (4000, 0, 1000), looking -x: x_cam = Y, y_cam = -(Z - 1000), z_cam = -X + 4000.
  cams[1].R = {{{0, 1, 0}, {0, 0, -1}, {-1, 0, 0}}};
  cams[1].t = {0, 1000, 4000};
  return cams;
}

// A standing 15-joint skeleton at (x, y), facing any way (the describer does not care).
void stand(std::vector<float>& joints, double x, double y) {
  const double z[15] = {1500, 1650, 1000, 1450, 1200, 1000, 1000, 550,
                        100,  1450, 1200, 1000, 1000, 550,  100};
  const double dx[15] = {0, 0, 0, -180, -200, -210, -100, -100, -100, 180, 200, 210, 100, 100, 100};
  for (int j = 0; j < 15; ++j) {
    joints.push_back(static_cast<float>(x + dx[j]));
    joints.push_back(static_cast<float>(y));
    joints.push_back(static_cast<float>(z[j]));
  }
}

// Catches: colour sampled from a nearer person who covers this one (the front person's clothes
// would be averaged into the back person's descriptor and make the two look alike). Camera 0
// sees only the front person's colour (red, everywhere in its image) where the back person
// stands; camera 1 sees the back person in blue. The back person's descriptor must be blue:
// camera 0's red is hidden by the front person and must not count.
TEST(Describer, IgnoresViewsWhereANearerPersonCoversTheBone) {
  Describer d = make(two_cameras());
  std::vector<cv::Mat> views = {cv::Mat(300, 400, CV_8UC3, cv::Scalar(0, 0, 255)),   // red
                                cv::Mat(300, 400, CV_8UC3, cv::Scalar(255, 0, 0))};  // blue
  std::vector<float> joints;
  stand(joints, 0, 0);      // person 0: the back one
  stand(joints, 0, -1500);  // person 1: 1.5 m nearer camera 0, on its line of sight
  std::vector<float> out;
  d.describe(views, joints.data(), nullptr, 2, out);
  int bones_seen = 0;
  for (int b = 0; b < 14; ++b) {
    const float* c = &out[b * 3];
    if (!std::isfinite(c[0])) continue;
    ++bones_seen;
    EXPECT_NEAR(c[0], 1.0, 0.02) << "bone " << b << ": blue";
    EXPECT_NEAR(c[2], 0.0, 0.02) << "bone " << b << ": red leaked in from the covered view";
  }
  EXPECT_GE(bones_seen, 12);
  // Alone, the back person is seen by both cameras: the median of red and blue.
  d.describe(views, joints.data(), nullptr, 1, out);
  EXPECT_NEAR(out[3 * 1 + 0], 0.5, 0.02);
  EXPECT_NEAR(out[3 * 1 + 2], 0.5, 0.02);
}

// Catches: the network's duplicates of one person hiding each other (a duplicate a little
// nearer the camera would blank its twin's views): two detections 100 mm apart see their colour.
TEST(Describer, DuplicatesOfOnePersonDoNotHideEachOther) {
  Describer d = make(two_cameras());
  std::vector<cv::Mat> views = {cv::Mat(300, 400, CV_8UC3, cv::Scalar(0, 200, 0)),
                                cv::Mat(300, 400, CV_8UC3, cv::Scalar(0, 200, 0))};
  std::vector<float> joints;
  stand(joints, 0, 0);
  stand(joints, 0, -100);
  std::vector<float> out;
  d.describe(views, joints.data(), nullptr, 2, out);
  for (int p = 0; p < 2; ++p)
    for (int b = 0; b < 14; ++b) EXPECT_NEAR(out[(p * 14 + b) * 3 + 1], 200 / 255.0, 0.01);
}

// Catches: crashes or garbage on unusable input: a view of the wrong type or size is skipped, a
// joint that is NaN or unconfident leaves its bones unseen (NaN), no persons gives nothing, a
// person outside every image is unseen.
TEST(Describer, UnusableInputLeavesBonesUnseen) {
  Describer d = make(two_cameras());
  std::vector<float> joints;
  stand(joints, 0, 0);
  std::vector<float> out;
  // Wrong type (gray) and wrong size: nothing seen.
  std::vector<cv::Mat> bad = {cv::Mat(300, 400, CV_8UC1, cv::Scalar(9)),
                              cv::Mat(30, 40, CV_8UC3, cv::Scalar(9, 9, 9))};
  d.describe(bad, joints.data(), nullptr, 1, out);
  ASSERT_EQ(out.size(), 42u);
  for (float v : out) EXPECT_TRUE(std::isnan(v));
  // Fewer views than cameras, and an empty one.
  d.describe({cv::Mat()}, joints.data(), nullptr, 1, out);
  for (float v : out) EXPECT_TRUE(std::isnan(v));
  // A NaN joint (the nose) and an unconfident one (left wrist): their bones are unseen.
  std::vector<cv::Mat> views = {cv::Mat(300, 400, CV_8UC3, cv::Scalar(10, 20, 30)),
                                cv::Mat(300, 400, CV_8UC3, cv::Scalar(10, 20, 30))};
  joints[1 * 3] = NAN;
  std::vector<float> conf(15, 1.0f);
  conf[5] = 0.01f;
  d.describe(views, joints.data(), conf.data(), 1, out);
  EXPECT_TRUE(std::isnan(out[0 * 3])) << "bone 0-1 (nose NaN)";
  EXPECT_TRUE(std::isnan(out[4 * 3])) << "bone 4-5 (wrist unconfident)";
  EXPECT_NEAR(out[1 * 3 + 2], 30 / 255.0, 1e-3) << "bone 0-2 is seen";
  // No persons.
  d.describe(views, nullptr, nullptr, 0, out);
  EXPECT_TRUE(out.empty());
  // A person far outside both images (and behind camera 1).
  joints.clear();
  stand(joints, 90000, 0);
  d.describe(views, joints.data(), nullptr, 1, out);
  for (float v : out) EXPECT_TRUE(std::isnan(v));
}

// Catches: options that would index out of range or divide by zero accepted by create().
TEST(Describer, CreateRefusesBadOptions) {
  DescriberOptions o;
  o.bones = {{0, 15}};
  EXPECT_FALSE(Describer::create(o, two_cameras()).ok());
  o.bones = {{3, 3}};
  EXPECT_FALSE(Describer::create(o, two_cameras()).ok());
  o.bones = {};
  EXPECT_FALSE(Describer::create(o, two_cameras()).ok());
  o.bones = kBones;
  EXPECT_FALSE(Describer::create(o, {}).ok());
  o.patch_fraction = 0;
  EXPECT_FALSE(Describer::create(o, two_cameras()).ok());
  o.patch_fraction = 0.35;
  o.occluder_radius_mm = NAN;
  EXPECT_FALSE(Describer::create(o, two_cameras()).ok());
  o.occluder_radius_mm = 110;
  const auto ok = Describer::create(o, two_cameras());
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok->dims(), 42);
}

}  // namespace
