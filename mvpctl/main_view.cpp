// mvpctl-view: `mvpctl view`, the live web viewer (Cyclone DDS and the Beast HTTP server: kept
// out of the light mvpctl and out of mvpctl-transport). Users run it through mvpctl, which execs
// it with their arguments (dispatch.hpp); it can also be run directly.
#include "commands.hpp"

int main(int argc, char** argv) {
  mvpd::cli::set_program_name("mvpctl");  // what the user typed
  CLI::App app{"mvpctl-view — the live web viewer of mvpctl"};
  mvpd::cli::add_view_commands(app);
  return mvpd::cli::run_main(app, argc, argv, MVPD_VERSION);
}
