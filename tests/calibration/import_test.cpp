// Importers: Panoptic (against the authors' own conversion), Shelf/Campus, OpenCV, rig YAML.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "mvpd/calibration/import.hpp"
#include "mvpd/calibration/yaml_io.hpp"
#include "mvpd_test/process.hpp"

namespace mvpd::calib {
namespace {

using nlohmann::json;

std::filesystem::path fixture_dir() {
  return mvpd_test::fixture("mvp/r18-3view");
}

json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// The import's acceptance check: our Panoptic import reproduces what MvP's
// panoptic.py makes of the same file (R, T, standard_T, fx, fy, cx, cy, k, p) to 1e-9.
// Catches a wrong axis change, unit, sign or distortion-coefficient order.
TEST(PanopticImport, MatchesMvpConversion) {
  if (!std::filesystem::exists(fixture_dir() / "cameras_converted.json")) {
    GTEST_SKIP() << "fixture " << fixture_dir() << " absent";
  }
  auto cams = import_panoptic((fixture_dir() / "calibration.json").string());
  ASSERT_TRUE(cams.ok()) << cams.error().message;
  const json expected = read_json(fixture_dir() / "cameras_converted.json")["cameras"];
  ASSERT_EQ(cams->size(), expected.size());
  for (std::size_t v = 0; v < expected.size(); ++v) {
    const Camera& c = (*cams)[v];
    const json& e = expected[v];
    SCOPED_TRACE(c.name);
    EXPECT_EQ(c.name, e["name"].get<std::string>());
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(c.R[i][j], e["R"][i][j].get<double>(), 1e-9);
    const Vec3 center = c.center();
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(center[i], e["T"][i][0].get<double>(), 1e-9);
      EXPECT_NEAR(c.t[i], e["standard_T"][i][0].get<double>(), 1e-9);
    }
    EXPECT_NEAR(c.fx(), e["fx"].get<double>(), 1e-9);
    EXPECT_NEAR(c.fy(), e["fy"].get<double>(), 1e-9);
    EXPECT_NEAR(c.cx(), e["cx"].get<double>(), 1e-9);
    EXPECT_NEAR(c.cy(), e["cy"].get<double>(), 1e-9);
    EXPECT_NEAR(c.dist[0], e["k"][0].get<double>(), 1e-12);
    EXPECT_NEAR(c.dist[1], e["k"][1].get<double>(), 1e-12);
    EXPECT_NEAR(c.dist[4], e["k"][2].get<double>(), 1e-12);
    EXPECT_NEAR(c.dist[2], e["p"][0].get<double>(), 1e-12);
    EXPECT_NEAR(c.dist[3], e["p"][1].get<double>(), 1e-12);
  }
}

// Catches --cameras being ignored or reordered: view order is the order asked for.
TEST(PanopticImport, SelectsAndOrdersCameras) {
  if (!std::filesystem::exists(fixture_dir())) GTEST_SKIP() << "fixture absent";
  auto cams = import_panoptic((fixture_dir() / "calibration.json").string(), {"00_23", "00_12"});
  ASSERT_TRUE(cams.ok()) << cams.error().message;
  ASSERT_EQ(cams->size(), 2u);
  EXPECT_EQ((*cams)[0].name, "00_23");
  EXPECT_EQ((*cams)[1].name, "00_12");
  auto missing = import_panoptic((fixture_dir() / "calibration.json").string(), {"99_99"});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("99_99"), std::string::npos);
}

struct BadJson {
  const char* name;
  const char* text;
  const char* expect;  // fragment of the message
};

class PanopticBadInput : public ::testing::TestWithParam<BadJson> {};

// Malformed calibration files give one sentence naming the file and the place; never a crash.
TEST_P(PanopticBadInput, ClearError) {
  mvpd_test::TempDir dir;
  const std::string path = dir.write("calib.json", GetParam().text);
  auto r = import_panoptic(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(GetParam().expect), std::string::npos) << r.error().message;
}

