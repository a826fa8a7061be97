// mvpctl calib board | solve (mvpctl-calib): the printable ChArUco board and the rig calibration
// from a recording of it (calibration_solve; docs/calibration.md).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <regex>

#include <unistd.h>

#include "commands.hpp"
#include "mvpd/base/atomic_file.hpp"
#include "mvpd/calibration/board.hpp"
#include "mvpd/calibration/solve/board_image.hpp"
#include "mvpd/calibration/solve/compare.hpp"
#include "mvpd/calibration/solve/detect.hpp"
#include "mvpd/calibration/solve/report.hpp"
#include "mvpd/calibration/solve/solve.hpp"
#include "mvpd/capture/recording.hpp"
#include "mvpd/cli/output.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/config/load.hpp"

namespace mvpd::cli {
namespace {

namespace fs = std::filesystem;

struct BoardArgs {
  std::string squares = "7x5";
  double square_mm = 80;
  double marker_mm = 60;
  std::string dictionary = "DICT_5X5_100";
  std::string output, png, pdf;
  std::string paper = "A4";
  double dpi = 300;
};

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes,
                 const std::string& flag) {
  Status s = write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  if (!s.ok()) fail(s.error(), flag);
}

void run_board(const BoardArgs& a) {
  static const std::regex kSquares("([0-9]{1,3})x([0-9]{1,3})");
  std::smatch m;
  if (!std::regex_match(a.squares, m, kSquares))
    fail(kExitBadInput,
         "calib board: --squares '" + a.squares + "' is not COLUMNSxROWS (e.g. 7x5)");
  calib::CharucoBoardSpec board;
  board.squares_x = std::stoi(m[1]);
  board.squares_y = std::stoi(m[2]);
  board.square_mm = a.square_mm;
  board.marker_mm = a.marker_mm;
  board.dictionary = a.dictionary;
  const auto problems = calib::board_problems(board);
  if (!problems.empty()) {
    const calib::BoardProblem& p = problems.front();
    const char* flags = "--squares";
    switch (p.field) {
      case calib::BoardField::kMarkers:
        flags = "--squares, --dictionary";
        break;
      case calib::BoardField::kDictionary:
        flags = "--dictionary";
        break;
      case calib::BoardField::kMarkerMm:
        flags = "--marker-mm";
        break;
      case calib::BoardField::kSquareMm:
        flags = "--square-mm";
        break;
      case calib::BoardField::kSquares:
        break;
    }
    fail(kExitBadInput, std::string("calib board: ") + flags + ": " + p.message);
  }
  // Everything is made before anything is written: a board that does not fit the paper leaves
  // no files behind.
  std::vector<std::uint8_t> png, pdf;
  if (!a.png.empty()) {
    auto r = calib::board_png(board, a.dpi);
    if (!r.ok()) fail(r.error(), "--png");
    png = std::move(r).value();
  }
  if (!a.pdf.empty()) {
    auto r = calib::board_pdf(board, a.paper);
    if (!r.ok()) fail(r.error(), "--pdf");
    pdf = std::move(r).value();
  }
  write_output(a.output, calib::board_yaml(board), "-o");
  if (!a.png.empty()) {
    write_bytes(a.png, png, "--png");
    std::fprintf(stderr, "wrote %s: %.0f x %.0f mm at %.0f dpi (print at 100 %%)\n", a.png.c_str(),
                 board.width_mm(), board.height_mm(), a.dpi);
  }
  if (!a.pdf.empty()) {
    write_bytes(a.pdf, pdf, "--pdf");
    std::fprintf(stderr, "wrote %s: %s page, board %.0f x %.0f mm at true scale\n", a.pdf.c_str(),
                 a.paper.c_str(), board.width_mm(), board.height_mm());
  }
}

struct SolveArgs {
  std::string recording, board, output, report, config, coverage;
  std::string intrinsics = "solve";
  std::string distortion = "k1k2p1p2k3";
  std::string origin;
  int min_corners = 6;
  int min_shared = -1;  // -1: weak links are reported, not refused
  int every = 1;
  int threads = 2;
  bool quiet = false;
};

calib::WorldOrigin parse_origin(const std::string& text) {
  calib::WorldOrigin o;
  if (text.empty()) return o;
  static const std::regex kFrame("frame:([0-9]{1,12})");
  static const std::regex kFloor("board-on-floor(:([0-9]{1,12}))?");
  std::smatch m;
  if (std::regex_match(text, m, kFrame)) {
    o.kind = calib::WorldOrigin::Kind::kFrame;
    o.frame = std::stoll(m[1]);
  } else if (std::regex_match(text, m, kFloor)) {
    o.kind = calib::WorldOrigin::Kind::kBoardOnFloor;
    if (m[2].matched) o.frame = std::stoll(m[2]);
  } else {
    fail(kExitBadInput,
         "calib solve: --origin '" + text + "' is neither frame:N nor board-on-floor[:N]");
  }
  return o;
}

// An output file's directory must exist and be writable, and the path must not be a directory:
// checked before the work, so that a long solve does not end in an unwritable path.
void check_output_file(const std::string& path, const std::string& flag) {
  if (path.empty() || path == "-") return;
  std::error_code ec;
  const fs::path p(path);
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (fs::is_directory(p, ec))
    fail(kExitBadInput, "calib solve: " + flag + " " + path + " is a directory, not a file");
  if (!fs::is_directory(dir, ec))
    fail(kExitBadInput,
         "calib solve: " + flag + " " + path + ": directory " + dir.string() + " does not exist");
  if (::access(dir.c_str(), W_OK) != 0)
    fail(kExitBadInput,
         "calib solve: " + flag + " " + path + ": directory " + dir.string() + " is not writable");
}

// The coverage images' directory: created now (with its parents) or refused.
std::string prepare_coverage_dir(const SolveArgs& a) {
  std::string dir = a.coverage;
  if (dir.empty()) {
    const std::string beside = a.report.empty() ? a.output : a.report;
    if (beside == "-") return {};
    dir = fs::path(beside).parent_path().string();
    return dir.empty() ? "." : dir;  // checked with its file
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec))
    fail(kExitBadInput,
         "calib solve: --coverage " + dir + ": cannot create the directory" +
             (ec ? " (" + ec.message() + ")" : std::string(" (a file is in the way)")));
  if (::access(dir.c_str(), W_OK) != 0)
    fail(kExitBadInput, "calib solve: --coverage " + dir + ": the directory is not writable");
  return dir;
}

