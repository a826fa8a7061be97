#include "mvpd/inference/model/official_config.hpp"

#include <yaml-cpp/yaml.h>

#include <map>
#include <set>
#include <sstream>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/base/input_file.hpp"

namespace mvpd::inference {
namespace {

// Keys of the authors' lib/core/config.py, per section (unknown keys raise ValueError there).
const std::map<std::string, std::set<std::string>>& known_keys() {
  static const std::map<std::string, std::set<std::string>> kKeys = {
      {"NETWORK",
       {"PRETRAINED", "PRETRAINED_BACKBONE", "NUM_JOINTS", "INPUT_SIZE", "HEATMAP_SIZE",
        "IMAGE_SIZE", "SIGMA", "TARGET_TYPE", "AGGRE", "USE_GT", "BETA"}},
      {"POSE_RESNET",
       {"NUM_LAYERS", "DECONV_WITH_BIAS", "NUM_DECONV_LAYERS", "NUM_DECONV_FILTERS",
        "NUM_DECONV_KERNELS", "FINAL_CONV_KERNEL"}},
      {"DATASET",
       {"ROOT", "TRAIN_DATASET", "TEST_DATASET", "TRAIN_SUBSET", "TEST_SUBSET", "ROOTIDX",
        "DATA_FORMAT", "BBOX", "CROP", "COLOR_RGB", "FLIP", "DATA_AUGMENTATION", "CAMERA_NUM",
        "DATA_ROOT", "SCALE_FACTOR", "ROT_FACTOR", "PESUDO_GT"}},
      {"MULTI_PERSON",
       {"SPACE_SIZE", "SPACE_CENTER", "INITIAL_CUBE_SIZE", "MAX_PEOPLE_NUM", "THRESHOLD"}},
      {"DECODER",
       {"d_model",
        "nhead",
        "dim_feedforward",
        "dropout",
        "activation",
        "num_feature_levels",
        "dec_n_points",
        "num_decoder_layers",
        "return_intermediate_dec",
        "num_instance",
        "num_keypoints",
        "num_views",
        "with_pose_refine",
        "aux_loss",
        "lr_linear_proj_mult",
        "loss_pose_normalize",
        "loss_joint_type",
        "pred_class_fuse",
        "pred_conf_threshold",
        "match_coord",
        "detach_refpoints_cameraprj_firstlayer",
        "fuse_view_feats",
        "use_loss_pose_perbone",
        "use_loss_pose_perjoint_aligned",
        "use_loss_pose_perprojection",
        "use_quality_focal_loss",
        "loss_weight_loss_ce",
        "loss_pose_perjoint",
        "loss_pose_perbone",
        "loss_pose_perjoint_aligned",
        "loss_heatmap2d",
        "epipolar_encoder",
        "REGRESS_GRID_SIZE",
        "REGRESS_CUBE_SIZE",
        "agnostic_v2vnet",
        "voxel_regression_type",
        "pose_embed_layer",
        "query_embed_type",
        "optimizer",
        "lr_decay_epoch",
        "projattn_posembed_mode",
        "use_feat_level",
        "query_adaptation",
        "inference_conf_thr",
        "convert_joint_format_indices"}},
  };
  return kKeys;
}

const std::set<std::string>& top_level_keys() {
  static const std::set<std::string> kTop = {
      "OUTPUT_DIR",   "LOG_DIR",    "DATA_DIR",    "BACKBONE_MODEL", "MODEL",   "GPUS",
      "WORKERS",      "PRINT_FREQ", "MODEL_EXTRA", "CUDNN",          "NETWORK", "POSE_RESNET",
      "LOSS",         "DATASET",    "TRAIN",       "TEST",           "DEBUG",   "PICT_STRUCT",
      "MULTI_PERSON", "DECODER",    "SMPL"};
  return kTop;
}

class Reader {
 public:
  Reader(std::string name, Diagnostics& diag) : name_(std::move(name)), diag_(diag) {}

  void problem(const YAML::Node& node, const std::string& message) {
    const auto mark = node.Mark();
    diag_.add(name_, mark.line >= 0 ? mark.line + 1 : 0, mark.column >= 0 ? mark.column + 1 : 0,
              message);
  }

