// The inference-relevant part of an official MvP model configuration (the YAML format of
// configs/panoptic/best_model_config.yaml in the authors' repository, read by
// mvpd::inference::load_official_config in the non-core part). Field defaults are those of the
// authors' lib/core/config.py, so a YAML that omits a key means what it means to the authors' code.
//
// Header is LibTorch-free; pure data plus a validation function. Thread-safe (no shared state).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"

namespace mvpd::inference {

struct ModelConfig {
  // DATASET
  int num_views = 5;       // DATASET.CAMERA_NUM
  bool color_rgb = false;  // DATASET.COLOR_RGB (network input channel order RGB when true)
  // NETWORK
  int image_width = 320;         // NETWORK.IMAGE_SIZE[0]
  int image_height = 320;        // NETWORK.IMAGE_SIZE[1]
  int backbone_num_joints = 20;  // NETWORK.NUM_JOINTS (only shapes backbone.final_layer)
  // POSE_RESNET
  int resnet_layers = 50;  // 18, 34, 50, 101, 152
  bool deconv_with_bias = false;
  std::vector<int> deconv_filters{256, 256, 256};
  std::vector<int> deconv_kernels{4, 4, 4};
  int final_conv_kernel = 1;
  // MULTI_PERSON
  std::array<double, 3> space_size{4000.0, 5200.0, 2400.0};
  std::array<double, 3> space_center{300.0, 300.0, 300.0};
  // DECODER
  int d_model = 256;
  int nhead = 8;
  int dim_feedforward = 1024;
  double dropout = 0.1;             // training only (mvpctl train); inference has none
  std::string activation = "relu";  // relu, gelu
  int num_feature_levels = 1;       // shapes the projective-attention linears; must be 1
  int dec_n_points = 4;
  int num_decoder_layers = 6;
  int num_instance = 10;
  int num_keypoints = 15;
  bool with_pose_refine = true;
  std::string pred_class_fuse = "mean";           // mean, feat_mean_pool, feat_max_pool
  std::string fuse_view_feats = "cat_proj";       // mean, cat_proj, sum_proj, attn_fuse_*
  std::string query_embed_type = "person_joint";  // person_joint, image_person_joint, per_joint
  std::string projattn_posembed_mode = "no_use";  // use_rayconv, use_2d_coordconv,
                                                  // ablation_not_use_rayconv
  int pose_embed_layer = 3;
  std::vector<int> use_feat_level{0, 1, 2};
  bool query_adaptation = true;
  std::vector<double> inference_conf_thr{0.1};
  std::optional<std::vector<int>> convert_joint_format_indices;

  // Joints per output pose: num_keypoints, or the length of convert_joint_format_indices.
  int output_joints() const {
    return convert_joint_format_indices ? static_cast<int>(convert_joint_format_indices->size())
                                        : num_keypoints;
  }
  int num_queries() const { return num_instance * num_keypoints; }
  int num_levels() const { return static_cast<int>(use_feat_level.size()); }
  double default_threshold() const {
    return inference_conf_thr.empty() ? 0.0 : inference_conf_thr.front();
  }

  // Rejects combinations the authors' forward pass cannot run (one sentence naming the key).
  Status validate() const;
};

// One entry of the official state dict: name, shape, and whether the forward pass reads it.
struct ParameterSpec {
  std::string name;
  std::vector<long> shape;  // empty = scalar
  bool integer = false;     // num_batches_tracked (int64)
  bool used = true;         // false for view_embed, level_embed, final_layer, last deconv BN, ...
};

// Every entry `torch.save(model.state_dict())` writes for the official MultiviewPosetransformer
// built from `config`, in state-dict order (aliases such as decoder.pose_embed.* included).
std::vector<ParameterSpec> official_state_dict_layout(const ModelConfig& config);

}  // namespace mvpd::inference