void run_solve(const SolveArgs& a) {
  check_output_file(a.output, "-o");
  check_output_file(a.report, "--report");
  const std::string coverage_dir = prepare_coverage_dir(a);
  const calib::WorldOrigin origin = parse_origin(a.origin);
  auto board = calib::load_board(a.board);
  if (!board.ok()) fail(board.error(), "--board");
  auto recording = capture::Recording::open(a.recording);
  if (!recording.ok()) fail(recording.error(), "--recording");
  capture::Recording& rec = recording.value();
  const std::string rig_path =
      a.config.empty() ? (fs::path(a.recording) / "rig.yaml").string() : a.config;
  config::RigConfig rig = load_rig_or_fail(rig_path, a.config.empty() ? "" : "--config");

  // The rig's cameras in the recording.
  std::vector<int> recorded(rig.cameras.size());
  std::vector<calib::CameraViews> views(rig.cameras.size());
  std::string missing;
  for (const auto& cam : rig.cameras)
    if (rec.camera_index(cam.name) < 0) missing += (missing.empty() ? "'" : ", '") + cam.name + "'";
  if (!missing.empty()) {
    std::string have;
    for (const auto& c : rec.cameras()) have += (have.empty() ? "" : ", ") + c.name;
    fail(kExitBadInput, "--recording " + a.recording + ": has no camera " + missing +
                            " of the rig " + rig_path + " (it holds " + have + ")");
  }
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    const auto& cam = rig.cameras[i];
    const int r = rec.camera_index(cam.name);
    const auto& rc = rec.cameras()[static_cast<std::size_t>(r)];
    if (cam.calibration.width > 0 &&
        (rc.width != cam.calibration.width || rc.height != cam.calibration.height))
      fail(kExitBadInput, "--recording " + a.recording + ": camera '" + cam.name +
                              "' was recorded at " + std::to_string(rc.width) + "x" +
                              std::to_string(rc.height) + " but the rig " + rig_path +
                              " calibrates it at " + std::to_string(cam.calibration.width) + "x" +
                              std::to_string(cam.calibration.height));
    recorded[i] = r;
    views[i].camera = cam.calibration;
    views[i].camera.name = cam.name;
    views[i].camera.width = rc.width;
    views[i].camera.height = rc.height;
  }
  if (rec.sets().empty())
    fail(kExitBadInput, "--recording " + a.recording + ": the recording has no frame sets");

  // 1. Detection, camera by camera.
  const calib::CharucoDetector detector(board.value());
  const std::size_t sets = rec.sets().size();
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    const auto& rc = rec.cameras()[static_cast<std::size_t>(recorded[i])];
    const int channels = rc.format == capture::PixelFormat::kGray8 ? 1 : 3;
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(rc.width) * rc.height * channels);
    int found = 0;
    for (std::size_t s = 0; s < sets; s += static_cast<std::size_t>(std::max(1, a.every))) {
      Status st = rec.read_frame(recorded[i], s, pixels.data(), pixels.size());
      if (!st.ok()) fail(st.error(), "--recording");
      calib::BoardView v = detector.detect(pixels.data(), rc.width, rc.height,
                                           static_cast<std::size_t>(rc.width) * channels, channels);
      ++views[i].frames;
      if (v.ids.empty()) continue;
      v.frame = static_cast<std::int64_t>(s);
      ++found;
      views[i].views.push_back(std::move(v));
      if (!a.quiet && (views[i].frames % 50 == 0))
        std::fprintf(stderr, "detecting: %s: %lld/%zu frames, board in %d\n", rc.name.c_str(),
                     static_cast<long long>(views[i].frames), sets, found);
    }
    if (!a.quiet)
      std::fprintf(stderr, "detecting: %s: done, board in %d of %lld frames\n", rc.name.c_str(),
                   found, static_cast<long long>(views[i].frames));
  }

  // 2. Solve.
  calib::SolveOptions options;
  options.intrinsics =
      a.intrinsics == "fixed" ? calib::IntrinsicsMode::kFixed : calib::IntrinsicsMode::kSolve;
  options.distortion = a.distortion == "k1k2"       ? calib::DistortionModel::kK1K2
                       : a.distortion == "k1k2p1p2" ? calib::DistortionModel::kK1K2P1P2
                                                    : calib::DistortionModel::kK1K2P1P2K3;
  options.origin = origin;
  options.min_corners = a.min_corners;
  if (a.min_shared >= 0) options.min_shared = a.min_shared;
  options.threads = a.threads;
  if (!a.quiet)
    options.progress = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  if (options.intrinsics == calib::IntrinsicsMode::kFixed) {
    for (const auto& v : views)
      if (!(v.camera.fx() > 0))
        fail(kExitBadInput, "calib solve: --intrinsics fixed, but camera '" + v.camera.name +
                                "' of " + rig_path + " has no intrinsics");
  }
  auto solved = calib::solve_rig(views, board.value(), options);
  if (!solved.ok()) fail(solved.error());
  const calib::SolveResult& result = solved.value();

  // 3. Outputs: the rig (sources and settings kept, calibrations replaced), report, coverage.
  // A rig with an excluded camera, or (with --min-shared) a weak link, is refused: the report is
  // written (it holds the other cameras' calibrations and says why), the rig is not.
  if (!a.report.empty())
    write_output(a.report, calib::report_json(result, board.value(), a.recording), "--report");
  std::string refusal;
  for (const auto& e : result.report.excluded) refusal += (refusal.empty() ? "" : "; ") + e.reason;
  if (a.min_shared >= 0)
    for (const auto& w : result.report.weak_links)
      refusal += (refusal.empty() ? "" : "; ") + w.sentence + " (--min-shared " +
                 std::to_string(a.min_shared) + ")";
  if (!refusal.empty()) {
    std::cout << calib::report_summary(result);
    fail(kExitFailure, "calib solve: " + refusal + "; no rig written" +
                           (a.report.empty() ? "" : " (the report " + a.report + " says more)"));
  }
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    calib::Camera c = result.cameras[i];
    c.name = rig.cameras[i].name;
    rig.cameras[i].calibration = c;
  }
  std::string text = "# calibrated by mvpctl calib solve from " + a.recording + " (board " +
                     a.board + "); rms " + std::to_string(result.report.rms_px) + " px\n" +
                     config::to_yaml(rig);
  write_output(a.output, text, "-o");
  if (!coverage_dir.empty()) {
    for (const auto& cam : result.report.cameras) {
      auto png = calib::coverage_png(cam);
      if (!png.ok()) fail(png.error());
      write_bytes((fs::path(coverage_dir) / (cam.name + ".coverage.png")).string(), png.value(),
                  "--coverage");
    }
  }
  std::cout << calib::report_summary(result);
  if (a.output != "-") std::cout << "wrote " << a.output << "\n";
}

