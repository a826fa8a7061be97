// mvpctl: configuration, calibration and evaluation tools for mvpd, and the front door to the
// pose-stream, viewer, capture and model commands, which it runs from mvpctl-transport,
// mvpctl-view, mvpctl-capture and mvpctl-model (dispatch.hpp). Links no LibTorch, OpenCV, Aravis or
// Cyclone DDS: `mvpctl
// --version` and `mvpctl config check` start in milliseconds (docs/performance.md), and no
// allocator tuning for tensors here.
#include "commands.hpp"
#include "dispatch.hpp"

namespace {

// A helper's subcommand as mvpctl lists it. It is reached only if dispatch_to_helper() let an
// argument order through that CLI11 still maps to it; it then execs the helper all the same.
// Its own --help is off and every argument after it is left unparsed, so the helper answers both.
void add_helper_stub(CLI::App& app, const char* name, char** argv) {
  CLI::App* stub = app.add_subcommand(name, mvpd::cli::describe(name));
  stub->set_help_flag();
  stub->allow_extras();
  stub->prefix_command();
  stub->callback([name, argv] { mvpd::cli::exec_helper(name, argv); });
}

}  // namespace

int main(int argc, char** argv) {
  mvpd::cli::set_program_name("mvpctl");
  mvpd::cli::dispatch_to_helper(argc, argv);

  CLI::App app{"mvpctl — tools for the mvpd multi-camera 3D pose service"};
  app.footer(
      "model, infer, bench, train and predict run mvpctl-model; record, replay-info and "
      "fake-gige run mvpctl-capture; calib board and calib solve run mvpctl-calib; echo, pub and "
      "stats run mvpctl-transport; view runs mvpctl-view (installed beside mvpctl). "
      "`mvpctl SUBCOMMAND --help` shows "
      "each one's options.");
  mvpd::cli::add_config_commands(app);
  mvpd::cli::add_calib_commands(app);
  // calib board | solve: listed under `mvpctl calib --help`, run by mvpctl-calib.
  if (CLI::App* calib = app.get_subcommand("calib")) {
    for (const auto& n : mvpd::cli::kNestedCommands) {
      CLI::App* stub = calib->add_subcommand(n.subcommand, n.description);
      stub->set_help_flag();
      stub->allow_extras();
      stub->prefix_command();
      stub->callback([n, argv] {
        const std::string what = std::string(n.command) + " " + n.subcommand;
        mvpd::cli::exec_program(n.program, what.c_str(), argv);
      });
    }
  }
  for (const char* name : {"model", "infer", "bench", "record", "replay-info"})
    add_helper_stub(app, name, argv);
#ifdef MVPD_HAVE_FAKE_GIGE
  add_helper_stub(app, "fake-gige", argv);
#endif
  for (const char* name : {"echo", "pub", "stats", "frames-stats", "view"}) add_helper_stub(app, name, argv);
  mvpd::cli::add_eval_commands(app);
  mvpd::cli::add_track_commands(app);
  for (const char* name : {"train", "predict"}) add_helper_stub(app, name, argv);
  return mvpd::cli::run_main(app, argc, argv, MVPD_VERSION);
}
