// mvpctl train: fine-tune or train MvP on a rig's synthetic cameras or on a CMU Panoptic tree
// (mvpd::training), and `mvpctl train plot` to draw the per-epoch curves. This file is where
// capture (the synthetic scene with exact ground truth) meets training, which stays ignorant of
// capture.
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/config/rig.hpp"
#include "mvpd/inference/cameras.hpp"
#include "mvpd/inference/model/official_config.hpp"
#include "mvpd/training/panoptic_source.hpp"
#include "mvpd/training/trainer.hpp"
#include "samples.hpp"

namespace mvpd::cli {
namespace {

struct TrainArgs {
  std::string rig, model_config, init, resume, out;
  std::int64_t iterations = 1000;
  std::uint64_t seed = 1;
  bool freeze_backbone = false;
  double lr = 0, projection_weight = -1, drop_views = 0, dropout = -1;
  int epoch_size = 100, save_every = 0, print_every = 10, threads = 0, persons = 0;
  std::int64_t stride = 7, stop_after = -1;
  std::int64_t scene_seed = -1;
  int random_scenes = 0;
  std::vector<int> lr_milestones;
  std::string stage = "mvp";
  double heatmap_sigma = 2.0;
  std::string device = "cpu";
  std::string plot_metrics, plot_out;
  // CMU Panoptic data instead of the rig's synthetic scene.
  std::string panoptic;
  std::string recording;  // a recording with ground truth instead
  std::vector<std::string> sequences, panoptic_cameras;
  int frame_interval = training::PanopticSamples::kAuthorsTrainInterval;
  // Set where the flag was given (to reject synthetic-only flags with --panoptic and back).
  bool stride_given = false, panoptic_only_given = false;
};

bool same_camera(const calib::Camera& a, const calib::Camera& b) {
  auto near = [](double x, double y) {
    return std::abs(x - y) <= 1e-9 * std::max(1.0, std::abs(x));
  };
  if (a.width != b.width || a.height != b.height) return false;
  for (int i = 0; i < 3; ++i) {
    if (!near(a.t[i], b.t[i])) return false;
    for (int j = 0; j < 3; ++j)
      if (!near(a.K[i][j], b.K[i][j]) || !near(a.R[i][j], b.R[i][j])) return false;
  }
  for (int i = 0; i < 5; ++i)
    if (!near(a.dist[i], b.dist[i])) return false;
  return true;
}

// --panoptic: the cameras come from the first sequence's calibration, in view order.
std::unique_ptr<training::SampleSource> panoptic_source(const TrainArgs& a,
                                                        std::vector<inference::ViewCamera>& cams) {
  if (!a.rig.empty())
    fail(kExitBadInput,
         "--panoptic takes the cameras from the Panoptic calibration; leave out --config");
  if (a.persons > 0 || a.scene_seed >= 0 || a.random_scenes != 0 || a.stride_given)
    fail(kExitBadInput,
         "--persons, --scene-seed, --random-scenes and --frame-stride shape the synthetic scene; "
         "with --panoptic use --frame-interval");
  if (a.sequences.empty())
    fail(kExitBadInput, "--panoptic needs --sequences (comma-separated sequence names)");
  if (a.frame_interval < 1) fail(kExitBadInput, "--frame-interval must be >= 1");
  auto model = inference::load_official_config(a.model_config);
  if (!model.ok()) fail(model.error());
  std::vector<std::string> names = a.panoptic_cameras;
  if (names.empty()) {
    const auto calib = (std::filesystem::path(a.panoptic) / a.sequences.front() /
                        ("calibration_" + a.sequences.front() + ".json"))
                           .string();
    auto chosen = training::PanopticSamples::authors_cameras(calib, model->num_views);
    if (!chosen.ok()) fail(chosen.error());
    names = chosen.value();
  }
  if (static_cast<int>(names.size()) != model->num_views)
    fail(kExitBadInput, a.model_config + ": DATASET.CAMERA_NUM is " +
                            std::to_string(model->num_views) + " but --panoptic-cameras names " +
                            std::to_string(names.size()) + " cameras");
  auto source = training::PanopticSamples::create(a.panoptic, a.sequences, names, a.frame_interval,
                                                  training::PanopticSamples::kAuthorsNumJoints,
                                                  training::PanopticSamples::kAuthorsRootJoint);
  if (!source.ok()) fail(source.error());
  const auto& src = *source.value();
  // The trainer takes one camera set per run; the authors' loader gives every sequence its own.
  for (std::size_t s = 1; s < src.sequences().size(); ++s)
    for (std::size_t v = 0; v < names.size(); ++v)
      if (!same_camera(src.cameras(0)[v], src.cameras(s)[v]))
        fail(kExitBadInput, "sequences " + src.sequences()[0] + " and " + src.sequences()[s] +
                                " calibrate camera " + names[v] +
                                " differently; mvpctl train takes one camera set per run: train "
                                "sequences with different calibrations in separate runs (--init)");
  for (const auto& c : src.cameras(0)) cams.push_back(inference::to_view_camera(c));
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ",") + n;
  std::cerr << "panoptic: " << src.size() << " frames (one pose file in " << a.frame_interval
            << "), cameras " << list << "; skipped " << src.frames_without_people()
            << " without people, " << src.frames_missing_images() << " missing an image\n";
  return std::move(source).value();
}

// The rig's synthetic scene, rendered into every camera.
std::unique_ptr<training::SampleSource> synthetic_source(const TrainArgs& a,
                                                         std::vector<inference::ViewCamera>& cams) {
  if (a.panoptic_only_given)
    fail(kExitBadInput, "--sequences, --panoptic-cameras and --frame-interval need --panoptic");
  if (a.stride <= 0) fail(kExitBadInput, "--frame-stride must be positive");
  const config::RigConfig rig = load_rig_or_fail(a.rig, "--config");
  if (rig.cameras.empty()) fail(kExitBadInput, a.rig + ": the rig has no cameras");
  for (const auto& c : rig.cameras)
    if (c.source.type() != config::SourceType::kSynthetic)
      fail(kExitBadInput, a.rig + ": camera '" + c.name +
                              "' is not synthetic; mvpctl train renders the rig's synthetic "
                              "scene (source: synthetic on every camera)");
  const auto& s0 = rig.cameras.front().source;
  const int persons = a.persons > 0 ? a.persons : s0.synthetic()->persons;
  const std::uint64_t scene_seed =
      a.scene_seed >= 0 ? static_cast<std::uint64_t>(a.scene_seed) : s0.synthetic()->seed;
  if (a.random_scenes < 0 || a.random_scenes > 64)
    fail(kExitBadInput, "--random-scenes: the most people per scene must be 1..64");
  auto source = SyntheticSamples::create(rig, persons, scene_seed, a.stride, a.random_scenes);
  if (!source.ok()) fail(source.error());
  for (const auto& c : rig.cameras) cams.push_back(inference::to_view_camera(c.calibration));
  return std::move(source).value();
}

// --recording: a recording with ground truth (synthetic rigs record theirs); the cameras come
// from the recording's rig.yaml, or from --config when given.
std::unique_ptr<training::SampleSource> recording_source(const TrainArgs& a,
                                                         std::vector<inference::ViewCamera>& cams) {
  if (!a.panoptic.empty()) fail(kExitBadInput, "give either --recording or --panoptic, not both");
  if (a.panoptic_only_given)
    fail(kExitBadInput, "--sequences, --panoptic-cameras and --frame-interval need --panoptic");
  if (a.persons > 0 || a.scene_seed >= 0 || a.random_scenes > 0 || a.stride_given)
    fail(kExitBadInput,
         "--persons, --scene-seed, --random-scenes and --frame-stride choose a synthetic scene; "
         "a --recording has its own frames");
  const std::string rig_path =
      a.rig.empty() ? (std::filesystem::path(a.recording) / "rig.yaml").string() : a.rig;
  const config::RigConfig rig =
      load_rig_or_fail(rig_path, a.rig.empty() ? "--recording" : "--config");
  if (rig.cameras.empty()) fail(kExitBadInput, rig_path + ": the rig has no cameras");
  auto source = RecordingSamples::create(a.recording, rig);
  if (!source.ok()) fail(source.error());
  for (const auto& c : rig.cameras) cams.push_back(inference::to_view_camera(c.calibration));
  std::cerr << "recording: " << source.value()->sets() << " frame sets with ground truth\n";
  return std::move(source).value();
}

void run_train(const TrainArgs& a) {
  if ((a.rig.empty() && a.panoptic.empty() && a.recording.empty()) || a.model_config.empty() ||
      a.out.empty())
    fail(kExitBadInput,
         "train needs --config (or --panoptic / --recording), --model-config and --out");
  if (!a.init.empty() && !a.resume.empty())
    fail(kExitBadInput,
         "--init and --resume exclude each other (a resume continues its own weights)");
  std::vector<inference::ViewCamera> cams;
  std::unique_ptr<training::SampleSource> source = !a.recording.empty() ? recording_source(a, cams)
                                                   : a.panoptic.empty() ? synthetic_source(a, cams)
                                                                        : panoptic_source(a, cams);

  training::TrainOptions o;
  o.model_config = a.model_config;
  o.init_checkpoint = a.init;
  o.resume_dir = a.resume;
  o.out_dir = a.out;
  o.iterations = a.iterations;
  o.seed = a.seed;
  o.freeze_backbone = a.freeze_backbone;
  if (!(a.drop_views >= 0 && a.drop_views < 1))
    fail(kExitBadInput, "--drop-views must be a probability at least 0 and below 1");
  o.drop_views = a.drop_views;
  if (a.dropout != -1 && !(a.dropout >= 0 && a.dropout < 1))
    fail(kExitBadInput, "--dropout must be a probability at least 0 and below 1");
  o.dropout = a.dropout;
  o.stage = a.stage == "backbone" ? training::TrainStage::kBackbone : training::TrainStage::kMvP;
  // Checked for every data source, not only the synthetic one.
  if (!(a.heatmap_sigma > 0 && a.heatmap_sigma < 100))
    fail(kExitBadInput, "--heatmap-sigma must be a positive number of heatmap pixels");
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
  auto r = training::train(o, cams, *source);
  if (!r.ok()) fail(r.error());
  std::cerr << "trained iterations " << r->start_iteration << ".." << r->end_iteration << ": loss "
            << r->first_loss << " -> " << r->last_loss << ", " << r->iterations_per_s
            << " it/s; wrote " << r->checkpoint << "\n";
}

}  // namespace

