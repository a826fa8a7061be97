// mvpctl's subcommands and the six programs that implement them. Users only ever type
// `mvpctl <subcommand>`: the light `mvpctl` (no LibTorch, OpenCV, Aravis or Cyclone DDS, so it
// starts in a few milliseconds) implements config, calib import and show, eval and track and runs
// the helpers for the rest, git-style (dispatch.hpp): `mvpctl-transport` links Cyclone DDS (which
// loads OpenSSL and iceoryx: about 10 ms per start, half the light binary's budget), `mvpctl-view`
// the viewer and the HTTP server, `mvpctl-capture` capture (OpenCV, Aravis), `mvpctl-calib` the
// ChArUco solve (OpenCV aruco, Ceres), `mvpctl-model` LibTorch.
//
// Each add_*_commands() registers one module's subcommands on an app; a subcommand reports
// failure through fail() (mvpd/cli/exit.hpp: one line on stderr, exit status from base's table).
#pragma once

#include <CLI/CLI.hpp>
#include <string_view>

#include "mvpd/cli/exit.hpp"

namespace mvpd::cli {

struct CommandInfo {
  const char* name;
  const char* description;  // the one line `mvpctl --help` prints
  const char* program;      // the executable: mvpctl, mvpctl-transport, -view, -capture or -model
};

// Every subcommand, in the order `mvpctl --help` lists them. The programs register their own
// subcommands with these descriptions, so the light mvpctl's listing cannot drift from them.
inline constexpr CommandInfo kCommands[] = {
    {"config", "Validate and resolve rig YAML files", "mvpctl"},
    {"calib", "Import and inspect camera calibrations", "mvpctl"},
    {"model", "Create and convert MvP checkpoints", "mvpctl-model"},
    {"infer", "Run MvP on one set of synchronized images; print poses as JSON", "mvpctl-model"},
    {"bench", "Time MvP inference per stage over view and instance counts", "mvpctl-model"},
    {"record", "Record synchronized frame sets from a rig", "mvpctl-capture"},
    {"replay-info", "Describe a recording (cameras, sets, rate, skew)", "mvpctl-capture"},
    {"fake-gige", "Serve Aravis's GigE Vision fake camera on a loopback address until stopped",
     "mvpctl-capture"},
    {"echo", "Print pose frames received on the pose topic", "mvpctl-transport"},
    {"pub", "Publish pose frames (synthetic) on the pose topic", "mvpctl-transport"},
    {"stats", "Receive rate, latency p50/p99 and sequence gaps of the pose stream",
     "mvpctl-transport"},
    {"frames-stats",
     "Receive one remote camera's frames (a capture node's frames topic): rate, bandwidth, "
     "latency, CPU",
     "mvpctl-transport"},
    {"view", "Serve the live 3D web viewer of a rig's pose stream and camera previews",
     "mvpctl-view"},
    {"eval", "Accuracy metrics of the MvP paper (AP/Recall/MPJPE or PCP) on predictions with GT",
     "mvpctl"},
    {"track",
     "Replay the rig's tracker over raw predictions (mvpctl predict --raw-output); write the "
     "tracked frames file",
     "mvpctl"},
    {"train",
     "Train or fine-tune MvP on the rig's synthetic cameras or CMU Panoptic data (official loss "
     "and schedule)",
     "mvpctl-model"},
    {"predict",
     "Run a model over a synthetic sequence or a recording with ground truth; write the frames "
     "file mvpctl eval reads",
     "mvpctl-model"},
};

// The entry for `name`, or nullptr.
inline const CommandInfo* find_command(std::string_view name) {
  for (const CommandInfo& c : kCommands)
    if (name == c.name) return &c;
  return nullptr;
}

// The description of a subcommand listed in kCommands (empty for any other name).
inline std::string describe(std::string_view name) {
  const CommandInfo* c = find_command(name);
  return c ? c->description : "";
}

// A subcommand of an mvpctl command that another program implements: `mvpctl calib board` and
// `calib solve` run mvpctl-calib (OpenCV's aruco and Ceres), while `calib import | show` stay in
// the light mvpctl.
struct NestedCommandInfo {
  const char* command;     // "calib"
  const char* subcommand;  // "solve"
  const char* description;
  const char* program;
};
inline constexpr NestedCommandInfo kNestedCommands[] = {
    {"calib", "board", "Write a ChArUco board file and a printable image of it (PNG, PDF)",
     "mvpctl-calib"},
    {"calib", "solve", "Calibrate the rig from a recording of a ChArUco board (bundle adjustment)",
     "mvpctl-calib"},
    {"calib", "compare",
     "Score a solved rig against a reference rig (centres, rotations, focal lengths)",
     "mvpctl-calib"},
};
inline const NestedCommandInfo* find_nested_command(std::string_view command,
                                                    std::string_view subcommand) {
  for (const NestedCommandInfo& c : kNestedCommands)
    if (command == c.command && subcommand == c.subcommand) return &c;
  return nullptr;
}

// mvpctl
void add_config_commands(CLI::App& app);
void add_calib_commands(CLI::App& app);
void add_eval_commands(CLI::App& app);   // eval (cmd_eval.cpp)
void add_track_commands(CLI::App& app);  // track (cmd_track.cpp)
// mvpctl-transport
void add_transport_commands(CLI::App& app);  // echo, pub, stats, frames-stats (cmd_transport.cpp)
// mvpctl-view
void add_view_commands(CLI::App& app);  // view (cmd_view.cpp)
// mvpctl-calib
void add_calib_solve_commands(CLI::App& app);  // calib board, calib solve (cmd_calib_solve.cpp)
// mvpctl-capture
void add_capture_commands(CLI::App& app);  // record, replay-info, fake-gige (cmd_capture.cpp)
// mvpctl-model
void add_model_commands(CLI::App& app);      // model init | convert (cmd_model.cpp)
void add_inference_commands(CLI::App& app);  // infer (cmd_infer.cpp)
void add_bench_commands(CLI::App& app);      // bench (cmd_bench.cpp)
void add_train_commands(CLI::App& app);      // train, train plot (cmd_train.cpp)
void add_predict_commands(CLI::App& app);    // predict (cmd_predict.cpp)

}  // namespace mvpd::cli