struct CompareArgs {
  std::string reference, solved, aligned;
  bool no_align = false;
  bool json = false;
};

// Scores a solved rig against a reference (the truth of a synthetic rig, or an earlier
// calibration): the figures docs/calibration.md quotes.
void run_compare(const CompareArgs& a) {
  std::vector<calib::Camera> ref, sol;
  for (const auto& c : load_rig_or_fail(a.reference, "--reference").cameras) {
    ref.push_back(c.calibration);
    ref.back().name = c.name;
  }
  config::RigConfig solved = load_rig_or_fail(a.solved, "--solved");
  for (const auto& c : solved.cameras) {
    sol.push_back(c.calibration);
    sol.back().name = c.name;
  }
  auto r = calib::compare_rigs(ref, sol, !a.no_align);
  if (!r.ok()) fail(kExitBadInput, "calib compare: " + a.solved + ": " + r.error().message);
  if (!a.aligned.empty()) {
    const auto moved = calib::apply_alignment(sol, r.value());
    for (std::size_t i = 0; i < solved.cameras.size(); ++i)
      solved.cameras[i].calibration = moved[i];
    write_output(a.aligned,
                 "# " + a.solved + " moved into the world of " + a.reference +
                     " by mvpctl calib compare\n" + config::to_yaml(solved),
                 "--aligned");
  }
  std::cout << (a.json ? calib::agreement_json(r.value()) : calib::agreement_summary(r.value()));
}

}  // namespace

