// mvpctl subcommands. Each add_*_commands() registers one module's subcommands on the app; a
// subcommand reports failure by throwing CLI::RuntimeError(exit_code) after printing its one-line
// message to stderr (exit 2 = bad input, 1 = runtime failure).
#pragma once

#include <CLI/CLI.hpp>

namespace mvpd::cli {

inline constexpr int kExitBadInput = 2;
inline constexpr int kExitFailure = 1;

// Prints "mvpctl: <message>" to stderr and aborts the subcommand with `code`.
[[noreturn]] void fail(int code, const std::string& message);

void add_config_commands(CLI::App& app);
void add_calib_commands(CLI::App& app);
void add_model_commands(CLI::App& app);      // model init (cmd_model.cpp)
void add_inference_commands(CLI::App& app);  // infer (cmd_infer.cpp)
void add_bench_commands(CLI::App& app);      // bench (cmd_bench.cpp)
void add_capture_commands(CLI::App& app);    // record, replay-info, fake-gige (cmd_capture.cpp)
void add_transport_commands(CLI::App& app);  // echo, pub, stats (cmd_transport.cpp)

void add_eval_commands(CLI::App& app);  // eval (cmd_eval.cpp)
void add_train_commands(CLI::App& app);  // train, train plot (cmd_train.cpp)
void add_predict_commands(CLI::App& app);  // predict (cmd_predict.cpp)
}  // namespace mvpd::cli
