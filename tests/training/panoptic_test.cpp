// The CMU Panoptic sample source (mvpd::training::PanopticSamples) and `mvpctl train --panoptic`
// on a tiny Panoptic-layout tree written by the test itself: the frames it indexes (interval,
// frames without people or images), the joint conversion (cm -> mm, the axis change), the joint
// visibility, the view order, and one sentence naming the file for each kind of bad input.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mvpd/calibration/import.hpp"
#include "mvpd/training/panoptic_source.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using mvpd::training::PanopticSamples;

namespace {

constexpr int kWidth = 160, kHeight = 120;

// Camera names in the order the calibration file lists them, plus one VGA camera the source
// must ignore. The file order differs from the authors' list (00_12, 00_06, 00_23, ...) on
// purpose.
const std::vector<std::string> kFileCameras{"00_23", "00_12", "00_03", "00_06"};

// Grey level of camera c's image of frame f (distinct per camera and frame; JPEG keeps a flat
// image within a level or two).
int grey(const std::string& cam, int frame) {
  for (std::size_t c = 0; c < kFileCameras.size(); ++c)
    if (kFileCameras[c] == cam) return 40 + 45 * static_cast<int>(c) + 5 * frame;
  return 0;
}

std::string frame8(int f) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08d", f);
  return buf;
}

void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A camera on a ring around (0, 0, 1000) mm in MvP's z-up world, written in Panoptic's
// convention (y-down world: R_panoptic = R_mvp · Mᵀ, t in cm) so that the importer's R·M, t·10
// gives it back.
json panoptic_camera(const std::string& name, double angle_deg, double focal) {
  const double a = angle_deg * M_PI / 180.0;
  const cv::Vec3d c(3500 * std::cos(a), 3500 * std::sin(a), 1600), target(0, 0, 1000);
  const cv::Vec3d f = cv::normalize(target - c);
  const cv::Vec3d r = cv::normalize(f.cross(cv::Vec3d(0, 0, 1)));
  const cv::Vec3d d = f.cross(r);
  const cv::Matx33d r_mvp(r[0], r[1], r[2], d[0], d[1], d[2], f[0], f[1], f[2]);
  const cv::Vec3d t_mvp = -(r_mvp * c);
  const cv::Matx33d m(1, 0, 0, 0, 0, -1, 0, 1, 0);
  const cv::Matx33d r_pan = r_mvp * m.t();
  json cam;
  cam["name"] = name;
  cam["type"] = name.rfind("00_", 0) == 0 ? "hd" : "vga";
  cam["panel"] = std::stoi(name.substr(0, 2));
  cam["node"] = std::stoi(name.substr(3));
  cam["resolution"] = {kWidth, kHeight};
  cam["K"] = {{focal, 0.0, kWidth / 2.0 + 1.5}, {0.0, focal, kHeight / 2.0 - 2.0}, {0.0, 0.0, 1.0}};
  cam["distCoef"] = {-0.01, 0.002, 0.0001, -0.0002, 0.0};
  cam["R"] = json::array();
  for (int i = 0; i < 3; ++i) cam["R"].push_back({r_pan(i, 0), r_pan(i, 1), r_pan(i, 2)});
  cam["t"] = {{t_mvp[0] / 10.0}, {t_mvp[1] / 10.0}, {t_mvp[2] / 10.0}};
  return cam;
}

json calibration(double focal_scale = 1.0) {
  json doc;
  doc["calibDataSource"] = "mvpd panoptic_test";
  doc["cameras"] = json::array();
  doc["cameras"].push_back(panoptic_camera("01_01", 10, 120));  // a VGA camera, never chosen
  for (std::size_t c = 0; c < kFileCameras.size(); ++c)
    doc["cameras"].push_back(
        panoptic_camera(kFileCameras[c], 90.0 * static_cast<double>(c) + 20, 140 * focal_scale));
  return doc;
}

// A standing person in Panoptic coordinates (cm, y down: head at y = -170), 19 joints with
// confidence 0.9; `x0`, `z0` place it on the floor.
std::vector<double> body(double x0, double z0) {
  std::vector<double> v;
  for (int j = 0; j < 19; ++j) {
    v.push_back(x0 + 4.0 * (j % 5) - 8.0);
    v.push_back(-170.0 + 9.0 * j);
    v.push_back(z0 + 3.0 * (j % 3));
    v.push_back(0.9);
  }
  return v;
}

