// `mvpctl calib board | solve` end to end, through the light mvpctl (which runs mvpctl-calib):
// real files, real recordings made by `mvpctl record`, and the solved rig driving the demo model
// through `mvpctl predict`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "charuco_rig.hpp"
#include "mvpd/calibration/import.hpp"
#include "mvpd/capture/recording.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd_test/process.hpp"

namespace {

namespace fs = std::filesystem;
using mvpd_test::run;

const std::string kMvpctl = MVPCTL_PATH;
const std::string kExamples = std::string(MVPD_SOURCE_DIR) + "/config/examples/";

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Catches a board command that writes files for an impossible board or an unknown dictionary,
// or fails without saying which flag is wrong; and a PNG without its true scale.
TEST(CalibCli, BoardValidatesAndWritesTrueScaleImages) {
  mvpd_test::TempDir tmp;
  auto r = run({kMvpctl, "calib", "board", "--squares", "7x5", "--square-mm", "80", "--marker-mm",
                "85", "-o", tmp.file("b.yaml")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--marker-mm: marker_mm (85) must be smaller than square_mm (80)"),
            std::string::npos)
      << r.err;
  r = run({kMvpctl, "calib", "board", "--dictionary", "DICT_5X5_10", "-o", tmp.file("b.yaml")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown dictionary 'DICT_5X5_10'"), std::string::npos) << r.err;
  r = run({kMvpctl, "calib", "board", "--squares", "12x12", "--dictionary", "DICT_4X4_50", "-o",
           tmp.file("b.yaml")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("needs 72 markers but DICT_4X4_50 has only 50"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp.file("b.yaml")));

  r = run({kMvpctl,
           "calib",
           "board",
           "--squares",
           "7x5",
           "--square-mm",
           "80",
           "--marker-mm",
           "60",
           "--dictionary",
           "DICT_5X5_100",
           "-o",
           tmp.file("board.yaml"),
           "--png",
           tmp.file("board.png"),
           "--dpi",
           "200",
           "--pdf",
           tmp.file("board.pdf"),
           "--paper",
           "A2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto board = mvpd::calib::load_board(tmp.file("board.yaml"));
  ASSERT_TRUE(board.ok()) << board.error().message;
  EXPECT_EQ(board.value().squares_x, 7);
  EXPECT_EQ(board.value().dictionary, "DICT_5X5_100");
  const std::string png = slurp(tmp.file("board.png"));
  // 560 mm at 200 dpi = 4409 px wide; pHYs says 7874 px per metre.
  ASSERT_GT(png.size(), 40u);
  const auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(png[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(png[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(png[at + 2])) << 8) |
           static_cast<unsigned>(static_cast<unsigned char>(png[at + 3]));
  };
  EXPECT_EQ(be32(16), 4409u);
  const std::size_t phys = png.find("pHYs");
  ASSERT_NE(phys, std::string::npos);
  EXPECT_EQ(be32(phys + 4), 7874u);
  EXPECT_EQ(slurp(tmp.file("board.pdf")).rfind("%PDF-", 0), 0u);
  // A board larger than the paper: no file at all.
  r = run({kMvpctl, "calib", "board", "-o", tmp.file("c.yaml"), "--pdf", tmp.file("c.pdf"),
           "--paper", "A4"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("does not fit on A4"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp.file("c.yaml")));
}

// Catches bad solve input crashing or failing late without a place: a board file with
// impossible sizes (file:line:column), a recording that lacks one of the rig's cameras, a
// recording with no board in it (a recording of people).
TEST(CalibCli, SolveReportsBadInputWithItsPlace) {
  mvpd_test::TempDir tmp;
  const std::string bad = tmp.write("bad-board.yaml",
                                    "type: charuco\nsquares_x: 7\nsquares_y: 5\nsquare_mm: 80\n"
                                    "marker_mm: 90\ndictionary: DICT_5X5_100\n");
  const std::string people = tmp.file("people");
  auto r = run({kMvpctl, "record", "--config", kExamples + "synthetic-5cam.yaml", "--out", people,
                "--frames", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run({kMvpctl, "calib", "solve", "--recording", people, "--board", bad, "-o",
           tmp.file("rig.yaml")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad-board.yaml:5:12: board: marker_mm (90) must be smaller"),
            std::string::npos)
      << r.err;
  const std::string unknown = tmp.write("unknown.yaml",
                                        "type: charuco\nsquares_x: 7\nsquares_y: 5\nsquare_mm: "
                                        "80\nmarker_mm: 60\ndictionary: DICT_9X9_7\n");
  r = run({kMvpctl, "calib", "solve", "--recording", people, "--board", unknown, "-o",
           tmp.file("rig.yaml")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown.yaml:6:13: board: unknown dictionary 'DICT_9X9_7'"),
            std::string::npos)
      << r.err;
  const std::string board = kExamples + "calibration/board-large.yaml";
  r = run({kMvpctl, "calib", "solve", "--recording", people, "--board", board, "--config",
           kExamples + "calibration/ring-8cam-board.yaml", "-o", tmp.file("rig.yaml")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("has no camera 'cam5', 'cam6', 'cam7' of the rig"), std::string::npos)
      << r.err;
  r = run({kMvpctl, "calib", "solve", "--recording", people, "--board", board, "-o",
           tmp.file("rig.yaml")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no ChArUco board was found in any frame of the recording (4 frames, 5 "
                       "cameras)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(tmp.file("rig.yaml")));
}

}  // namespace

namespace {

mvpd::config::RigConfig load(const std::string& path) {
  mvpd::Diagnostics d;
  auto rig = mvpd::config::load_rig_config(path, d);
  EXPECT_TRUE(rig.ok()) << d.format();
  return rig.ok() ? rig.value() : mvpd::config::RigConfig{};
}

std::vector<mvpd::calib::Camera> cameras_of(const mvpd::config::RigConfig& rig) {
  std::vector<mvpd::calib::Camera> out;
  for (const auto& c : rig.cameras) out.push_back(c.calibration);
  return out;
}

// The persons of a `mvpctl predict` output: per frame, the true rig's best-scored queries, as
// many as there are people (queries come in the same order from any rig).
struct PoseDifference {
  int persons = 0;
  double mpjpe_mm = 0;  // mean per-joint distance over the persons' joints
  double max_mm = 0;    // the worst joint
};
PoseDifference pose_difference(const std::string& truth_json, const std::string& other_json) {
  const auto t = nlohmann::json::parse(slurp(truth_json)).at("frames");
  const auto s = nlohmann::json::parse(slurp(other_json)).at("frames");
  PoseDifference d;
  EXPECT_EQ(t.size(), s.size());
  double sum = 0;
  int joints = 0;
  for (std::size_t f = 0; f < t.size() && f < s.size(); ++f) {
    EXPECT_EQ(t[f].at("pred").size(), s[f].at("pred").size());
    std::vector<std::size_t> order(t[f].at("pred").size());
    for (std::size_t p = 0; p < order.size(); ++p) order[p] = p;
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
      return t[f].at("pred")[x].at("score").get<double>() >
             t[f].at("pred")[y].at("score").get<double>();
    });
    order.resize(std::min(order.size(), t[f].at("gt").size()));
    for (std::size_t p : order) {
      if (p >= s[f].at("pred").size()) continue;
      ++d.persons;
      const auto& a = t[f].at("pred")[p].at("joints_mm");
      const auto& b = s[f].at("pred")[p].at("joints_mm");
      for (std::size_t j = 0; j < a.size(); ++j) {
        double d2 = 0;
        for (int k = 0; k < 3; ++k) {
          const double x = a[j][k].get<double>() - b[j][k].get<double>();
          d2 += x * x;
        }
        sum += std::sqrt(d2);
        ++joints;
        d.max_mm = std::max(d.max_mm, std::sqrt(d2));
      }
    }
  }
  d.mpjpe_mm = joints ? sum / joints : 0;
  return d;
}

// The true rig with every camera turned by `deg` about a random axis through its centre.
std::vector<mvpd::calib::Camera> perturbed(std::vector<mvpd::calib::Camera> cams, double deg) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n01;
  for (auto& c : cams) {
    const mvpd::calib::Vec3 centre = c.center();
    cv::Vec3d axis(n01(rng), n01(rng), n01(rng));
    axis /= cv::norm(axis);
    // Rodrigues' formula: D = I + sin(a) K + (1 - cos(a)) K^2, K the cross-product matrix.
    const double ang = deg * M_PI / 180;
    const cv::Matx33d K(0, -axis[2], axis[1], axis[2], 0, -axis[0], -axis[1], axis[0], 0);
    const cv::Matx33d D = cv::Matx33d::eye() + std::sin(ang) * K + (1 - std::cos(ang)) * (K * K);
    cv::Matx33d R;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) R(i, j) = c.R[i][j];
    R = D * R;
    const cv::Vec3d t = -(R * cv::Vec3d(centre[0], centre[1], centre[2]));
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) c.R[i][j] = R(i, j);
      c.t[i] = t[i];
    }
  }
  return cams;
}

// The whole workflow on the example rig, and the solved rig driving the model. Catches: a solve
// that does not run end to end on a recording of config/examples/ (record -> solve with the board
// first lying on the floor), a solved rig that is not loadable or lost the input rig's sources, a
// report without its pictures, a board-on-floor world that is not the floor's (upside down,
// shifted by the board's size), and calibrations that are accurate in the solver's terms but not
// good enough for MvP: the demo model on the same recorded people must give the same poses with
// the solved rig (intrinsics solved, moved into the true rig's world by the rigid alignment: the
// floor board of this 640x480 rig is seen too small for the world itself, docs/calibration.md)
// as with the true one.
TEST(CalibCli, SolvedExampleRigDrivesTheModelLikeTheTrueOne) {
  mvpd_test::TempDir tmp;
  const std::string board_rec = tmp.file("board");
  auto r = run({kMvpctl, "record", "--config", kExamples + "calibration/synthetic-5cam-board.yaml",
                "--out", board_rec, "--frames", "600"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string solved_path = tmp.file("solved.yaml"), report = tmp.file("report.json");
  r = run({kMvpctl, "calib", "solve", "--recording", board_rec, "--board",
           kExamples + "calibration/board-large.yaml", "--config",
           kExamples + "synthetic-5cam.yaml", "--origin", "board-on-floor", "--distortion", "k1k2",
           "-o", solved_path, "--report", report});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("detecting: cam0"), std::string::npos) << r.err;  // progress
  EXPECT_NE(r.err.find("bundle adjustment"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the board lies still on the floor in frames 0 to"), std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("frames seen by both cameras of each pair"), std::string::npos) << r.out;
  const auto doc = nlohmann::json::parse(slurp(report));
  ASSERT_EQ(doc.at("cameras").size(), 5u);
  for (const auto& c : doc.at("cameras")) {
    EXPECT_LE(c.at("rms_px").get<double>(), 0.3) << c.at("name");
    EXPECT_GT(c.at("corners_used").get<int>(), 100) << c.at("name");
    EXPECT_TRUE(fs::exists(tmp.file(c.at("coverage").get<std::string>()))) << c.at("coverage");
  }
  const auto truth_rig = load(kExamples + "synthetic-5cam.yaml");
  auto solved_rig = load(solved_path);
  ASSERT_EQ(solved_rig.cameras.size(), 5u);
  // The sources and settings of --config are kept: people, not the board.
  ASSERT_NE(solved_rig.cameras[0].source.synthetic(), nullptr);
  EXPECT_EQ(solved_rig.cameras[0].source.synthetic()->scene,
            mvpd::capture::SyntheticSceneKind::kPeople);
  EXPECT_EQ(solved_rig.inference.model_config, truth_rig.inference.model_config);
  const auto a = mvpd_test::compare_rigs(cameras_of(truth_rig), cameras_of(solved_rig));
  std::printf(
      "example rig: centres %.3f mm, rotations %.4f deg, focal %.4f %%, principal %.3f px;"
      " the floor's world is %.4f deg, %.2f mm from the true one\n",
      a.centre_mm, a.rotation_deg, 100 * a.focal_rel, a.principal_px, a.full.alignment_deg,
      a.full.alignment_mm);
  // 640x480 cameras 5 m from the volume see the board at a quarter of the 1280x720 test rigs'
  // resolution, so the recording is long (600 sets, one minute of waving at 10 fps): measured
  // 2.07 mm, 0.029 deg, focal 0.081 %, principal points 0.38 px. The recording holds every frame
  // the scene defines; the bounds have margin over that, and a broken solve is centimetres and
  // degrees off.
  EXPECT_LE(a.centre_mm, 4.0);
  EXPECT_LE(a.rotation_deg, 0.05);
  EXPECT_LE(a.focal_rel, 0.003);
  // The floor board, seen at 26 degrees from 5 m (about 130 x 50 px), sets the world within
  // 0.14 deg and 1.1 mm (measured); a wrong axis or origin would be 90 deg or 500 mm off.
  EXPECT_LE(a.full.alignment_deg, 1.0);
  EXPECT_LE(a.full.alignment_mm, 50.0);

  // The solved calibrations in the true world, in a copy of the true rig; and the true rig with
  // every camera turned by 0.01 degree, to read the solved rig's pose difference against.
  const auto moved = mvpd_test::aligned(cameras_of(solved_rig), a);
  auto driven = truth_rig, nudged = truth_rig;
  const auto turned = perturbed(cameras_of(truth_rig), 0.01);
  for (std::size_t i = 0; i < driven.cameras.size(); ++i) {
    driven.cameras[i].calibration = moved[i];
    driven.cameras[i].calibration.name = driven.cameras[i].name;
    nudged.cameras[i].calibration = turned[i];
  }
  const std::string driven_path = tmp.write("driven.yaml", mvpd::config::to_yaml(driven));
  const std::string nudged_path = tmp.write("nudged.yaml", mvpd::config::to_yaml(nudged));
  const std::string people = tmp.file("people");
  r = run({kMvpctl, "record", "--config", kExamples + "synthetic-5cam.yaml", "--out", people,
           "--frames", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto predict = [&](const std::string& rig, const std::string& out) {
    return run({kMvpctl, "predict", "--model-config", kExamples + "models/demo-r18-5view.yaml",
                "--checkpoint", kExamples + "models/demo-r18-5view.pth", "--config", rig,
                "--recording", people, "--threshold", "0", "--no-tracking", "--threads", "2", "-o",
                out});
  };
  r = predict(kExamples + "synthetic-5cam.yaml", tmp.file("true.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = predict(driven_path, tmp.file("solved.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = predict(nudged_path, tmp.file("nudged.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PoseDifference d = pose_difference(tmp.file("true.json"), tmp.file("solved.json"));
  const PoseDifference n = pose_difference(tmp.file("true.json"), tmp.file("nudged.json"));
  std::printf("demo model, solved rig: %d persons, MPJPE %.2f mm, worst joint %.2f mm\n", d.persons,
              d.mpjpe_mm, d.max_mm);
  std::printf(
      "demo model, true rig turned 0.01 deg per camera: MPJPE %.2f mm, worst joint %.2f mm\n",
      n.mpjpe_mm, n.max_mm);
  EXPECT_GT(d.persons, 0);
  // The goal: the same poses within 5 mm (MPJPE). Measured 3.74-4.06 mm (two runs, worst joint
  // 26-27 mm) from 600 sets, while turning the true cameras by 0.01 degree alone gives 2.40-2.85
  // mm: the demo model amplifies tiny calibration differences, so this guards the rotations near
  // 0.03 degree.
  EXPECT_LE(d.mpjpe_mm, 5.0);
  EXPECT_LE(d.max_mm, 60.0);
}

}  // namespace

namespace {

// A small rig of the synthetic take, as a user's rig file: three cameras 2.5-2.8 m from the
// centre (close enough to see the 80 mm board lying on the floor), the board on the floor for the
// first 6 frames.
struct SmallTake {
  explicit SmallTake(const mvpd_test::TempDir& tmp) {
    board = tmp.write("board.yaml", mvpd::calib::board_yaml(mvpd::calib::CharucoBoardSpec{}));
    truth = mvpd_test::random_rig(3, 2500, 2800, 808);
    auto config = mvpd_test::charuco_rig(truth, board, 808, 6);
    for (auto& c : config.cameras) c.source.pixel_format = "rgb24";  // what rig files allow
    rig = tmp.write("rig.yaml", mvpd::config::to_yaml(config));
  }
  std::string board, rig;
  std::vector<mvpd::calib::Camera> truth;
};

// Catches a recording of a synthetic rig that depends on the machine's load (the realtime
// recording dropped different frames each time, and which frames decided whether the rig
// solved), a solve that checks its output paths only after the work, a weak rig accepted under
// --min-shared, and `--origin board-on-floor` through the CLI putting the world elsewhere than
// on the floor board.
TEST(CalibCli, SyntheticTakeIsTheSameEveryTimeAndSolvesOnTheFloor) {
  mvpd_test::TempDir tmp;
  const SmallTake take(tmp);
  const int frames = 90;
  for (const char* out : {"a", "b"}) {
    auto r = run({kMvpctl, "record", "--config", take.rig, "--out", tmp.file(out), "--frames",
                  std::to_string(frames)});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  auto a = mvpd::capture::Recording::open(tmp.file("a"));
  auto b = mvpd::capture::Recording::open(tmp.file("b"));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a.value().sets().size(), static_cast<std::size_t>(frames));
  ASSERT_EQ(b.value().sets().size(), static_cast<std::size_t>(frames));
  const auto& cam = a.value().cameras()[0];
  const std::size_t channels = cam.format == mvpd::capture::PixelFormat::kGray8 ? 1 : 3;
  std::vector<std::uint8_t> pa(static_cast<std::size_t>(cam.width) * cam.height * channels);
  std::vector<std::uint8_t> pb = pa;
  int differ = 0;
  for (std::size_t s = 0; s < static_cast<std::size_t>(frames); ++s)
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(a.value().read_frame(c, s, pa.data(), pa.size()).ok());
      ASSERT_TRUE(b.value().read_frame(c, s, pb.data(), pb.size()).ok());
      differ += pa == pb ? 0 : 1;
    }
  EXPECT_EQ(differ, 0) << "frames that differ between two recordings of the same synthetic rig";

  // Output paths are checked before the work: no detection starts.
  const std::string rec = tmp.file("a");
  auto r = run({kMvpctl, "calib", "solve", "--recording", rec, "--board", take.board, "-o",
                tmp.file("missing/rig.yaml")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("-o " + tmp.file("missing/rig.yaml") + ": directory " + tmp.file("missing") +
                       " does not exist"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("detecting:"), std::string::npos) << r.err;
  r = run({kMvpctl, "calib", "solve", "--recording", rec, "--board", take.board, "-o",
           tmp.file("rig-out.yaml"), "--report", tmp.file("board.yaml/report.json")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--report"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("detecting:"), std::string::npos) << r.err;
  r = run({kMvpctl, "calib", "solve", "--recording", rec, "--board", take.board, "-o",
           tmp.file("rig-out.yaml"), "--coverage", tmp.file("board.yaml/cov")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--coverage " + tmp.file("board.yaml/cov") + ": cannot create"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(tmp.file("rig-out.yaml")));

  // A weak rig under --min-shared: exit 1, the sentence, the report but no rig.
  r = run({kMvpctl, "calib", "solve", "--recording", rec, "--board", take.board, "-o",
           tmp.file("weak.yaml"), "--report", tmp.file("weak.json"), "--min-shared", "100000"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("shared views (between '"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("hold the board where"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(--min-shared 100000)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp.file("weak.yaml")));
  EXPECT_TRUE(fs::exists(tmp.file("weak.json")));

  // board-on-floor: the world is the floor board's, with no alignment. A coverage directory that
  // does not exist yet is made.
  const std::string solved = tmp.file("solved.yaml"), report = tmp.file("report.json");
  r = run({kMvpctl, "calib", "solve", "--recording", rec, "--board", take.board, "-o", solved,
           "--report", report, "--coverage", tmp.file("cov/new"), "--origin", "board-on-floor"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(tmp.file("cov/new/cam0.coverage.png")));
  EXPECT_NE(r.out.find("sd mm"), std::string::npos) << r.out;
  const auto doc = nlohmann::json::parse(slurp(report));
  EXPECT_EQ(doc.at("world").at("frame").get<int>(), 0);
  for (const auto& c : doc.at("cameras")) {
    EXPECT_TRUE(c.contains("precision")) << c.at("name");
    EXPECT_TRUE(c.contains("links")) << c.at("name");
    EXPECT_TRUE(c.contains("intrinsics_fit")) << c.at("name");
  }
  EXPECT_TRUE(doc.contains("weak_links"));
  const auto solved_rig = load(solved);
  const auto direct = mvpd_test::compare_rigs(take.truth, cameras_of(solved_rig), false);
  const auto best = mvpd_test::compare_rigs(take.truth, cameras_of(solved_rig), true);
  std::printf("%s%s", mvpd::calib::agreement_summary(direct.full).c_str(),
              mvpd::calib::agreement_summary(best.full).c_str());
  // The floor's world within a fraction of a degree and a centimetre or two of the true one (a
  // wrong axis or origin would be 90 degrees or 200 mm off).
  EXPECT_LE(best.full.alignment_deg, 0.5);
  EXPECT_LE(best.full.alignment_mm, 25.0);
}

}  // namespace