void add_calib_solve_commands(CLI::App& app) {
  CLI::App* calib = app.add_subcommand("calib", describe("calib"));
  calib->require_subcommand(1);

  static BoardArgs board;
  CLI::App* b = calib->add_subcommand(
      "board", "Write a ChArUco board file and a printable image of it (PNG, PDF)");
  b->add_option("--squares", board.squares, "squares COLUMNSxROWS")->capture_default_str();
  b->add_option("--square-mm", board.square_mm, "square side, mm")->capture_default_str();
  b->add_option("--marker-mm", board.marker_mm, "marker side, mm (smaller than the square)")
      ->capture_default_str();
  b->add_option("--dictionary", board.dictionary,
                "ArUco dictionary (DICT_4X4_50 ... DICT_APRILTAG_36h11)")
      ->capture_default_str();
  b->add_option("-o,--output", board.output, "board YAML to write")->required();
  b->add_option("--png", board.png, "also write the board as a PNG at --dpi");
  b->add_option("--dpi", board.dpi, "PNG resolution (stored in the file)")->capture_default_str();
  b->add_option("--pdf", board.pdf, "also write a PDF page with the board at true scale");
  b->add_option("--paper", board.paper, "PDF paper: A4, A3, A2, A1, A0, letter, tabloid")
      ->capture_default_str();
  b->callback([] { run_board(board); });

  static SolveArgs solve;
  CLI::App* s = calib->add_subcommand(
      "solve", "Calibrate the rig from a recording of a ChArUco board (bundle adjustment)");
  s->add_option("--recording", solve.recording, "recording directory (mvpctl record)")->required();
  s->add_option("--board", solve.board, "board file (mvpctl calib board)")->required();
  s->add_option("-o,--output", solve.output, "rig YAML to write")->required();
  s->add_option("--report", solve.report, "report JSON to write");
  s->add_option("--config", solve.config,
                "rig whose cameras to calibrate, sources and settings kept (default: the "
                "recording's rig.yaml)");
  s->add_option("--coverage", solve.coverage,
                "directory for <camera>.coverage.png (default: beside --report, else beside -o)");
  s->add_option("--intrinsics", solve.intrinsics, "solve, or keep the rig's (fixed)")
      ->check(CLI::IsMember({"solve", "fixed"}))
      ->capture_default_str();
  s->add_option("--distortion", solve.distortion,
                "lens model solved: k1k2p1p2k3 (OpenCV's 5 coefficients), k1k2p1p2 (k3 = 0) or "
                "k1k2 (no tangential terms either)")
      ->check(CLI::IsMember({"k1k2p1p2k3", "k1k2p1p2", "k1k2"}))
      ->capture_default_str();
  s->add_option("--origin", solve.origin,
                "world frame: frame:N (the board of recording set N; default: the set seen by "
                "most cameras) or board-on-floor[:N] (z up from the board lying on the floor; "
                "default: the first set with the board)");
  s->add_option("--min-corners", solve.min_corners, "views with fewer corners are skipped")
      ->check(CLI::Range(4, 10000))
      ->capture_default_str();
  s->add_option("--min-shared", solve.min_shared,
                "refuse a rig whose spanning tree ties a camera by fewer shared views (exit 1, "
                "naming what to record); without it weak links under 20 are reported")
      ->check(CLI::Range(0, 1000000));
  s->add_option("--every", solve.every, "use every Nth frame set")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  s->add_option("--threads", solve.threads, "solver threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  s->add_flag("--quiet", solve.quiet, "no progress lines on stderr");
  s->callback([] { run_solve(solve); });

  static CompareArgs compare;
  CLI::App* c = calib->add_subcommand(
      "compare", "Score a solved rig against a reference rig (centres, rotations, focal lengths)");
  c->add_option("--reference", compare.reference, "the reference rig YAML (e.g. the truth)")
      ->required();
  c->add_option("--solved", compare.solved, "the rig YAML to score (e.g. calib solve's)")
      ->required();
  c->add_flag("--no-align", compare.no_align,
              "compare in the reference world as solved (no rigid alignment first)");
  c->add_flag("--json", compare.json, "machine-readable output");
  c->add_option("--aligned", compare.aligned,
                "also write the solved rig moved into the reference world (the alignment)");
  c->callback([] { run_compare(compare); });
}

}  // namespace mvpd::cli
