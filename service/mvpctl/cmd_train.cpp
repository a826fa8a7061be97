// mvpctl train: fine-tune or train MvP on a rig's synthetic cameras (mvpd::training), and
// `mvpctl train plot` to draw the per-epoch curves. This file is where capture (the synthetic
// scene with exact ground truth) meets training, which stays ignorant of capture.
#include <opencv2/core.hpp>

#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "mvpd/base/diagnostics.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/config/rig.hpp"
#include "mvpd/inference/cameras.hpp"
#include "mvpd/training/trainer.hpp"
#include "samples.hpp"

namespace mvpd::cli {
namespace {

int exit_code(const Error& e) {
  return e.code == ErrorCode::kIo || e.code == ErrorCode::kInternal ? kExitFailure : kExitBadInput;
}

struct TrainArgs {
  std::string rig, model_config, init, resume, out;
  std::int64_t iterations = 1000;
  std::uint64_t seed = 1;
  bool freeze_backbone = false;
  double lr = 0, projection_weight = -1;
  int epoch_size = 100, save_every = 0, print_every = 10, threads = 0, persons = 0;
  std::int64_t stride = 7, stop_after = -1;
  std::int64_t scene_seed = -1;
  int random_scenes = 0;
  std::vector<int> lr_milestones;
  std::string stage = "mvp";
  double heatmap_sigma = 2.0;
  std::string device = "cpu";
  std::string plot_metrics, plot_out;
};

void run_train(const TrainArgs& a) {
  if (a.rig.empty() || a.model_config.empty() || a.out.empty())
    fail(kExitBadInput, "train needs --config, --model-config and --out");
  if (!a.init.empty() && !a.resume.empty())
    fail(kExitBadInput, "--init and --resume exclude each other (a resume continues its own weights)");
  if (a.stride <= 0) fail(kExitBadInput, "--frame-stride must be positive");
  Diagnostics diag;
  auto rig = config::load_rig_config(a.rig, diag);
  if (!rig.ok()) fail(kExitBadInput, rig.error().message);
  if (rig->cameras.empty()) fail(kExitBadInput, a.rig + ": the rig has no cameras");
  for (const auto& c : rig->cameras)
    if (c.source.type != config::SourceType::kSynthetic)
      fail(kExitBadInput, a.rig + ": camera '" + c.name +
                              "' is not synthetic; mvpctl train renders the rig's synthetic "
                              "scene (source: synthetic on every camera)");
  const auto& s0 = rig->cameras.front().source;
  const int persons = a.persons > 0 ? a.persons : s0.persons;
  const std::uint64_t scene_seed = a.scene_seed >= 0 ? static_cast<std::uint64_t>(a.scene_seed) : s0.seed;
  if (a.random_scenes < 0 || a.random_scenes > 64)
    fail(kExitBadInput, "--random-scenes: the most people per scene must be 1..64");
  if (!(a.heatmap_sigma > 0 && a.heatmap_sigma < 100))
    fail(kExitBadInput, "--heatmap-sigma must be a positive number of heatmap pixels");
  auto source =
      SyntheticSamples::create(rig.value(), persons, scene_seed, a.stride, a.random_scenes);
  if (!source.ok()) fail(exit_code(source.error()), source.error().message);
  std::vector<inference::ViewCamera> cams;
  for (const auto& c : rig->cameras) cams.push_back(inference::to_view_camera(c.calibration));

  training::TrainOptions o;
  o.model_config = a.model_config;
  o.init_checkpoint = a.init;
  o.resume_dir = a.resume;
  o.out_dir = a.out;
  o.iterations = a.iterations;
  o.seed = a.seed;
  o.freeze_backbone = a.freeze_backbone;
  o.stage = a.stage == "backbone" ? training::TrainStage::kBackbone : training::TrainStage::kMvP;
  o.heatmap_sigma = a.heatmap_sigma;
  if (o.stage == training::TrainStage::kBackbone && a.freeze_backbone)
    fail(kExitBadInput, "--stage backbone trains the backbone; it cannot be frozen");
  o.lr = a.lr;
  for (int m : a.lr_milestones)
    if (m <= 0) fail(kExitBadInput, "--lr-milestones: epochs must be positive");
  o.lr_milestones = a.lr_milestones;
  o.projection_weight = a.projection_weight;
  o.epoch_size = a.epoch_size;
  o.save_every = a.save_every;
  o.print_every = a.print_every;
  o.device = a.device;
  o.threads = a.threads > 0 ? a.threads
                            : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  o.stop_after = a.stop_after;
  o.on_progress = [](const std::string& line) { std::cerr << line << "\n"; };
  auto r = training::train(o, cams, *source.value());
  if (!r.ok()) fail(exit_code(r.error()), r.error().message);
  std::cerr << "trained iterations " << r->start_iteration << ".." << r->end_iteration
            << ": loss " << r->first_loss << " -> " << r->last_loss << ", "
            << r->iterations_per_s << " it/s; wrote " << r->checkpoint << "\n";
}

}  // namespace

void add_train_commands(CLI::App& app) {
  static TrainArgs a;
  CLI::App* train = app.add_subcommand(
      "train", "Train or fine-tune MvP on the rig's synthetic cameras (official loss and schedule)");
  train->add_option("--config", a.rig, "rig YAML (synthetic cameras, calibrated)");
  train->add_option("--model-config", a.model_config,
                    "official MvP config YAML (network, DECODER loss weights, TRAIN.LR)");
  train->add_option("--init", a.init, "start from this checkpoint (default: seeded init)");
  train->add_option("--resume", a.resume, "continue the run saved in this directory");
  train->add_option("--out", a.out, "run directory: model.pth, optimizer.pth, logs");
  train->add_option("--iterations", a.iterations, "total iterations of the run")
      ->capture_default_str();
  train->add_option("--seed", a.seed, "weight initialisation seed")->capture_default_str();
  train->add_flag("--freeze-backbone", a.freeze_backbone, "train the transformer only");
  train->add_option("--lr", a.lr, "learning rate (default TRAIN.LR of the model config)");
  train->add_option("--lr-milestones", a.lr_milestones,
                    "epochs where the LR drops 10x (overrides DECODER.lr_decay_epoch)")
      ->delimiter(',');
  train->add_option("--projection-weight", a.projection_weight,
                    "weight of the 2-D projection L1 (authors' total: 0)");
  train->add_option("--epoch-size", a.epoch_size, "iterations per epoch (LR steps, metrics)")
      ->capture_default_str();
  train->add_option("--save-every", a.save_every, "checkpoint period in iterations (0: per epoch)");
  train->add_option("--print-every", a.print_every, "progress line period")->capture_default_str();
  train->add_option("--device", a.device, "cpu | cuda | cuda:N")->capture_default_str();
  train->add_option("--threads", a.threads, "CPU threads (0: all cores)");
  train->add_option("--persons", a.persons, "people in the scene (default: the rig's)");
  train->add_option("--scene-seed", a.scene_seed, "synthetic scene seed (default: the rig's)");
  train->add_option("--frame-stride", a.stride, "scene frames between samples")
      ->capture_default_str();
  train->add_option("--random-scenes", a.random_scenes,
                    "draw a new scene per sample with 1..P people (P given; 0: the rig's scene)");
  train->add_option("--stage", a.stage,
                    "mvp: the MvP losses; backbone: 2-D heatmap pretraining of the backbone")
      ->check(CLI::IsMember({"mvp", "backbone"}))
      ->capture_default_str();
  train->add_option("--heatmap-sigma", a.heatmap_sigma,
                    "backbone stage: Gaussian sigma of the target heatmaps (heatmap pixels)")
      ->capture_default_str();
  train->add_option("--stop-after", a.stop_after,
                    "stop (and save) after this many iterations of this invocation");
  CLI::App* plot = train->add_subcommand("plot", "Draw a run's metrics.jsonl as a PNG");
  plot->add_option("metrics", a.plot_metrics, "metrics.jsonl (or the run directory)")->required();
  plot->add_option("-o,--output", a.plot_out, "PNG to write (default: next to the metrics)");
  plot->callback([] {
    std::string m = a.plot_metrics;
    if (std::filesystem::is_directory(m)) m = (std::filesystem::path(m) / "metrics.jsonl").string();
    std::string png = a.plot_out.empty()
                          ? (std::filesystem::path(m).parent_path() / "training_curves.png").string()
                          : a.plot_out;
    if (auto s = training::plot_metrics(m, png); !s.ok()) fail(exit_code(s.error()), s.error().message);
    std::cerr << "wrote " << png << "\n";
  });
  train->callback([train, plot] {
    if (plot->parsed()) return;
    run_train(a);
  });
}

}  // namespace mvpd::cli
