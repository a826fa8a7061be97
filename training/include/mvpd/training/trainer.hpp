// `mvpctl train`: trains or fine-tunes MvP on samples from a SampleSource with the authors'
// criterion (criterion.hpp), Adam with the official schedule and gradient clipping. LibTorch stays
// behind this header, so mvpctl's command file compiles without it.
//
// Run directory (--out):
//   model.pth       the official state dict (torch.save zip, official names): mvpctl infer and
//                   the authors' torch.load read it
//   optimizer.pth   Adam state (exp_avg/<name>, exp_avg_sq/<name>, step), same format
//   state.json      iteration, seed, options and the running epoch sums (what resume needs)
//   iterations.csv  one row per iteration: loss terms, gradient norm, learning rate
//   metrics.jsonl   one JSON object per epoch (averages), what `mvpctl train plot` draws
//
// Threading: train() runs on the calling thread (LibTorch intra-op threads inside) and blocks
// until done. Errors are returned: kInvalidInput for bad configs, checkpoints or samples, kIo for
// unwritable outputs, kInternal for LibTorch failures.
#pragma once

#include <opencv2/core/mat.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/inference/model/view_geometry.hpp"

namespace mvpd::training {

// One training sample: the V views (8-bit BGR, each its camera's raw size, as capture delivers
// them) and the ground-truth persons (each the model's J joints, world mm).
struct TrainSample {
  std::vector<cv::Mat> images;
  std::vector<std::vector<std::array<float, 3>>> persons_mm;
  // Per person, per joint: 1 where the ground truth holds the joint, 0 where it does not (the
  // authors' joints_3d_vis, e.g. Panoptic confidence <= 0.1). Empty = every joint visible.
  std::vector<std::vector<float>> vis;
};

// Where samples come from (synthetic rig, recordings with ground truth, Panoptic). sample(i)
// must be a pure function of i for a run to be reproducible and resumable.
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  virtual Result<TrainSample> sample(std::int64_t index) = 0;
};

// What a run trains.
//  kMvP:      the authors' MvP stage: Hungarian-matched focal + L1 losses on every decoder layer,
//             BatchNorm in eval mode (their train_3d keeps backbone.eval()).
//  kBackbone: 2-D pretraining of the PoseResNet backbone, which the authors load ready-made
//             (NETWORK.PRETRAINED_BACKBONE, a VoxelPose/SimpleBaselines heatmap model): its
//             final_layer regresses one Gaussian heatmap per joint (all persons of a view in one
//             map, max-combined), JointsMSELoss (0.5 * MSE), BatchNorm in training mode. Only
//             backbone.* parameters train; the transformer's weights are saved unchanged.
enum class TrainStage { kMvP, kBackbone };

struct TrainOptions {
  TrainStage stage = TrainStage::kMvP;
  double heatmap_sigma = 2.0;      // kBackbone: Gaussian sigma in heatmap pixels
  std::string model_config;        // official MvP YAML (network + DECODER/TRAIN training keys)
  std::string init_checkpoint;     // start from these weights ("" = initialise from seed)
  std::string resume_dir;          // continue the run saved there ("" = new run)
  std::string out_dir;             // run directory (created)
  std::int64_t iterations = 1000;  // total iterations of the run (a resume continues to here)
  std::uint64_t seed = 1;          // weight initialisation (and the data order, via the source)
  bool freeze_backbone = false;    // backbone parameters get no gradient
  // kMvP: each view of each sample is absent (masked out of the network, as a lost camera in
  // the daemon) with this probability, at least one kept; drawn from the seed and the iteration.
  double drop_views = 0;
  // kMvP: the decoder's dropout probability in training; < 0 takes DECODER.dropout of the model
  // config (the authors' 0.1 unless it says otherwise).
  double dropout = -1;
  double lr = 0;                   // > 0 overrides TRAIN.LR
  std::vector<int> lr_milestones;  // non-empty: MultiStepLR epochs, overriding lr_decay_epoch
  double projection_weight = -1;   // >= 0 overrides the 2-D projection loss weight (official: 0)
  int epoch_size = 100;            // iterations per epoch (LR schedule, metrics log)
  int save_every = 0;              // checkpoint every N iterations (0 = every epoch)
  int print_every = 10;            // progress line every N iterations
  std::string device = "cpu";      // cpu | cuda | cuda:N
  int threads = 0;                 // CPU intra-op threads (0 = leave LibTorch's setting)
  std::int64_t stop_after = -1;    // >= 0: stop (saving) after this many iterations of this call
  // Receives each progress line (called on the training thread); unset: spdlog info.
  std::function<void(const std::string&)> on_progress;
};

struct TrainSummary {
  std::int64_t start_iteration = 0, end_iteration = 0;
  double first_loss = 0, last_loss = 0;  // total loss of the first/last iteration of this call
  double iterations_per_s = 0;
  std::string checkpoint;  // model.pth path
};

// `cameras` are the model's views in order (their count must equal DATASET.CAMERA_NUM).
Result<TrainSummary> train(const TrainOptions& options,
                           const std::vector<inference::ViewCamera>& cameras, SampleSource& source);

// Draws the curves of a metrics.jsonl (total loss, loss terms, MPJPE of the matched final-layer
// predictions) into a PNG. Errors: kNotFound / kInvalidInput naming the file, kIo on writing.
Status plot_metrics(const std::string& metrics_jsonl, const std::string& png_path);

}  // namespace mvpd::training
