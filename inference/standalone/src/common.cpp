#include "common.hpp"

#include <ATen/ATen.h>
#include <torch/version.h>

#include <chrono>

#include "device.hpp"
#include "mvpd/base/atomic_file.hpp"
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd/inference/core/network.hpp"
#include "mvpd/inference/core/torch_error.hpp"

namespace mvpd::infer_check {
namespace {

using inference::torch_guard;
using inference::TorchOrigin;

Result<at::Tensor> entry(const inference::TensorDict& dict, const std::string& key,
                         const std::string& path, std::vector<int64_t> shape) {
  const at::Tensor* t = dict.find(key);
  if (!t) return make_error(ErrorCode::kInvalidInput, path + ": entry '" + key + "' is missing");
  if (!shape.empty() && t->sizes() != at::IntArrayRef(shape))
    return make_error(ErrorCode::kInvalidInput, path + ": entry '" + key + "' has shape " +
                                                    c10::str(t->sizes()) + ", expected " +
                                                    c10::str(at::IntArrayRef(shape)));
  return t->to(at::kDouble).contiguous();
}

}  // namespace

Result<OfficialInputs> load_official_inputs(const std::string& path) {
  MVPD_ASSIGN_OR_RETURN(inference::TensorDict dict, inference::read_tensor_file(path));
  return torch_guard("reading " + path, TorchOrigin::kInputData, [&]() -> Result<OfficialInputs> {
    const at::Tensor* images = dict.find("views");
    if (!images || images->dim() != 4 || images->size(1) != 3)
      return make_error(ErrorCode::kInvalidInput,
                        path + ": entry 'views' must be a [V, 3, H, W] tensor");
    const int64_t V = images->size(0);
    OfficialInputs in;
    in.images = images->to(at::kFloat).contiguous();
    MVPD_ASSIGN_OR_RETURN(at::Tensor R, entry(dict, "camera.R", path, {V, 3, 3}));
    MVPD_ASSIGN_OR_RETURN(at::Tensor T, entry(dict, "camera.T", path, {V, 3, 1}));
    MVPD_ASSIGN_OR_RETURN(at::Tensor k, entry(dict, "camera.k", path, {V, 3, 1}));
    MVPD_ASSIGN_OR_RETURN(at::Tensor p, entry(dict, "camera.p", path, {V, 2, 1}));
    MVPD_ASSIGN_OR_RETURN(at::Tensor fx, entry(dict, "camera.fx", path, {V}));
    MVPD_ASSIGN_OR_RETURN(at::Tensor fy, entry(dict, "camera.fy", path, {V}));
    MVPD_ASSIGN_OR_RETURN(at::Tensor cx, entry(dict, "camera.cx", path, {V}));
    MVPD_ASSIGN_OR_RETURN(at::Tensor cy, entry(dict, "camera.cy", path, {V}));
    MVPD_ASSIGN_OR_RETURN(at::Tensor center, entry(dict, "center", path, {V, 2}));
    MVPD_ASSIGN_OR_RETURN(at::Tensor affine, entry(dict, "affine_trans", path, {V, 3, 3}));
    auto r = R.accessor<double, 3>(), t = T.accessor<double, 3>(), kk = k.accessor<double, 3>(),
         pp = p.accessor<double, 3>(), a = affine.accessor<double, 3>();
    auto c = center.accessor<double, 2>();
    in.views.resize(V);
    for (int64_t v = 0; v < V; ++v) {
      auto& cam = in.views[v].camera;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) cam.R[i][j] = r[v][i][j];
        cam.T[i] = t[v][i][0];
        cam.k[i] = kk[v][i][0];
      }
      cam.p = {pp[v][0][0], pp[v][1][0]};
      cam.fx = fx[v].item<double>();
      cam.fy = fy[v].item<double>();
      cam.cx = cx[v].item<double>();
      cam.cy = cy[v].item<double>();
      // meta['center'] is half the raw image size (lib/dataset/JointsDataset.py).
      cam.width = static_cast<int>(c[v][0] * 2);
      cam.height = static_cast<int>(c[v][1] * 2);
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 3; ++j) in.views[v].affine[i * 3 + j] = a[v][i][j];
    }
    return in;
  });
}