INSTANTIATE_TEST_SUITE_P(
    Malformed, PanopticBadInput,
    ::testing::Values(
        BadJson{"truncated", "{\"cameras\": [{\"name\": \"a\", \"K\": [[1,", ":1:"},
        BadJson{"not_panoptic", "{\"foo\": 1}", "no \"cameras\""},
        BadJson{"missing_R",
                "{\"cameras\": [{\"name\": \"a\", \"K\": [[1,0,0],[0,1,0],[0,0,1]], \"t\": "
                "[[0],[0],[0]], \"distCoef\": [0,0,0,0,0], \"resolution\": [10,10]}]}",
                "no \"R\""},
        BadJson{"string_in_K",
                "{\"cameras\": [{\"name\": \"a\", \"K\": [[\"x\",0,0],[0,1,0],[0,0,1]], \"R\": "
                "[[1,0,0],[0,1,0],[0,0,1]], \"t\": [[0],[0],[0]], \"distCoef\": [0,0,0,0,0], "
                "\"resolution\": [10,10]}]}",
                ".K must be a 3x3"},
        BadJson{"not_rotation",
                "{\"cameras\": [{\"name\": \"a\", \"K\": [[1,0,0],[0,1,0],[0,0,1]], \"R\": "
                "[[2,0,0],[0,1,0],[0,0,1]], \"t\": [[0],[0],[0]], \"distCoef\": [0,0,0,0,0], "
                "\"resolution\": [10,10]}]}",
                "orthonormal"},
        BadJson{"huge_number",
                "{\"cameras\": [{\"name\": \"a\", \"K\": [[1e999,0,0],[0,1,0],[0,0,1]]}]}",
                "not valid JSON"},
        BadJson{"binary", "\xff\xfe\x00garbage", "not valid JSON"}),
    [](const auto& info) { return std::string(info.param.name); });

// Shelf/Campus files store the camera centre T; catches treating it as t.
TEST(VoxelposeImport, CentreConvention) {
  mvpd_test::TempDir dir;
  const std::string path = dir.write("calibration_shelf.json", R"({
    "1": {"R": [[1,0,0],[0,0,-1],[0,1,0]], "T": [[100],[-3000],[1200]], "fx": 1000, "fy": 1001,
          "cx": 516, "cy": 388, "k": [[-0.1],[0.01],[0.0]], "p": [[0.001],[0.002]]},
    "0": {"R": [[1,0,0],[0,1,0],[0,0,1]], "T": [[0],[0],[-5000]], "fx": 900, "fy": 900,
          "cx": 516, "cy": 388, "k": [[0],[0],[0]], "p": [[0],[0]]}})");
  auto cams = import_voxelpose(path, kShelfImageSize[0], kShelfImageSize[1], "shelf_");
  ASSERT_TRUE(cams.ok()) << cams.error().message;
  ASSERT_EQ(cams->size(), 2u);
  EXPECT_EQ((*cams)[0].name, "shelf_0");
  const Camera& c = (*cams)[1];
  const Vec3 center = c.center();
  EXPECT_NEAR(center[0], 100, 1e-9);
  EXPECT_NEAR(center[1], -3000, 1e-9);
  EXPECT_NEAR(center[2], 1200, 1e-9);
  EXPECT_EQ(c.dist[2], 0.001);
  EXPECT_EQ(c.dist[3], 0.002);
  EXPECT_EQ(c.width, 1032);
}

// Catches the "%YAML:1.0" header or !!opencv-matrix tags breaking the parse, and rvec handling.
TEST(OpenCvImport, FileStorageYaml) {
  mvpd_test::TempDir dir;
  const std::string path = dir.write("cam0.yml", R"(%YAML:1.0
---
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1000., 0., 640., 0., 1000., 360., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.1, 0.01, 0.001, 0.002, 0. ]
rvec: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0., 0., 1.5707963267948966 ]
tvec: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0.1, 0.2, 3.0 ]
)");
  auto cam = import_opencv(path, "cam0", 1000.0);
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  EXPECT_EQ(cam->width, 1280);
  EXPECT_NEAR(cam->R[0][1], -1.0, 1e-12);  // 90 degrees about z
  EXPECT_NEAR(cam->R[1][0], 1.0, 1e-12);
  EXPECT_NEAR(cam->t[2], 3000.0, 1e-9);
  EXPECT_EQ(cam->dist[3], 0.002);

  const std::string bad = dir.write("bad.yml", "%YAML:1.0\nimage_width: 10\n");
  auto r = import_opencv(bad, "x", 1.0);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("camera_matrix"), std::string::npos) << r.error().message;
}

