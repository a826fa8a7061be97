// mvpctl track: the rig's tracker (mvpd::tracking, the code the daemon publishes through) replayed
// over the raw network output `mvpctl predict --raw-output` wrote, so that tracker settings can be
// compared on the same detections in a second instead of a new run of the network. Each frame's
// kept rows (valid >= 0, or score > --threshold) with their joint scores go into
// Tracker::update at the frame's capture time ("stamp_ns"); the output is the frames file
// predict writes for a tracked stream, for `mvpctl eval --tracking`. docs/tracking.md.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "frames_file.hpp"
#include "mvpd/cli/output.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/evaluation/input.hpp"
#include "mvpd/tracking/tracker.hpp"

namespace mvpd::cli {
namespace {

namespace ev = mvpd::evaluation;

struct TrackArgs {
  std::string input;
  std::string rig;
  std::string output;
  std::optional<double> threshold;  // none: the file's "valid" flags
  std::optional<double> fps;        // frames without stamp_ns are at frame / fps seconds
};

void run_track(const TrackArgs& a) {
  if (a.fps && !(std::isfinite(*a.fps) && *a.fps > 0))
    fail(kExitBadInput, "--fps must be positive");
  if (a.threshold && !(*a.threshold >= 0 && *a.threshold <= 1))
    fail(kExitBadInput, "--threshold must be a score 0..1");
  const config::RigConfig rig = load_rig_or_fail(a.rig, "--config");
  if (!rig.tracking.enabled)
    fail(kExitBadInput, "--config " + a.rig + ": tracking.enabled is false; nothing to replay");
  auto created = tracking::Tracker::create(rig.tracking.options);
  if (!created.ok()) fail(created.error(), "--config " + a.rig + ": tracking");
  tracking::Tracker tracker = std::move(created).value();

  ev::InputOptions options;
  options.style = ev::Style::kPanoptic;
  auto input = ev::load_eval_input(a.input, options);
  if (!input.ok()) fail(input.error());
  if (input->num_joints != static_cast<std::size_t>(rig.tracking.options.num_joints))
    fail(kExitBadInput, a.input + ": the rows have " + std::to_string(input->num_joints) +
                            " joints but " + a.rig + "'s tracking.num_joints is " +
                            std::to_string(rig.tracking.options.num_joints));

  std::string text = "{\"format\": \"panoptic\", \"frames\": [\n";
  std::vector<tracking::Detection> detections;
  std::vector<int> rows;  // input row of each detection
  std::size_t gt_total = 0, out_total = 0;
  for (std::size_t k = 0; k < input->frames.size(); ++k) {
    const ev::Frame& f = input->frames[k];
    std::int64_t stamp = f.stamp_ns;
    if (stamp < 0) {
      if (!a.fps)
        fail(kExitBadInput, a.input + ": frames[" + std::to_string(k) +
                                "] has no \"stamp_ns\" (mvpctl predict writes it); give --fps "
                                "to time the frames by their \"frame\" numbers");
      stamp = std::llround(static_cast<double>(f.frame) * 1e9 / *a.fps);
    }
    detections.clear();
    rows.clear();
    for (std::size_t r = 0; r < f.pred.size(); ++r) {
      const ev::PredRow& p = f.pred[r];
      // Compared in float32, as the pipeline compares its float scores with the threshold.
      const bool keep =
          a.threshold ? static_cast<float>(p.score) > static_cast<float>(*a.threshold) : p.kept();
      if (!keep) continue;
      tracking::Detection d;
      d.score = static_cast<float>(p.score);
      for (const auto& j : p.joints_mm)
        d.joints_mm.push_back(
            {static_cast<float>(j[0]), static_cast<float>(j[1]), static_cast<float>(j[2])});
      for (double c : p.joint_scores) d.joint_confidence.push_back(static_cast<float>(c));
      for (double c : p.appearance) d.appearance.push_back(static_cast<float>(c));
      detections.push_back(std::move(d));
      rows.push_back(static_cast<int>(r));
    }
    nlohmann::json frame = {{"frame", f.frame},
                            {"stamp_ns", stamp},
                            {"gt", nlohmann::json::array()},
                            {"pred", nlohmann::json::array()}};
    for (const auto& g : f.gt)
      if (g.present())
        frame["gt"].push_back(gt_row(g.joints_mm.data(), g.joints_mm.size(),
                                     g.has_id() ? std::optional<std::int64_t>(g.id) : std::nullopt,
                                     g.visible));
    for (const auto& t : tracker.update(detections, stamp))
      frame["pred"].push_back(
          track_row(t, "row", t.detection >= 0 ? rows[static_cast<std::size_t>(t.detection)] : -1));
    gt_total += frame["gt"].size();
    out_total += frame["pred"].size();
    text += frame.dump();
    text += k + 1 < input->frames.size() ? ",\n" : "\n";
  }
  text += "]}\n";
  write_output(a.output, text, "-o");
  const tracking::TrackerStats& st = tracker.stats();
  std::fprintf(
      a.output == "-" ? stderr : stdout,
      "wrote %zu frames (%zu ground-truth persons, %zu tracked persons from %llu "
      "detections; %llu tracks confirmed, %llu duplicates suppressed, %llu rescued) to %s\n",
      input->frames.size(), gt_total, out_total, static_cast<unsigned long long>(st.detections),
      static_cast<unsigned long long>(st.tracks_confirmed),
      static_cast<unsigned long long>(st.duplicates_suppressed),
      static_cast<unsigned long long>(st.duplicates_rescued), a.output.c_str());
}

}  // namespace

void add_track_commands(CLI::App& app) {
  static TrackArgs args;
  CLI::App* cmd = app.add_subcommand("track", describe("track"));
  cmd->add_option("FILE", args.input,
                  "raw predictions with ground truth (mvpctl predict --raw-output or "
                  "--no-tracking)")
      ->required();
  cmd->add_option("--config", args.rig, "rig YAML whose tracking: section to run")->required();
  cmd->add_option("-o,--output", args.output, "tracked frames file (- = stdout)")->required();
  cmd->add_option("--threshold", args.threshold,
                  "track only rows with score > T (default: the rows the file keeps)");
  cmd->add_option("--fps", args.fps,
                  "time frames without \"stamp_ns\" at frame / FPS seconds (default: refuse them)");
  cmd->callback([] { run_track(args); });
}

}  // namespace mvpd::cli