at::Tensor LayerOutputs::scores() const {
  return logits.back().select(2, 1).sigmoid().view({-1});
}

Result<LayerOutputs> run_network(const inference::ModelConfig& config,
                                 const inference::TensorDict& weights,
                                 const std::string& weights_path, const OfficialInputs& inputs,
                                 const at::Device& device, bool half) {
  if (static_cast<int>(inputs.views.size()) != config.num_views ||
      inputs.images.size(2) != config.image_height || inputs.images.size(3) != config.image_width)
    return make_error(
        ErrorCode::kInvalidInput,
        "the inputs hold " + std::to_string(inputs.views.size()) + " views of " +
            std::to_string(inputs.images.size(3)) + "x" + std::to_string(inputs.images.size(2)) +
            " but the model takes " + std::to_string(config.num_views) + " of " +
            std::to_string(config.image_width) + "x" + std::to_string(config.image_height));
  MVPD_ASSIGN_OR_RETURN(
      inference::MvPNetwork net, torch_guard("loading the weights", TorchOrigin::kInputData, [&] {
        return inference::MvPNetwork::create(
            config, weights, weights_path, device,
            half ? inference::BackbonePrecision::kFloat16 : inference::BackbonePrecision::kFloat32);
      }));
  return torch_guard("running the network on " + device.str(), [&]() -> Result<LayerOutputs> {
    at::NoGradGuard no_grad;
    auto images = inputs.images.to(device);
    synchronize(device);
    const auto t0 = std::chrono::steady_clock::now();
    auto features = net.backbone(images);
    auto out = net.decode(features, inputs.views);
    synchronize(device);
    const auto t1 = std::chrono::steady_clock::now();
    LayerOutputs r;
    r.forward_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    for (std::size_t l = 0; l < out.poses.size(); ++l) {
      r.poses.push_back(out.poses[l].to(at::kCPU, at::kFloat).contiguous());
      r.poses_mm.push_back(net.to_mm(out.poses[l]).to(at::kCPU, at::kFloat).contiguous());
      r.logits.push_back(out.logits[l].to(at::kCPU, at::kFloat).contiguous());
    }
    return r;
  });
}

Status write_layer_outputs(const std::string& path, const LayerOutputs& out) {
  inference::TensorDict dict;
  for (std::size_t l = 0; l < out.poses.size(); ++l) {
    const std::string s = std::to_string(l);
    dict.entries.emplace_back("poses_" + s, out.poses[l]);
    dict.entries.emplace_back("poses_mm_" + s, out.poses_mm[l]);
    dict.entries.emplace_back("logits_" + s, out.logits[l]);
  }
  return inference::write_tensor_file(path, dict);
}

Result<LayerOutputs> read_layer_outputs(const std::string& path, int layers) {
  MVPD_ASSIGN_OR_RETURN(inference::TensorDict dict, inference::read_tensor_file(path));
  LayerOutputs out;
  for (int l = 0; l < layers; ++l) {
    const std::string s = std::to_string(l);
    for (auto [key, dst] : {std::pair{"poses_", &out.poses}, std::pair{"poses_mm_", &out.poses_mm},
                            std::pair{"logits_", &out.logits}}) {
      const at::Tensor* t = dict.find(key + s);
      if (!t)
        return make_error(
            ErrorCode::kInvalidInput,
            path + ": entry '" + key + s + "' is missing (written for another model?)");
      dst->push_back(t->to(at::kFloat));
    }
  }
  return out;
}

Status write_text(const std::string& path, const std::string& text) {
  return write_file_atomically(path, text);
}

std::string torch_version() {
  return std::to_string(TORCH_VERSION_MAJOR) + "." + std::to_string(TORCH_VERSION_MINOR) + "." +
         std::to_string(TORCH_VERSION_PATCH);
}

}  // namespace mvpd::infer_check