json bodies_json(const std::vector<std::vector<double>>& bodies) {
  json doc;
  doc["version"] = 0.7;
  doc["univTime"] = 1234.5;
  doc["fpsType"] = "hd_29_97";
  doc["bodies"] = json::array();
  for (std::size_t b = 0; b < bodies.size(); ++b)
    doc["bodies"].push_back({{"id", b}, {"joints19", bodies[b]}});
  return doc;
}

// Frame 0's first body: the hand-checked joints. Joint 4 at (12.5, -150, 30.25) cm is
// (125, 302.5, 1500) mm in MvP's world ((x, y, z) -> (x, z, -y) × 10). Confidences: joint 0 is
// exactly 0.1 (not visible: the authors test > 0.1), joint 1 just above, joint 3 is Panoptic's
// -1 (missing); joints 15..18 (not kept) hold huge values.
std::vector<double> checked_body() {
  std::vector<double> v = body(-20, 10);
  v[4 * 4 + 0] = 12.5;
  v[4 * 4 + 1] = -150.0;
  v[4 * 4 + 2] = 30.25;
  v[0 * 4 + 3] = 0.1;
  v[1 * 4 + 3] = 0.1001;
  v[3 * 4 + 3] = -1.0;
  for (int j = 15; j < 19; ++j) v[4 * j] = 1e6;
  return v;
}

// The tree: sequence `seq` with pose files for frames 0..4 and images for every camera except
// where noted:
//   frame 0: the checked body + a body whose root (joint 2) has confidence 0.05 (dropped)
//   frame 1: two bodies
//   frame 2: no bodies (skipped: no people)
//   frame 3: one body, but camera 00_06 has no image (skipped: missing image)
//   frame 4: one body
// plus a hidden `.body3DScene_x.json` and a `notes.txt` that are not pose files.
fs::path make_tree(const std::string& name, const std::string& seq = "seqA",
                   double focal_scale = 1.0) {
  const fs::path root = fs::path(MVPD_BINARY_DIR) / "tests" / "training" / "panoptic" / name;
  if (seq == "seqA") fs::remove_all(root);
  const fs::path dir = root / seq;
  write_text(dir / ("calibration_" + seq + ".json"), calibration(focal_scale).dump(1));
  std::vector<double> no_root = body(60, -40);
  no_root[2 * 4 + 3] = 0.05;
  const std::vector<std::vector<std::vector<double>>> frames{
      {checked_body(), no_root}, {body(-30, 20), body(50, -10)}, {}, {body(0, 0)}, {body(10, 5)}};
  for (int f = 0; f < static_cast<int>(frames.size()); ++f) {
    write_text(dir / "hdPose3d_stage1_coco19" / ("body3DScene_" + frame8(f) + ".json"),
               bodies_json(frames[f]).dump());
    for (const auto& cam : kFileCameras) {
      if (f == 3 && cam == "00_06") continue;
      const fs::path img = dir / "hdImgs" / cam / (cam + "_" + frame8(f) + ".jpg");
      fs::create_directories(img.parent_path());
      cv::imwrite(img.string(), cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar::all(grey(cam, f))));
    }
  }
  write_text(dir / "hdPose3d_stage1_coco19" / ".body3DScene_x.json", "{not json");
  write_text(dir / "hdPose3d_stage1_coco19" / "notes.txt", "not a pose file");
  return root;
}

const std::vector<std::string> kCams{"00_12", "00_03", "00_06"};  // not the file's order

// Catches: frames indexed when they lack people or an image, the interval applied after the
// skipping instead of over the sorted pose files (the authors' i % interval), hidden or non-json
// files read as pose files, a wrong count of skipped frames.
TEST(PanopticSource, IndexesFramesWithPeopleAndEveryImage) {
  const fs::path root = make_tree("index");
  struct Case {
    int interval;
    std::int64_t frames, without_people, missing;
    std::vector<int> pose_frames;
  };
  for (const Case& c : {Case{1, 3, 1, 1, {0, 1, 4}}, Case{2, 2, 1, 0, {0, 4}},
                        Case{3, 1, 0, 1, {0}}, Case{4, 2, 0, 0, {0, 4}}}) {
    SCOPED_TRACE("interval " + std::to_string(c.interval));
    auto src = PanopticSamples::create(root.string(), {"seqA"}, kCams, c.interval);
    ASSERT_TRUE(src.ok()) << src.error().message;
    EXPECT_EQ((*src)->size(), c.frames);
    EXPECT_EQ((*src)->frames_without_people(), c.without_people);
    EXPECT_EQ((*src)->frames_missing_images(), c.missing);
    for (std::size_t i = 0; i < c.pose_frames.size(); ++i)
      EXPECT_EQ(fs::path((*src)->pose_file(static_cast<std::int64_t>(i))).filename().string(),
                "body3DScene_" + frame8(c.pose_frames[i]) + ".json");
  }
}

