// MvP (Multi-view Pose transformer, Wang et al. 2021) as functional ATen code over the official
// state dict: PoseResNet backbone, RayConv, hierarchical queries with query adaptation, decoder
// layers with projective attention, per-layer refinement, class and pose heads. Numerics follow
// the authors' float32 code path (see ../shared/fixtures/mvp/r18-3view/README.md).
//
// Inference-internal header (includes ATen). A MvPNetwork is immutable after create(); its const
// methods may be called from several threads at once (LibTorch ops are re-entrant), each call
// blocks for the duration of the forward pass. Errors from LibTorch are c10::Error exceptions;
// callers at the module boundary convert them (see pipeline.cpp).
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <unordered_map>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/model/model_config.hpp"
#include "mvpd/inference/model/view_geometry.hpp"

namespace mvpd::inference {

// Intermediate tensors of one decoder layer, recorded only when asked (parity tests, debugging).
struct LayerTrace {
  at::Tensor ref_points_2d_px;           // [1, V, Q, 2] raw-image pixels, before clamping
  at::Tensor bounding;                   // [1, V, Q] bool visibility mask
  at::Tensor projattn_reference_points;  // [V, Q, F, 2] normalised per-level reference points
  at::Tensor projattn_output;            // [V, Q, d] before the mask and view fusion
};

struct NetworkOutput {
  std::vector<at::Tensor> features;   // per level [V, d, h, w] (decoder order: stride 4 first)
  std::vector<at::Tensor> rays;       // per level [V, h, w, C] (C = 3 rays, 2 coords, 0 none)
  at::Tensor reference_points_init;   // [1, Q, 3] normalised
  std::vector<at::Tensor> hs;         // per layer [1, Q, d]
  std::vector<at::Tensor> references; // per layer [1, Q, 3] refined reference points
  std::vector<at::Tensor> logits;     // per layer [1, N, 2] (before sigmoid)
  std::vector<at::Tensor> poses;      // per layer [1, N * J', 3] normalised (J' output joints)
  std::vector<at::Tensor> joint_logits;  // per layer [1, N, J', 2] per-joint class logits
  std::vector<LayerTrace> trace;      // per layer, when requested
};

class MvPNetwork {
 public:
  // Validates the state dict against `config` and moves the used weights to `device`.
  // `backbone_half` runs the backbone in float16 (CUDA only); the decoder always runs in float32.
  static Result<MvPNetwork> create(const ModelConfig& config, const TensorDict& weights,
                                   const std::string& checkpoint_path, at::Device device,
                                   bool backbone_half = false);

  const ModelConfig& config() const { return config_; }
  at::Device device() const { return device_; }

  // images: [V, 3, H, W] float32 normalised network input on device(). Returns the levels in
  // decoder order (the official all_feats[::-1] filtered by use_feat_level).
  std::vector<at::Tensor> backbone(const at::Tensor& images) const;

  // Every ConvTranspose2d output of the PoseResNet head in network order (before its BatchNorm
  // + ReLU): what backbone() selects from, and what the 2-D heatmap pretraining builds its
  // final_layer on.
  std::vector<at::Tensor> backbone_deconvs(const at::Tensor& images) const;

  // Backbone pretraining (mvpctl train --stage backbone): BatchNorm normalises with the batch's
  // statistics and updates the running statistics in place, as nn.BatchNorm2d.train() does.
  // Off (the default) for inference and for the authors' MvP stage (backbone.eval()).
  void set_batchnorm_training(bool training) { bn_training_ = training; }

  // Rays (or 2-D coordinates) per level for these views; depends only on geometry, so a caller
  // with a fixed rig can compute it once and pass it to decode().
  std::vector<at::Tensor> camera_embeddings(const std::vector<at::Tensor>& features,
                                            const std::vector<ViewInput>& views) const;

  // The transformer part. `rays` from camera_embeddings() (computed here when empty).
  NetworkOutput decode(std::vector<at::Tensor> features, const std::vector<ViewInput>& views,
                       std::vector<at::Tensor> rays = {}, bool trace = false) const;

  // Normalised [.., 3] -> world mm (norm2absolute, float32).
  at::Tensor to_mm(const at::Tensor& normalized) const;

  // Two evaluation orders, equal in exact arithmetic, differing only by float32 rounding
  // (measured against the fixture in tests/inference/test_parity.cpp):
  //  - fast (default): stride-2 k4 ConvTranspose2d as four 2x2 polyphase convolutions (which run
  //    on oneDNN instead of LibTorch's im2col + BLAS transposed-conv path), and ProjAttn's rayconv
  //    applied after the bilinear sampling (sample(Wx + b) = W sample(x) + b sample(1)), so the
  //    linear runs on the V*Q*H sampled vectors instead of on every pixel of every level; the
  //    attention-weighted bilinear gather itself is one embedding_bag over pixel-major rows;
  //  - literal: the authors' operation order (conv_transpose2d; rayconv on all pixels).
  void set_literal_order(bool literal) { literal_ = literal; }
  bool literal_order() const { return literal_; }

  // Training graph (values unchanged): the reference points fed to each layer's camera
  // projection, and carried from layer to layer, are detached as in the authors' MvPDecoder
  // (`reference_points = new_reference_points.detach()`, detach_refpoints_cameraprj_firstlayer);
  // the first layer's pose output still back-propagates into the initial reference points.
  void set_detach_references(bool detach) { detach_refs_ = detach; }

 private:
  const at::Tensor& w(const std::string& name) const;
  at::Tensor linear(const at::Tensor& x, const std::string& name) const;
  at::Tensor batch_norm(const at::Tensor& x, const std::string& name) const;
  at::Tensor activation(const at::Tensor& x) const;
  at::Tensor mlp(const at::Tensor& x, const std::string& name) const;
  at::Tensor decoder_layer(int layer, const at::Tensor& tgt, const at::Tensor& query_pos,
                           const at::Tensor& reference, const std::vector<at::Tensor>& features,
                           const std::vector<at::Tensor>& rays, const at::Tensor& value_rows,
                           const std::vector<ViewInput>& views, LayerTrace* trace) const;
  at::Tensor projective_attention(int layer, const at::Tensor& query,
                                  const at::Tensor& reference,
                                  const std::vector<at::Tensor>& features,
                                  const std::vector<at::Tensor>& rays,
                                  const at::Tensor& value_rows) const;

  ModelConfig config_;
  at::Device device_{at::kCPU};
  bool backbone_half_ = false;
  bool literal_ = false;
  bool detach_refs_ = false;
  bool bn_training_ = false;
  // Polyphase 2x2 kernels of the k4/s2/p1 deconvs ([4 * Cout, Cin, 2, 2]), by weight name.
  std::unordered_map<std::string, at::Tensor> polyphase_;
  std::unordered_map<std::string, at::Tensor> weights_;
  std::unordered_map<std::string, at::Tensor> weights_half_;  // backbone in fp16
};

}  // namespace mvpd::inference