  template <typename T>
  void scalar(const YAML::Node& section, const std::string& sec, const char* key, T& out,
              const char* type) {
    const YAML::Node n = section[key];
    if (!n) return;
    if (!n.IsScalar() || !YAML::convert<T>::decode(n, out))
      problem(n, sec + "." + key + " must be " + type);
  }
  void integer(const YAML::Node& s, const std::string& sec, const char* key, int& out) {
    scalar(s, sec, key, out, "an integer");
  }
  void boolean(const YAML::Node& s, const std::string& sec, const char* key, bool& out) {
    scalar(s, sec, key, out, "true or false");
  }
  void string(const YAML::Node& s, const std::string& sec, const char* key, std::string& out) {
    scalar(s, sec, key, out, "a string");
  }
  template <typename T>
  bool list(const YAML::Node& section, const std::string& sec, const char* key, std::vector<T>& out,
            const char* type, bool allow_scalar = false) {
    const YAML::Node n = section[key];
    if (!n) return false;
    std::vector<T> values;
    if (allow_scalar && n.IsScalar()) {
      T v;
      if (!YAML::convert<T>::decode(n, v)) {
        problem(n, sec + "." + key + " must be " + type);
        return false;
      }
      values = {v, v};
    } else if (n.IsSequence()) {
      for (const auto& e : n) {
        T v;
        if (!e.IsScalar() || !YAML::convert<T>::decode(e, v)) {
          problem(e, sec + "." + key + " entries must be " + type);
          return false;
        }
        values.push_back(v);
      }
    } else {
      problem(n, sec + "." + key + " must be a list of " + type);
      return false;
    }
    out = std::move(values);
    return true;
  }