// Catches: a wrong axis change or unit (cm not scaled, y not negated into z, x/z swapped), joints
// beyond num_joints kept, a body with an invisible root kept, visibility threshold off by the
// boundary (>= 0.1 instead of > 0.1) or confidence ignored.
TEST(PanopticSource, ConvertsJointsAndVisibilityAsTheAuthors) {
  const fs::path root = make_tree("joints");
  auto src = PanopticSamples::create(root.string(), {"seqA"}, kCams, 1);
  ASSERT_TRUE(src.ok()) << src.error().message;
  auto s = (*src)->sample(0);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_EQ(s->persons_mm.size(), 1u);  // the body without a visible root is dropped
  ASSERT_EQ(s->persons_mm[0].size(), 15u);
  EXPECT_EQ(s->persons_mm[0][4][0], 125.0f);
  EXPECT_EQ(s->persons_mm[0][4][1], 302.5f);
  EXPECT_EQ(s->persons_mm[0][4][2], 1500.0f);
  // Joint 2 of the standard body: Panoptic (-20 + 8 - 8, -170 + 18, 10 + 6) cm.
  EXPECT_EQ(s->persons_mm[0][2][0], -200.0f);
  EXPECT_EQ(s->persons_mm[0][2][1], 160.0f);
  EXPECT_EQ(s->persons_mm[0][2][2], 1520.0f);
  ASSERT_EQ(s->vis.size(), 1u);
  ASSERT_EQ(s->vis[0].size(), 15u);
  EXPECT_EQ(s->vis[0][0], 0.0f);  // confidence 0.1
  EXPECT_EQ(s->vis[0][1], 1.0f);  // 0.1001
  EXPECT_EQ(s->vis[0][3], 0.0f);  // -1
  for (int j : {2, 4, 5, 14}) EXPECT_EQ(s->vis[0][j], 1.0f) << j;
  auto s1 = (*src)->sample(1);
  ASSERT_TRUE(s1.ok());
  EXPECT_EQ(s1->persons_mm.size(), 2u);
  EXPECT_EQ(s1->vis.size(), 2u);
  // Fewer joints kept when asked (the first num_joints of joints19).
  auto src13 = PanopticSamples::create(root.string(), {"seqA"}, kCams, 1, 13);
  ASSERT_TRUE(src13.ok()) << src13.error().message;
  auto s13 = (*src13)->sample(0);
  ASSERT_TRUE(s13.ok());
  EXPECT_EQ(s13->persons_mm[0].size(), 13u);
}

// Catches: images in the calibration file's order (or any fixed order) instead of the chosen
// cameras', another frame's image, cameras imported in a different order than the images, BGR
// not 8-bit 3-channel at the raw size, sample(i) not periodic in the frame count.
TEST(PanopticSource, ImagesFollowTheChosenCameras) {
  const fs::path root = make_tree("order");
  auto src = PanopticSamples::create(root.string(), {"seqA"}, kCams, 1);
  ASSERT_TRUE(src.ok()) << src.error().message;
  const std::vector<int> frames{0, 1, 4};
  for (std::int64_t i = 0; i < 6; ++i) {
    auto s = (*src)->sample(i);
    ASSERT_TRUE(s.ok()) << s.error().message;
    ASSERT_EQ(s->images.size(), kCams.size());
    for (std::size_t v = 0; v < kCams.size(); ++v) {
      const cv::Mat& img = s->images[v];
      ASSERT_EQ(img.type(), CV_8UC3);
      ASSERT_EQ(img.cols, kWidth);
      ASSERT_EQ(img.rows, kHeight);
      EXPECT_NEAR(cv::mean(img)[0], grey(kCams[v], frames[i % 3]), 2.0)
          << "sample " << i << " view " << v;
    }
  }
  for (std::size_t v = 0; v < kCams.size(); ++v) EXPECT_EQ((*src)->cameras(0)[v].name, kCams[v]);
  // The cameras are the importer's conversion of the same file, in the same order.
  auto imported =
      mvpd::calib::import_panoptic((root / "seqA" / "calibration_seqA.json").string(), kCams);
  ASSERT_TRUE(imported.ok());
  for (std::size_t v = 0; v < kCams.size(); ++v) {
    EXPECT_EQ((*src)->cameras(0)[v].t, imported.value()[v].t);
    EXPECT_EQ((*src)->cameras(0)[v].R, imported.value()[v].R);
  }
}