// The writer and the rig reader agree bit for bit: catches precision loss in the YAML writer.
TEST(RigYaml, WriteThenReadIsExact) {
  Camera c;
  c.name = "cam_a";
  c.width = 640;
  c.height = 480;
  c.K = {{{512.123456789012345, 0, 320.5}, {0, 511.98765432109876, 240.25}, {0, 0, 1}}};
  c.dist = {-0.187660839038544, 0.0232261656236643, 0.000252495693775, -0.000234538870008, 1e-17};
  const double s = std::sin(0.3), co = std::cos(0.3);
  c.R = {{{co, -s, 0}, {s, co, 0}, {0, 0, 1}}};
  c.t = {606.7747664581924, 880.4886034822673, 3136.6842113936264};
  mvpd_test::TempDir dir;
  const std::string path = dir.write("rig.yaml", write_rig_yaml("r", {c}, "test"));
  auto back = load_rig_cameras(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->size(), 1u);
  const Camera& b = (*back)[0];
  EXPECT_EQ(b.name, c.name);
  EXPECT_EQ(b.K, c.K);
  EXPECT_EQ(b.dist, c.dist);
  EXPECT_EQ(b.R, c.R);
  EXPECT_EQ(b.t, c.t);
}

// fuzz_calibration found a rig file whose camera has `calibration: 5`: yaml-cpp threw
// BadSubscript from operator[] on the scalar and the process aborted. Catches any subscript on
// an unchecked node: the error names the file and place instead.
TEST(RigYaml, ScalarCalibrationIsALocatedError) {
  mvpd_test::TempDir dir;
  const std::string path =
      dir.write("rig.yaml", "rig: 3\ncameras:\n  - name: cam0\n    calibration: 5\n");
  auto r = load_rig_cameras(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, mvpd::ErrorCode::kInvalidInput);
  EXPECT_NE(r.error().message.find("rig.yaml:4:"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("calibration must be a map"), std::string::npos)
      << r.error().message;
}

// End to end through the CLI, as the README shows it: import then show --json reproduces the
// converted numbers. Catches a CLI that drops or reorders fields.
TEST(CalibCli, ImportThenShowJson) {
  if (!std::filesystem::exists(fixture_dir())) GTEST_SKIP() << "fixture absent";
  mvpd_test::TempDir dir;
  const std::string rig = dir.file("rig.yaml");
  auto imp = mvpd_test::run({MVPCTL_PATH, "calib", "import", "--panoptic",
                             (fixture_dir() / "calibration.json").string(), "-o", rig});
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  auto show = mvpd_test::run({MVPCTL_PATH, "calib", "show", "--json", rig});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  const json doc = json::parse(show.out);
  const json expected = read_json(fixture_dir() / "cameras_converted.json")["cameras"];
  ASSERT_EQ(doc["cameras"].size(), expected.size());
  for (std::size_t v = 0; v < expected.size(); ++v) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(doc["cameras"][v]["center"][i].get<double>(),
                  expected[v]["T"][i][0].get<double>(), 1e-9);
      EXPECT_NEAR(doc["cameras"][v]["t"][i].get<double>(),
                  expected[v]["standard_T"][i][0].get<double>(), 1e-9);
    }
  }
  auto text = mvpd_test::run({MVPCTL_PATH, "calib", "show", rig});
  EXPECT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("00_12"), std::string::npos);
  auto bad = mvpd_test::run(
      {MVPCTL_PATH, "calib", "import", "--panoptic", dir.write("x.json", "{"), "-o", rig});
  EXPECT_EQ(bad.exit_code, 2);
}

}  // namespace
}  // namespace mvpd::calib
