// mvpctl-capture: `mvpctl record | replay-info | fake-gige`, the subcommands that link capture
// (OpenCV for synthetic rendering and codecs, Aravis for GigE). Users run it through mvpctl,
// which execs it with their arguments (dispatch.hpp); it can also be run directly.
#include "commands.hpp"

int main(int argc, char** argv) {
  mvpd::cli::set_program_name("mvpctl");  // what the user typed
  CLI::App app{"mvpctl-capture — the recording and camera commands of mvpctl"};
  mvpd::cli::add_capture_commands(app);
  return mvpd::cli::run_main(app, argc, argv, MVPD_VERSION);
}