// Catches: the authors' camera choice taken in their list's order instead of the calibration
// file's (their loader fills a dict while walking the file), or more than V cameras taken.
TEST(PanopticSource, AuthorsCamerasInFileOrder) {
  const fs::path root = make_tree("authors");
  const std::string calib = (root / "seqA" / "calibration_seqA.json").string();
  auto three = PanopticSamples::authors_cameras(calib, 3);  // 00_12, 00_06, 00_23
  ASSERT_TRUE(three.ok()) << three.error().message;
  EXPECT_EQ(three.value(), (std::vector<std::string>{"00_23", "00_12", "00_06"}));
  auto two = PanopticSamples::authors_cameras(calib, 2);
  ASSERT_TRUE(two.ok());
  EXPECT_EQ(two.value(), (std::vector<std::string>{"00_12", "00_06"}));
  // Five views need 00_13, which this file lacks: an error naming the file and the camera.
  auto five = PanopticSamples::authors_cameras(calib, 5);
  ASSERT_FALSE(five.ok());
  EXPECT_NE(five.error().message.find(calib), std::string::npos) << five.error().message;
  EXPECT_NE(five.error().message.find("00_13"), std::string::npos) << five.error().message;
  EXPECT_FALSE(PanopticSamples::authors_cameras(calib, 6).ok());
}

// Catches: sequences not concatenated in the order given, or the frames' sequence lost.
TEST(PanopticSource, SequencesInTheGivenOrder) {
  const fs::path root = make_tree("seqs");
  make_tree("seqs", "seqB");
  auto src = PanopticSamples::create(root.string(), {"seqB", "seqA"}, kCams, 1);
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_EQ((*src)->size(), 6);
  EXPECT_EQ((*src)->sequence_of(0), 0u);
  EXPECT_EQ((*src)->sequence_of(3), 1u);
  EXPECT_NE((*src)->pose_file(0).find("seqB"), std::string::npos);
  EXPECT_NE((*src)->pose_file(5).find("seqA"), std::string::npos);
}

// One kind of bad input per row: a broken tree must give one sentence naming the file (or
// directory), never a crash or a silently smaller data set.
struct BadTree {
  std::string name;
  std::function<void(const fs::path& seq_dir)> damage;
  std::vector<std::string> expect;  // substrings of the message
  std::vector<std::string> cameras = kCams;
  bool at_sample = false;  // create() succeeds, sample() reports it
};

void PrintTo(const BadTree& b, std::ostream* os) {
  *os << b.name;
}

class PanopticBadInput : public ::testing::TestWithParam<BadTree> {};

