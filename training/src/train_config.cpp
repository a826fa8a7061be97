#include "mvpd/training/train_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include "input_limits.hpp"
#include "mvpd/base/input_file.hpp"

namespace mvpd::training {

double TrainConfig::lr_at(int epoch, double base) const {
  if (cosine_t_max > 0) {
    const double eta_min = 1e-5;
    return eta_min + (base - eta_min) * (1 + std::cos(M_PI * epoch / cosine_t_max)) / 2;
  }
  double lr = base;
  for (int m : lr_decay_epoch)
    if (epoch >= m) lr *= 0.1;
  return lr;
}

Result<TrainConfig> load_train_config(const std::string& path) {
  TrainConfig c;
  YAML::Node root;
  MVPD_ASSIGN_OR_RETURN(const std::string text, read_input_file(path, kTrainingConfigInput));
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return make_error(ErrorCode::kInvalidInput, path + ": " + e.what());
  }
  std::string key;
  try {
    if (auto d = root["DECODER"]) {
      key = "DECODER.loss_weight_loss_ce";
      if (d["loss_weight_loss_ce"]) c.loss_weight_loss_ce = d["loss_weight_loss_ce"].as<double>();
      key = "DECODER.loss_pose_perjoint";
      if (d["loss_pose_perjoint"]) c.loss_pose_perjoint = d["loss_pose_perjoint"].as<double>();
      key = "DECODER.use_loss_pose_perprojection";
      if (d["use_loss_pose_perprojection"])
        c.use_loss_pose_perprojection = d["use_loss_pose_perprojection"].as<bool>();
      key = "DECODER.aux_loss";
      if (d["aux_loss"]) c.aux_loss = d["aux_loss"].as<bool>();
      key = "DECODER.match_coord";
      if (d["match_coord"]) c.match_coord = d["match_coord"].as<std::string>();
      if (c.match_coord != "abs" && c.match_coord != "norm")
        return make_error(ErrorCode::kInvalidInput,
                          path + ": DECODER.match_coord must be 'abs' or 'norm'");
      key = "DECODER.lr_linear_proj_mult";
      if (d["lr_linear_proj_mult"]) c.lr_linear_proj_mult = d["lr_linear_proj_mult"].as<double>();
      key = "DECODER.lr_decay_epoch";
      if (auto n = d["lr_decay_epoch"]) {
        if (n.IsSequence()) {
          c.lr_decay_epoch = n.as<std::vector<int>>();
        } else {
          c.cosine_t_max = n.as<int>();
          c.lr_decay_epoch.clear();
          if (c.cosine_t_max <= 0)
            return make_error(ErrorCode::kInvalidInput,
                              path + ": DECODER.lr_decay_epoch must be a list or a positive int");
        }
      }
      key = "DECODER.optimizer";
      if (d["optimizer"]) c.optimizer = d["optimizer"].as<std::string>();
      if (c.optimizer != "adam" && c.optimizer != "adamw")
        return make_error(ErrorCode::kInvalidInput,
                          path + ": DECODER.optimizer must be 'adam' or 'adamw'");
      key = "DECODER.loss_joint_type";
      if (d["loss_joint_type"] && d["loss_joint_type"].as<std::string>() != "l1")
        return make_error(ErrorCode::kInvalidInput,
                          path + ": DECODER.loss_joint_type other than 'l1' is not supported");
      key = "DECODER.loss_pose_normalize";
      if (d["loss_pose_normalize"] && d["loss_pose_normalize"].as<bool>())
        return make_error(ErrorCode::kInvalidInput,
                          path + ": DECODER.loss_pose_normalize true is not supported");
      key = "DECODER.use_loss_pose_perbone";
      if (d["use_loss_pose_perbone"] && d["use_loss_pose_perbone"].as<bool>())
        return make_error(ErrorCode::kInvalidInput,
                          path + ": DECODER.use_loss_pose_perbone true is not supported");
    }
    if (auto t = root["TRAIN"]) {
      key = "TRAIN.LR";
      if (t["LR"]) c.lr = t["LR"].as<double>();
      key = "TRAIN.clip_max_norm";
      if (t["clip_max_norm"]) c.clip_max_norm = t["clip_max_norm"].as<double>();
    }
  } catch (const YAML::Exception& e) {
    return make_error(ErrorCode::kInvalidInput, path + ": " + key + " has the wrong type");
  }
  if (!(c.lr > 0))
    return make_error(ErrorCode::kInvalidInput, path + ": TRAIN.LR must be positive");
  return c;
}

}  // namespace mvpd::training
