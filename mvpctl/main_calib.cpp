// mvpctl-calib: `mvpctl calib board | solve`, the calibration commands that link OpenCV's aruco
// module and Ceres (calibration_solve) and capture's recording reader. The light mvpctl keeps
// `calib import | show` and execs this program for these two (dispatch.hpp); it can also be run
// directly.
#include "commands.hpp"

int main(int argc, char** argv) {
  mvpd::cli::set_program_name("mvpctl");  // what the user typed
  CLI::App app{"mvpctl-calib — the board and solve commands of mvpctl calib"};
  mvpd::cli::add_calib_solve_commands(app);
  return mvpd::cli::run_main(app, argc, argv, MVPD_VERSION);
}