// Catches: a crash, an exception or a message that does not name the offending file.
TEST_P(PanopticBadInput, OneSentenceNamingTheFile) {
  const BadTree& b = GetParam();
  const fs::path root = make_tree("bad_" + b.name);
  b.damage(root / "seqA");
  auto src = PanopticSamples::create(root.string(), {"seqA"}, b.cameras, 1);
  std::string message;
  if (b.at_sample) {
    ASSERT_TRUE(src.ok()) << src.error().message;
    bool failed = false;
    for (std::int64_t i = 0; i < (*src)->size() && !failed; ++i) {
      auto s = (*src)->sample(i);
      if (!s.ok()) {
        failed = true;
        message = s.error().message;
      }
    }
    ASSERT_TRUE(failed);
  } else {
    ASSERT_FALSE(src.ok());
    message = src.error().message;
  }
  for (const auto& e : b.expect) EXPECT_NE(message.find(e), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

const fs::path kPose1 = fs::path("hdPose3d_stage1_coco19") / "body3DScene_00000001.json";

INSTANTIATE_TEST_SUITE_P(
    Panoptic, PanopticBadInput,
    ::testing::Values(
        BadTree{"malformed_json",
                [](const fs::path& d) { write_text(d / kPose1, "{\"bodies\": [ {\"joints19\": "); },
                {"body3DScene_00000001.json:1:", "not valid JSON"}},
        BadTree{"no_bodies_key",
                [](const fs::path& d) { write_text(d / kPose1, "{\"people\": []}"); },
                {"body3DScene_00000001.json", "no \"bodies\""}},
        BadTree{"wrong_joint_count",
                [](const fs::path& d) {
                  std::vector<double> short_body = body(0, 0);
                  short_body.resize(18 * 4);
                  write_text(d / kPose1, bodies_json({body(0, 0), short_body}).dump());
                },
                {"body3DScene_00000001.json", "bodies[1].joints19 has 72 values"}},
        BadTree{"joint_not_a_number",
                [](const fs::path& d) {
                  json doc = bodies_json({body(0, 0)});
                  doc["bodies"][0]["joints19"][7] = "x";
                  write_text(d / kPose1, doc.dump());
                },
                {"body3DScene_00000001.json", "joints19[7]"}},
        BadTree{"missing_camera_directory",
                [](const fs::path& d) { fs::remove_all(d / "hdImgs" / "00_06"); },
                {"hdImgs/00_06", "camera 00_06"}},
        BadTree{"missing_pose_directory",
                [](const fs::path& d) { fs::remove_all(d / "hdPose3d_stage1_coco19"); },
                {"seqA/hdPose3d_stage1_coco19"}},
        BadTree{"missing_calibration",
                [](const fs::path& d) { fs::remove(d / "calibration_seqA.json"); },
                {"calibration_seqA.json"}},
        BadTree{
            "malformed_calibration",
            [](const fs::path& d) { write_text(d / "calibration_seqA.json", "{\"cameras\": 3}"); },
            {"calibration_seqA.json", "cameras"}},
        BadTree{"unknown_camera",
                [](const fs::path&) {},
                {"calibration_seqA.json", "00_31"},
                {"00_12", "00_31"}},
        BadTree{"missing_sequence", [](const fs::path& d) { fs::remove_all(d); }, {"seqA"}},
        BadTree{"unreadable_jpg",
                [](const fs::path& d) {
                  write_text(d / "hdImgs" / "00_03" / "00_03_00000001.jpg", "not a jpeg at all");
                },
                {"00_03_00000001.jpg", "cannot read"},
                kCams,
                true},
        BadTree{"wrong_image_size",
                [](const fs::path& d) {
                  cv::imwrite((d / "hdImgs" / "00_06" / "00_06_00000004.jpg").string(),
                              cv::Mat(60, 80, CV_8UC3, cv::Scalar::all(9)));
                },
                {"00_06_00000004.jpg", "80x60", "00_06 160x120"},
                kCams,
                true},
        BadTree{"no_usable_frame",
                [](const fs::path& d) {
                  fs::remove_all(d / "hdImgs" / "00_12");
                  fs::create_directories(d / "hdImgs" / "00_12");
                },
                {"no usable frame in seqA", "4 missing an image"}}),
    [](const ::testing::TestParamInfo<BadTree>& info) { return info.param.name; });

// Catches: arguments outside what the layout allows accepted silently.
TEST(PanopticSource, RejectsBadArguments) {
  const fs::path root = make_tree("args");
  const std::string r = root.string();
  EXPECT_FALSE(PanopticSamples::create(r, {"seqA"}, kCams, 0).ok());      // interval
  EXPECT_FALSE(PanopticSamples::create(r, {"seqA"}, kCams, 1, 20).ok());  // > 19 joints
  EXPECT_FALSE(PanopticSamples::create(r, {"seqA"}, kCams, 1, 2).ok());   // root 2 not kept
  EXPECT_FALSE(PanopticSamples::create(r, {}, kCams, 1).ok());            // no sequence
  EXPECT_FALSE(PanopticSamples::create(r, {"seqA"}, {}, 1).ok());         // no camera
  EXPECT_FALSE(PanopticSamples::create(r, {"seqA"}, {"00_03", "00_03"}, 1).ok());
  auto missing = PanopticSamples::create(r + "/nope", {"seqA"}, kCams, 1);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nope"), std::string::npos);
}

// --- mvpctl train --panoptic ---------------------------------------------------------------

int mvpctl_train(const std::string& args, const fs::path& log) {
  const std::string cmd =
      std::string(MVPCTL_PATH) + " train " + args + " > " + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The tiny test model with DATASET.CAMERA_NUM set to `views`.
fs::path model_config(const fs::path& dir, int views) {
  std::string text = slurp(fs::path(MVPD_SOURCE_DIR) / "tests/training/data/tiny-model.yaml");
  const std::string key = "CAMERA_NUM: 2";
  const auto at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, key.size(), "CAMERA_NUM: " + std::to_string(views));
  const fs::path p = dir / ("model-" + std::to_string(views) + "view.yaml");
  write_text(p, text);
  return p;
}

std::string common(const fs::path& root, const fs::path& out) {
  return "--panoptic " + root.string() + " --model-config " + model_config(root, 3).string() +
         " --out " + out.string() + " --seed 3 --threads 2 --freeze-backbone --print-every 1";
}

// Catches: the Panoptic path not wired into mvpctl train (cameras, sample source, view count),
// a crash on real-layout data, no checkpoint written.
TEST(PanopticCli, TrainsAndWritesTheCheckpoint) {
  const fs::path root = make_tree("cli_train");
  const fs::path out = root / "run", log = root / "train.log";
  const int rc = mvpctl_train(common(root, out) +
                                  " --sequences seqA --panoptic-cameras 00_12,00_03,00_06"
                                  " --frame-interval 1 --iterations 3",
                              log);
  const std::string text = slurp(log);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("panoptic: 3 frames"), std::string::npos) << text;
  EXPECT_NE(text.find("cameras 00_12,00_03,00_06"), std::string::npos) << text;
  EXPECT_TRUE(fs::is_regular_file(out / "model.pth"));
  EXPECT_GT(fs::file_size(out / "model.pth"), 100000u);
}

// Catches: the default camera choice (the authors' first CAMERA_NUM cameras, in the calibration
// file's order) not applied when --panoptic-cameras is left out, or the authors' interval 3 not
// the default.
TEST(PanopticCli, DefaultsToTheAuthorsCamerasAndInterval) {
  const fs::path root = make_tree("cli_default");
  const fs::path out = root / "run", log = root / "train.log";
  const int rc = mvpctl_train(common(root, out) + " --sequences seqA --iterations 1", log);
  const std::string text = slurp(log);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("cameras 00_23,00_12,00_06"), std::string::npos) << text;
  EXPECT_NE(text.find("panoptic: 1 frames (one pose file in 3)"), std::string::npos) << text;
  EXPECT_TRUE(fs::is_regular_file(out / "model.pth"));
}

