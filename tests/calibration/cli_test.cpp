// `mvpctl calib board | solve` end to end, through the light mvpctl (which runs mvpctl-calib):
// real files, real recordings made by `mvpctl record`, and the solved rig driving the demo model
// through `mvpctl predict`.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "charuco_rig.hpp"
#include "mvpd/calibration/import.hpp"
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
