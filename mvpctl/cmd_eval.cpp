// mvpctl eval: the accuracy metrics of the MvP paper (AP@25..150 mm, Recall@500 mm and MPJPE for
// Panoptic-style data; PCP per actor, average and per bone group for Shelf/Campus-style data),
// computed exactly as the official evaluation code does. docs/evaluation.md has the definitions.
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "mvpd/cli/output.hpp"
#include "mvpd/evaluation/breakdown.hpp"
#include "mvpd/evaluation/input.hpp"
#include "mvpd/evaluation/panoptic.hpp"
#include "mvpd/evaluation/pcp.hpp"
#include "mvpd/evaluation/report.hpp"
#include "mvpd/evaluation/tracking.hpp"

namespace mvpd::cli {
namespace {

namespace ev = mvpd::evaluation;

struct EvalArgs {
  std::string input;
  std::string format = "auto";
  std::string json_out;
  double threshold = 0.0;
  CLI::Option* threshold_opt = nullptr;
  bool threshold_all = false;
  std::vector<double> thresholds_mm;
  double recall_mm = 500.0;
  std::size_t actors = 0;
  bool entries = false;
  std::vector<double> sweep;
  bool tracking = false;         // --tracking: CLEAR MOT, IDF1 and jitter instead
  bool raw_predictions = false;  // --raw-predictions: predictions without ids
};

ev::PanopticOptions panoptic_options(const EvalArgs& a) {
  ev::PanopticOptions po;
  if (!a.thresholds_mm.empty()) po.thresholds_mm = a.thresholds_mm;
  po.recall_threshold_mm = a.recall_mm;
  po.mpjpe_threshold_mm = a.recall_mm;
  return po;
}

ev::PcpOptions pcp_options(const EvalArgs& a, const ev::EvalInput& input) {
  ev::PcpOptions po;
  po.num_actors = a.actors ? a.actors : input.num_actors;
  po.recall_threshold_mm = a.recall_mm;
  return po;
}

ev::PanopticMetrics run_panoptic(const EvalArgs& a, const ev::EvalInput& input) {
  auto metrics = ev::evaluate_panoptic(input.frames, panoptic_options(a));
  if (!metrics.ok()) fail(metrics.error(), a.input);
  if (metrics->frames_without_gt > 0) {
    spdlog::warn("{}: {} frames have no GT person and were skipped, as the official code does",
                 a.input, metrics->frames_without_gt);
  }
  return std::move(metrics).value();
}

ev::PcpMetrics run_pcp(const EvalArgs& a, const ev::EvalInput& input) {
  auto metrics = ev::evaluate_pcp(input.frames, pcp_options(a, input));
  if (!metrics.ok()) fail(metrics.error(), a.input);
  if (metrics->frames_without_predictions > 0) {
    spdlog::warn(
        "{}: {} frames have an actor but no kept prediction; the official code crashes there, "
        "we count their actors as misses",
        a.input, metrics->frames_without_predictions);
  }
  return std::move(metrics).value();
}

// --sweep: the same input at several confidence thresholds, one table line each.
void run_sweep(const EvalArgs& a, ev::EvalInput& input, nlohmann::json& doc, std::string& table) {
  nlohmann::json points = nlohmann::json::array();
  if (input.style == ev::Style::kPanoptic) {
    std::vector<ev::PanopticSweepPoint> sweep;
    for (double t : a.sweep) {
      ev::apply_score_threshold(input.frames, t);
      sweep.push_back({t, run_panoptic(a, input)});
      nlohmann::json point = ev::to_json(sweep.back().metrics);
      point["score_threshold"] = t;
      point.erase("format");
      points.push_back(point);
    }
    table = ev::format_sweep(sweep);
    doc["format"] = "panoptic";
  } else {
    std::vector<ev::PcpSweepPoint> sweep;
    for (double t : a.sweep) {
      ev::apply_score_threshold(input.frames, t);
      sweep.push_back({t, run_pcp(a, input)});
      nlohmann::json point = ev::to_json(sweep.back().metrics);
      point["score_threshold"] = t;
      points.push_back(point);
    }
    table = ev::format_sweep(sweep);
    doc["format"] = ev::style_name(input.style);
  }
  doc["sweep"] = points;
}

// --tracking: the tracking metrics (match distance --recall-mm) on the same parsed input.
void run_tracking(const EvalArgs& a, const ev::EvalInput& input) {
  if (!a.sweep.empty() || a.entries || !a.thresholds_mm.empty() || a.actors) {
    fail(kExitBadInput, "--tracking takes none of --sweep, --entries, --thresholds-mm, --actors");
  }
  ev::TrackingOptions options;
  options.threshold_mm = a.recall_mm;
  options.untracked_predictions = a.raw_predictions;
  auto metrics = ev::evaluate_tracking(input.frames, options);
  if (!metrics.ok()) fail(kExitBadInput, a.input + ": " + metrics.error().message);
  nlohmann::json doc = ev::to_json(*metrics);
  doc["input"] = a.input;
  if (a.json_out != "-") std::cout << ev::format_table(*metrics);
  if (!a.json_out.empty()) write_output(a.json_out, doc.dump(1) + "\n", "--json");
}

void run_eval(const EvalArgs& a) {
  ev::InputOptions options;
  if (a.format != "auto") {
    auto style = ev::parse_style(a.format);
    if (!style.ok()) fail(kExitBadInput, "--format: " + style.error().message);
    options.style = style.value();
  }
  if (a.threshold_opt->count() && !a.sweep.empty()) {
    fail(kExitBadInput, "give either --threshold or --sweep, not both");
  }
  if (a.threshold_opt->count()) {
    if (!std::isfinite(a.threshold)) fail(kExitBadInput, "--threshold: must be a finite number");
    options.score_threshold = a.threshold;
  } else if (a.threshold_all) {
    fail(kExitBadInput, "--threshold-all-rows needs --threshold T");
  }
  options.threshold_all_rows = a.threshold_all;
  for (double t : a.sweep) {
    if (!std::isfinite(t)) fail(kExitBadInput, "--sweep: every threshold must be a finite number");
  }
  if (!a.sweep.empty()) {
    // Every row's flag comes from its score; rows need no "valid".
    options.score_threshold = a.sweep.front();
    options.threshold_all_rows = true;
  }
  for (double t : a.thresholds_mm) {
    if (!(std::isfinite(t) && t > 0)) {
      fail(kExitBadInput, "--thresholds-mm: every threshold must be a positive number of mm");
    }
  }
  if (!(std::isfinite(a.recall_mm) && a.recall_mm > 0)) {
    fail(kExitBadInput, "--recall-mm: must be a positive number of mm");
  }

  auto input = ev::load_eval_input(a.input, options);
  if (!input.ok()) fail(input.error());
  spdlog::info("{}: {} frames, {} joints, {}-style ({})", a.input, input->frames.size(),
               input->num_joints, ev::style_name(input->style), input->style_reason);
  if (a.raw_predictions && !a.tracking) fail(kExitBadInput, "--raw-predictions needs --tracking");
  if (a.tracking) return run_tracking(a, *input);

  nlohmann::json doc;
  std::string table;
  if (!a.sweep.empty()) {
    run_sweep(a, *input, doc, table);
  } else if (input->style == ev::Style::kPanoptic) {
    const ev::PanopticMetrics metrics = run_panoptic(a, *input);
    doc = ev::to_json(metrics, a.entries);
    table = ev::format_table(metrics);
    auto breakdown =
        ev::pose_breakdown(input->frames, metrics, panoptic_options(a).mpjpe_threshold_mm);
    if (!breakdown.ok()) fail(breakdown.error(), a.input);
    doc["breakdown"] = ev::to_json(*breakdown);
    table += ev::format_table(*breakdown);
  } else {
    const ev::PcpMetrics metrics = run_pcp(a, *input);
    doc = ev::to_json(metrics);
    doc["format"] = ev::style_name(input->style);
    table = ev::format_table(metrics, input->style);
  }
  doc["input"] = a.input;
  doc["format_reason"] = input->style_reason;
  if (options.score_threshold && a.sweep.empty()) doc["score_threshold"] = *options.score_threshold;

  if (a.json_out != "-") std::cout << table;
  if (!a.json_out.empty()) write_output(a.json_out, doc.dump(1) + "\n", "--json");
}

}  // namespace

void add_eval_commands(CLI::App& app) {
  static EvalArgs args;
  CLI::App* cmd = app.add_subcommand("eval", describe("eval"));
  cmd->add_option("FILE", args.input, "frames JSON: per frame, GT persons and predicted rows")
      ->required();
  cmd->add_option("--format", args.format, "panoptic, shelf, campus, or auto (from the file)")
      ->check(CLI::IsMember({"auto", "panoptic", "shelf", "campus"}))
      ->capture_default_str();
  cmd->add_option("--json", args.json_out,
                  "also write the metrics as JSON to this file (- = stdout)");
  args.threshold_opt =
      cmd->add_option("--threshold", args.threshold,
                      "score threshold for rows without \"valid\": valid = score > T ? 0 : -1");
  cmd->add_flag("--threshold-all-rows", args.threshold_all,
                "apply --threshold to every row, replacing the file's \"valid\"");
  cmd->add_option("--thresholds-mm", args.thresholds_mm,
                  "Panoptic AP thresholds in mm (default 25,50,75,100,125,150)")
      ->delimiter(',');
  cmd->add_option("--recall-mm", args.recall_mm, "Recall/MPJPE match distance in mm")
      ->capture_default_str();
  cmd->add_option("--actors", args.actors,
                  "Shelf/Campus: number of actors (default: from the data)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--sweep", args.sweep,
                  "confidence sweep: evaluate with valid = score > T for each T (e.g. 0.1,0.2,0.3)")
      ->delimiter(',');
  cmd->add_flag("--entries", args.entries,
                "Panoptic: include the per-prediction eval_list in --json");
  cmd->add_flag("--tracking", args.tracking,
                "tracking metrics (MOTA, MOTP, IDF1, id switches, jitter) on GT and prediction "
                "ids; --recall-mm is the match distance");
  cmd->add_flag("--raw-predictions", args.raw_predictions,
                "with --tracking: the predictions carry no ids (raw network output)");
  cmd->callback([] { run_eval(args); });
}

}  // namespace mvpd::cli