// Catches: bad Panoptic flags or data reaching the trainer (or crashing) instead of exit 2 with
// one sentence: a malformed pose file, missing --sequences, --config mixed in, synthetic-only
// flags, a camera count that differs from DATASET.CAMERA_NUM, sequences with different
// calibrations (the trainer takes one camera set), Panoptic flags without --panoptic.
TEST(PanopticCli, BadInputExitsTwoNamingTheProblem) {
  const fs::path root = make_tree("cli_bad");
  make_tree("cli_bad", "seqB", 1.1);  // another calibration
  const fs::path out = root / "run", log = root / "bad.log";
  const std::string cams = " --panoptic-cameras 00_12,00_03,00_06";
  struct Case {
    std::string args, expect;
  };
  write_text(root / "seqA" / kPose1, "{oops");
  const std::vector<Case> cases{
      {common(root, out) + " --sequences seqA" + cams + " --frame-interval 1",
       "body3DScene_00000001.json:1:"},
      {common(root, out) + cams, "--panoptic needs --sequences"},
      {common(root, out) + " --sequences seqA" + cams + " --config " + MVPD_SOURCE_DIR +
           "/tests/training/data/tiny-rig.yaml",
       "leave out --config"},
      {common(root, out) + " --sequences seqA" + cams + " --frame-stride 2", "--frame-stride"},
      {common(root, out) + " --sequences seqA --panoptic-cameras 00_12,00_03", "CAMERA_NUM is 3"},
      {common(root, out) + " --sequences seqB,seqA" + cams + " --frame-interval 3",
       "calibrate camera 00_12 differently"},
      {"--config " + std::string(MVPD_SOURCE_DIR) + "/tests/training/data/tiny-rig.yaml" +
           " --model-config " + MVPD_SOURCE_DIR + "/tests/training/data/tiny-model.yaml --out " +
           out.string() + " --sequences seqA",
       "need --panoptic"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    EXPECT_EQ(mvpctl_train(c.args, log), 2);
    const std::string text = slurp(log);
    EXPECT_NE(text.find(c.expect), std::string::npos) << text;
  }
  EXPECT_FALSE(fs::exists(out / "model.pth"));
}

}  // namespace
