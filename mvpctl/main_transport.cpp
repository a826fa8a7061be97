// mvpctl-transport: `mvpctl echo | pub | stats`, the subcommands that link Cyclone DDS (which
// loads OpenSSL and iceoryx at start, about 10 ms: kept out of the light mvpctl). Users run it
// through mvpctl, which execs it with their arguments (dispatch.hpp); it can also be run directly.
#include "commands.hpp"

int main(int argc, char** argv) {
  mvpd::cli::set_program_name("mvpctl");  // what the user typed
  CLI::App app{"mvpctl-transport — the pose-stream commands of mvpctl"};
  mvpd::cli::add_transport_commands(app);
  return mvpd::cli::run_main(app, argc, argv, MVPD_VERSION);
}
