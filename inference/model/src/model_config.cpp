#include "mvpd/inference/model/model_config.hpp"

#include <algorithm>

namespace mvpd::inference {
namespace {

Error invalid(const std::string& message) {
  return make_error(ErrorCode::kInvalidInput, "model config: " + message);
}

bool one_of(const std::string& value, std::initializer_list<const char*> options) {
  return std::any_of(options.begin(), options.end(), [&](const char* o) { return value == o; });
}

struct Layout {
  std::vector<ParameterSpec> entries;
  void add(const std::string& name, std::vector<long> shape, bool used = true) {
    entries.push_back({name, std::move(shape), false, used});
  }
  void linear(const std::string& name, long in, long out, bool used = true, bool bias = true) {
    add(name + ".weight", {out, in}, used);
    if (bias) add(name + ".bias", {out}, used);
  }
  void batch_norm(const std::string& name, long channels, bool used = true) {
    add(name + ".weight", {channels}, used);
    add(name + ".bias", {channels}, used);
    add(name + ".running_mean", {channels}, used);
    add(name + ".running_var", {channels}, used);
    entries.push_back({name + ".num_batches_tracked", {}, true, false});
  }
  void layer_norm(const std::string& name, long channels) {
    add(name + ".weight", {channels});
    add(name + ".bias", {channels});
  }
  void mlp(const std::string& name, long in, long hidden, long out, int layers) {
    for (int i = 0; i < layers; ++i) {
      long a = i == 0 ? in : hidden;
      long b = i == layers - 1 ? out : hidden;
      linear(name + ".layers." + std::to_string(i), a, b);
    }
  }
};

}  // namespace

Status ModelConfig::validate() const {
  if (num_views < 1) return invalid("DATASET.CAMERA_NUM must be at least 1");
  if (!(dropout >= 0 && dropout < 1))
    return invalid("DECODER.dropout must be at least 0 and below 1");
  if (image_width < 32 || image_height < 32)
    return invalid("NETWORK.IMAGE_SIZE must be at least 32x32");
  if (!one_of(std::to_string(resnet_layers), {"18", "34", "50", "101", "152"}))
    return invalid("POSE_RESNET.NUM_LAYERS must be 18, 34, 50, 101 or 152, not " +
                   std::to_string(resnet_layers));
  if (deconv_filters.size() != deconv_kernels.size() || deconv_filters.empty())
    return invalid("POSE_RESNET.NUM_DECONV_FILTERS and NUM_DECONV_KERNELS must have the same "
                   "non-zero length");
  for (int k : deconv_kernels)
    if (k != 2 && k != 3 && k != 4)
      return invalid("POSE_RESNET.NUM_DECONV_KERNELS entries must be 2, 3 or 4");
  for (int f : deconv_filters)
    if (f != d_model)
      return invalid("POSE_RESNET.NUM_DECONV_FILTERS must all equal DECODER.d_model (" +
                     std::to_string(d_model) + ") for MvP's decoder");
  if (d_model < 1 || nhead < 1 || d_model % nhead != 0)
    return invalid("DECODER.d_model must be a positive multiple of DECODER.nhead");
  if (!one_of(activation, {"relu", "gelu"}))
    return invalid("DECODER.activation must be relu or gelu, not '" + activation + "'");
  if (num_feature_levels != 1)
    return invalid("DECODER.num_feature_levels must be 1: the authors' projective attention "
                   "reshapes its linears assuming it (got " +
                   std::to_string(num_feature_levels) + ")");
  if (dec_n_points < 1) return invalid("DECODER.dec_n_points must be at least 1");
  if (num_decoder_layers < 1) return invalid("DECODER.num_decoder_layers must be at least 1");
  if (num_instance < 1 || num_keypoints < 1)
    return invalid("DECODER.num_instance and DECODER.num_keypoints must be at least 1");
  if (pose_embed_layer < 1) return invalid("DECODER.pose_embed_layer must be at least 1");
  if (!one_of(pred_class_fuse, {"mean", "feat_mean_pool", "feat_max_pool"}))
    return invalid("DECODER.pred_class_fuse '" + pred_class_fuse + "' is not supported");
  if (!one_of(fuse_view_feats, {"mean", "cat_proj", "sum_proj", "attn_fuse_dot_prod",
                                "attn_fuse_subtract", "attn_fuse_dot_prod_proj",
                                "attn_fuse_subtract_proj"}))
    return invalid("DECODER.fuse_view_feats '" + fuse_view_feats +
                   "' is not supported (the authors' code cannot run it either)");
  if (!one_of(query_embed_type, {"person_joint", "image_person_joint", "per_joint"}))
    return invalid("DECODER.query_embed_type '" + query_embed_type + "' is not supported");
  if (!one_of(projattn_posembed_mode,
              {"use_rayconv", "use_2d_coordconv", "ablation_not_use_rayconv"}))
    return invalid("DECODER.projattn_posembed_mode must be use_rayconv, use_2d_coordconv or "
                   "ablation_not_use_rayconv, not '" + projattn_posembed_mode + "'");
  if (use_feat_level.empty()) return invalid("DECODER.use_feat_level must not be empty");
  for (int l : use_feat_level)
    if (l < 0 || l >= static_cast<int>(deconv_filters.size()))
      return invalid("DECODER.use_feat_level entries must index the deconv layers");
  if (query_adaptation && use_feat_level.size() != 3)
    return invalid("DECODER.query_adaptation pools exactly three feature levels; "
                   "DECODER.use_feat_level must have three entries");
  if (convert_joint_format_indices) {
    if (convert_joint_format_indices->empty())
      return invalid("DECODER.convert_joint_format_indices must not be empty");
    for (int j : *convert_joint_format_indices)
      if (j < 0 || j >= num_keypoints)
        return invalid("DECODER.convert_joint_format_indices entry " + std::to_string(j) +
                       " is outside 0.." + std::to_string(num_keypoints - 1));
  }
  for (int i = 0; i < 3; ++i)
    if (!(space_size[i] > 0)) return invalid("MULTI_PERSON.SPACE_SIZE entries must be positive");
  return {};
}

std::vector<ParameterSpec> official_state_dict_layout(const ModelConfig& c) {
  Layout out;
  const long d = c.d_model;
  out.add("view_embed", {c.num_views, d}, false);
  out.add("level_embed", {3, d}, false);

  // PoseResNet (lib/models/pose_resnet.py).
  const bool bottleneck = c.resnet_layers >= 50;
  const int expansion = bottleneck ? 4 : 1;
  std::array<int, 4> blocks{};
  switch (c.resnet_layers) {
    case 18: blocks = {2, 2, 2, 2}; break;
    case 34: blocks = {3, 4, 6, 3}; break;
    case 50: blocks = {3, 4, 6, 3}; break;
    case 101: blocks = {3, 4, 23, 3}; break;
    default: blocks = {3, 8, 36, 3}; break;
  }
  out.add("backbone.conv1.weight", {64, 3, 7, 7});
  out.batch_norm("backbone.bn1", 64);
  long inplanes = 64;
  for (int stage = 0; stage < 4; ++stage) {
    const long planes = 64L << stage;
    const int stride = stage == 0 ? 1 : 2;
    for (int b = 0; b < blocks[stage]; ++b) {
      const std::string p = "backbone.layer" + std::to_string(stage + 1) + "." + std::to_string(b);
      if (bottleneck) {
        out.add(p + ".conv1.weight", {planes, inplanes, 1, 1});
        out.batch_norm(p + ".bn1", planes);
        out.add(p + ".conv2.weight", {planes, planes, 3, 3});
        out.batch_norm(p + ".bn2", planes);
        out.add(p + ".conv3.weight", {planes * 4, planes, 1, 1});
        out.batch_norm(p + ".bn3", planes * 4);
      } else {
        out.add(p + ".conv1.weight", {planes, inplanes, 3, 3});
        out.batch_norm(p + ".bn1", planes);
        out.add(p + ".conv2.weight", {planes, planes, 3, 3});
        out.batch_norm(p + ".bn2", planes);
      }
      if (b == 0 && (stride != 1 || inplanes != planes * expansion)) {
        out.add(p + ".downsample.0.weight", {planes * expansion, inplanes, 1, 1});
        out.batch_norm(p + ".downsample.1", planes * expansion);
      }
      inplanes = planes * expansion;
    }
  }
  const int n_deconv = static_cast<int>(c.deconv_filters.size());
  for (int i = 0; i < n_deconv; ++i) {
    const long planes = c.deconv_filters[i];
    const long k = c.deconv_kernels[i];
    // The last deconv's BatchNorm feeds only the unused heatmap head.
    const bool bn_used = i < n_deconv - 1;
    const std::string p = "backbone.deconv_layers." + std::to_string(3 * i);
    out.add(p + ".weight", {inplanes, planes, k, k});
    if (c.deconv_with_bias) out.add(p + ".bias", {planes});
    out.batch_norm("backbone.deconv_layers." + std::to_string(3 * i + 1), planes, bn_used);
    inplanes = planes;
  }
  const long fk = c.final_conv_kernel;
  out.add("backbone.final_layer.weight", {c.backbone_num_joints, inplanes, fk, fk}, false);
  out.add("backbone.final_layer.bias", {c.backbone_num_joints}, false);

  out.linear("reference_points", d, 3);
  out.linear("reference_feats", d * c.num_levels() * c.num_views, d, c.query_adaptation);

  // Decoder layers (lib/models/mvp_decoder.py, lib/models/ops/modules/projattn.py).
  const long hlp = static_cast<long>(c.nhead) * c.num_feature_levels * c.dec_n_points;
  long ray_channels = 0;
  if (c.projattn_posembed_mode == "use_rayconv") ray_channels = 3;
  if (c.projattn_posembed_mode == "use_2d_coordconv") ray_channels = 2;
  for (int l = 0; l < c.num_decoder_layers; ++l) {
    const std::string p = "decoder.layers." + std::to_string(l);
    out.linear(p + ".proj_attn.sampling_offsets", d, hlp * 2);
    out.linear(p + ".proj_attn.attention_weights", d, hlp);
    out.linear(p + ".proj_attn.rayconv", d + ray_channels, d);
    out.linear(p + ".proj_attn.output_proj", d, d);
    out.layer_norm(p + ".norm1", d);
    out.add(p + ".self_attn.in_proj_weight", {3 * d, d});
    out.add(p + ".self_attn.in_proj_bias", {3 * d});
    out.linear(p + ".self_attn.out_proj", d, d);
    out.layer_norm(p + ".norm2", d);
    out.linear(p + ".linear1", d, c.dim_feedforward);
    out.linear(p + ".linear2", c.dim_feedforward, d);
    out.layer_norm(p + ".norm3", d);
    const std::string& f = c.fuse_view_feats;
    if (f == "attn_fuse_subtract" || f == "attn_fuse_subtract_proj")
      out.linear(p + ".attn_proj.1", d, d);
    if (f == "cat_proj") out.linear(p + ".fuse_view_projction", d * c.num_views, d);
    if (f == "sum_proj" || f == "attn_fuse_dot_prod_proj" || f == "attn_fuse_subtract_proj")
      out.linear(p + ".fuse_view_projction", d, d);
  }
  if (c.with_pose_refine)
    for (int l = 0; l < c.num_decoder_layers; ++l)
      out.mlp("decoder.pose_embed." + std::to_string(l), d, d, 3, c.pose_embed_layer);

  if (c.query_embed_type == "image_person_joint") out.add("image_embedding.weight", {1, 2 * d});
  if (c.query_embed_type == "per_joint") {
    out.add("query_embed.weight", {c.num_queries(), 2 * d});
  } else {
    out.add("joint_embedding.weight", {c.num_keypoints, 2 * d});
    out.add("instance_embedding.weight", {c.num_instance, 2 * d});
  }
  for (int l = 0; l < c.num_decoder_layers; ++l)
    out.linear("class_embed." + std::to_string(l), d, 2);
  for (int l = 0; l < c.num_decoder_layers; ++l)
    out.mlp("pose_embed." + std::to_string(l), d, d, 3, c.pose_embed_layer);
  out.add("criterion.empty_weight", {3}, false);
  return std::move(out.entries);
}

}  // namespace mvpd::inference