void add_train_commands(CLI::App& app) {
  static TrainArgs a;
  CLI::App* train = app.add_subcommand("train", describe("train"));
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
  train
      ->add_option("--drop-views", a.drop_views,
                   "probability that a view is absent from a sample (lost cameras; 0: none)")
      ->capture_default_str();
  train->add_option("--dropout", a.dropout,
                    "the decoder's dropout in training (default DECODER.dropout of the model "
                    "config; 0: none)");
  train->add_option("--lr", a.lr, "learning rate (default TRAIN.LR of the model config)");
  train
      ->add_option("--lr-milestones", a.lr_milestones,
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
  CLI::Option* stride =
      train->add_option("--frame-stride", a.stride, "scene frames between samples")
          ->capture_default_str();
  train->add_option("--random-scenes", a.random_scenes,
                    "draw a new scene per sample with 1..P people (P given; 0: the rig's scene)");
  train
      ->add_option("--stage", a.stage,
                   "mvp: the MvP losses; backbone: 2-D heatmap pretraining of the backbone")
      ->check(CLI::IsMember({"mvp", "backbone"}))
      ->capture_default_str();
  train
      ->add_option("--heatmap-sigma", a.heatmap_sigma,
                   "backbone stage: Gaussian sigma of the target heatmaps (heatmap pixels)")
      ->capture_default_str();
  train->add_option("--stop-after", a.stop_after,
                    "stop (and save) after this many iterations of this invocation");
  train->add_option("--recording", a.recording,
                    "train on a recording with ground truth (mvpctl record of a synthetic rig; "
                    "cameras from its rig.yaml or --config)");
  train->add_option("--panoptic", a.panoptic,
                    "train on a CMU Panoptic tree (ROOT/<seq>/hdImgs, hdPose3d_stage1_coco19, "
                    "calibration_<seq>.json) instead of the rig's synthetic scene");
  CLI::Option* seqs = train
                          ->add_option("--sequences", a.sequences,
                                       "Panoptic sequences, comma-separated (with --panoptic)")
                          ->delimiter(',');
  CLI::Option* pcams =
      train
          ->add_option("--panoptic-cameras", a.panoptic_cameras,
                       "Panoptic cameras in view order, e.g. 00_03,00_06 (default: the "
                       "authors' first DATASET.CAMERA_NUM of 00_12,00_06,00_23,00_13,00_03, "
                       "in calibration-file order)")
          ->delimiter(',');
  CLI::Option* interval =
      train
          ->add_option("--frame-interval", a.frame_interval,
                       "use every N-th Panoptic pose file (authors: 3 to train, 12 to validate)")
          ->capture_default_str();
  CLI::App* plot = train->add_subcommand("plot", "Draw a run's metrics.jsonl as a PNG");
  plot->add_option("metrics", a.plot_metrics, "metrics.jsonl (or the run directory)")->required();
  plot->add_option("-o,--output", a.plot_out, "PNG to write (default: next to the metrics)");
  plot->callback([] {
    std::string m = a.plot_metrics;
    if (std::filesystem::is_directory(m)) m = (std::filesystem::path(m) / "metrics.jsonl").string();
    std::string png =
        a.plot_out.empty()
            ? (std::filesystem::path(m).parent_path() / "training_curves.png").string()
            : a.plot_out;
    if (auto s = training::plot_metrics(m, png); !s.ok()) fail(s.error());
    std::cerr << "wrote " << png << "\n";
  });
  train->callback([train, plot, stride, seqs, pcams, interval] {
    if (plot->parsed()) return;
    a.stride_given = stride->count() > 0;
    a.panoptic_only_given = seqs->count() + pcams->count() + interval->count() > 0;
    run_train(a);
  });
}

}  // namespace mvpd::cli
