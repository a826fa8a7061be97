// mvpctl-model: `mvpctl model | infer | bench | train | predict`, the subcommands that link
// LibTorch. Users run it through mvpctl, which execs it with their arguments (dispatch.hpp); it
// can also be run directly.
#include "commands.hpp"
#include "mvpd/cli/allocator.hpp"
#include "mvpd/cli/openmp.hpp"

int main(int argc, char** argv) {
  mvpd::cli::reexec_with_omp_wait_policy(argv);  // first: libgomp reads it when loaded
  mvpd::cli::tune_allocator_for_tensors();       // before any thread (LibTorch's pools) exists
  mvpd::cli::set_program_name("mvpctl");         // what the user typed
  CLI::App app{"mvpctl-model — the model commands of mvpctl (LibTorch)"};
  mvpd::cli::add_model_commands(app);
  mvpd::cli::add_inference_commands(app);
  mvpd::cli::add_bench_commands(app);
  mvpd::cli::add_train_commands(app);
  mvpd::cli::add_predict_commands(app);
  return mvpd::cli::run_main(app, argc, argv, MVPD_VERSION);
}