 private:
  std::string name_;
  Diagnostics& diag_;
};

std::vector<std::string> sorted(const std::set<std::string>& keys) {
  return {keys.begin(), keys.end()};
}

}  // namespace

Result<ModelConfig> parse_official_config(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    const int line = e.mark.line >= 0 ? e.mark.line + 1 : 0;
    return make_error(ErrorCode::kInvalidInput,
                      name + ":" + std::to_string(line) + ": not valid YAML (" + e.msg + ")");
  }
  if (!root.IsMap())
    return make_error(ErrorCode::kInvalidInput,
                      name + ": not an MvP config (expected a mapping of sections)");
  Diagnostics diag;
  Reader r(name, diag);
  ModelConfig c;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>("");
    if (!top_level_keys().count(key)) {
      const std::string near = closest_match(key, sorted(top_level_keys()));
      r.problem(kv.first, "unknown section '" + key + "'" +
                              (near.empty() ? "" : " (did you mean '" + near + "'?)"));
      continue;
    }
    auto it = known_keys().find(key);
    if (it == known_keys().end()) continue;
    if (!kv.second.IsMap()) {
      r.problem(kv.second, key + " must be a mapping");
      continue;
    }
    for (const auto& entry : kv.second) {
      const std::string sub = entry.first.as<std::string>("");
      if (!it->second.count(sub)) {
        const std::string near = closest_match(sub, sorted(it->second));
        r.problem(entry.first, "unknown key " + key + "." + sub +
                                   (near.empty() ? "" : " (did you mean '" + near + "'?)"));
      }
    }
  }
  if (!diag.empty()) return diag.to_error();

  if (const YAML::Node ds = root["DATASET"]) {
    r.integer(ds, "DATASET", "CAMERA_NUM", c.num_views);
    r.boolean(ds, "DATASET", "COLOR_RGB", c.color_rgb);
  }
  if (const YAML::Node net = root["NETWORK"]) {
    std::vector<int> size;
    if (r.list(net, "NETWORK", "IMAGE_SIZE", size, "integers", true)) {
      if (size.size() != 2)
        r.problem(net["IMAGE_SIZE"], "NETWORK.IMAGE_SIZE must be [width, height]");
      else
        c.image_width = size[0], c.image_height = size[1];
    }
    r.integer(net, "NETWORK", "NUM_JOINTS", c.backbone_num_joints);
  }
  if (const YAML::Node pr = root["POSE_RESNET"]) {
    r.integer(pr, "POSE_RESNET", "NUM_LAYERS", c.resnet_layers);
    r.boolean(pr, "POSE_RESNET", "DECONV_WITH_BIAS", c.deconv_with_bias);
    r.list(pr, "POSE_RESNET", "NUM_DECONV_FILTERS", c.deconv_filters, "integers");
    r.list(pr, "POSE_RESNET", "NUM_DECONV_KERNELS", c.deconv_kernels, "integers");
    r.integer(pr, "POSE_RESNET", "FINAL_CONV_KERNEL", c.final_conv_kernel);
    int n = static_cast<int>(c.deconv_filters.size());
    r.integer(pr, "POSE_RESNET", "NUM_DECONV_LAYERS", n);
    if (n != static_cast<int>(c.deconv_filters.size()) ||
        n != static_cast<int>(c.deconv_kernels.size()))
      r.problem(pr,
                "POSE_RESNET.NUM_DECONV_LAYERS must equal the length of NUM_DECONV_FILTERS "
                "and NUM_DECONV_KERNELS");
  }
  if (const YAML::Node mp = root["MULTI_PERSON"]) {
    for (auto [key, target] :
         {std::pair<const char*, std::array<double, 3>*>{"SPACE_SIZE", &c.space_size},
          {"SPACE_CENTER", &c.space_center}}) {
      std::vector<double> v;
      if (r.list(mp, "MULTI_PERSON", key, v, "numbers")) {
        if (v.size() != 3)
          r.problem(mp[key], std::string("MULTI_PERSON.") + key + " must have three entries");
        else
          *target = {v[0], v[1], v[2]};
      }
    }
  }
  if (const YAML::Node d = root["DECODER"]) {
    const std::string s = "DECODER";
    r.integer(d, s, "d_model", c.d_model);
    r.integer(d, s, "nhead", c.nhead);
    r.integer(d, s, "dim_feedforward", c.dim_feedforward);
    r.scalar(d, s, "dropout", c.dropout, "a number");
    r.string(d, s, "activation", c.activation);
    r.integer(d, s, "num_feature_levels", c.num_feature_levels);
    r.integer(d, s, "dec_n_points", c.dec_n_points);
    r.integer(d, s, "num_decoder_layers", c.num_decoder_layers);
    r.integer(d, s, "num_instance", c.num_instance);
    r.integer(d, s, "num_keypoints", c.num_keypoints);
    r.boolean(d, s, "with_pose_refine", c.with_pose_refine);
    r.string(d, s, "pred_class_fuse", c.pred_class_fuse);
    r.string(d, s, "fuse_view_feats", c.fuse_view_feats);
    r.string(d, s, "query_embed_type", c.query_embed_type);
    r.string(d, s, "projattn_posembed_mode", c.projattn_posembed_mode);
    r.integer(d, s, "pose_embed_layer", c.pose_embed_layer);
    r.list(d, s, "use_feat_level", c.use_feat_level, "integers");
    r.boolean(d, s, "query_adaptation", c.query_adaptation);
    r.list(d, s, "inference_conf_thr", c.inference_conf_thr, "numbers");
    if (const YAML::Node j = d["convert_joint_format_indices"]; j && !j.IsNull()) {
      std::vector<int> idx;
      if (r.list(d, s, "convert_joint_format_indices", idx, "integers"))
        c.convert_joint_format_indices = idx;
    }
    bool return_intermediate = true;
    r.boolean(d, s, "return_intermediate_dec", return_intermediate);
    if (!return_intermediate)
      r.problem(d["return_intermediate_dec"],
                "DECODER.return_intermediate_dec false is not supported (the authors' forward "
                "pass needs every layer's output)");
  }
  if (!diag.empty()) return diag.to_error();
  if (auto status = c.validate(); !status.ok())
    return make_error(ErrorCode::kInvalidInput, name + ": " + status.error().message);
  return c;
}

Result<ModelConfig> load_official_config(const std::string& path) {
  // base's input hygiene: a regular file within the model-config limit, never a FIFO or device.
  MVPD_ASSIGN_OR_RETURN(std::string text, read_input_file(path, kModelConfigInput));
  return parse_official_config(text, path);
}

}  // namespace mvpd::inference
