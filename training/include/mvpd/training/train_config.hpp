// The training-relevant keys of an official MvP experiment YAML (DECODER loss weights and
// matcher, TRAIN learning rate and clipping, the LR schedule), defaults from the authors'
// lib/core/config.py. LibTorch-free; pure; thread-safe.
#pragma once

#include <string>
#include <vector>

#include "mvpd/base/result.hpp"

namespace mvpd::training {

struct TrainConfig {
  // DECODER
  double loss_weight_loss_ce = 2.0;
  double loss_pose_perjoint = 5.0;
  bool use_loss_pose_perprojection = true;
  bool aux_loss = true;
  std::string match_coord = "abs";  // abs | norm
  double lr_linear_proj_mult = 0.1;  // reference_points / sampling_offsets parameters
  std::vector<int> lr_decay_epoch{40};  // MultiStepLR milestones (gamma 0.1) ...
  int cosine_t_max = 0;                 // ... or, when > 0, CosineAnnealingLR(T_max, 1e-5)
  std::string optimizer = "adam";       // adam | adamw (weight decay 1e-4)
  // TRAIN
  double lr = 0.001;           // TRAIN.LR
  double clip_max_norm = 0.1;  // TRAIN.clip_max_norm (<= 0: no clipping)

  // Learning rate of a parameter group at `epoch` (0-based, epochs completed).
  double lr_at(int epoch, double base) const;
};

// Reads the keys above from the official config YAML at `path` (other keys are ignored here;
// the network keys are read by inference::load_official_config). Errors name the file and key.
Result<TrainConfig> load_train_config(const std::string& path);

}  // namespace mvpd::training
