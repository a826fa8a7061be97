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

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>
#include <c10/util/SmallVector.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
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
  std::vector<at::Tensor> features;      // per level [V, d, h, w] (decoder order: stride 4 first)
  std::vector<at::Tensor> rays;          // per level [V, h, w, C] (C = 3 rays, 2 coords, 0 none)
  at::Tensor reference_points_init;      // [1, Q, 3] normalised
  std::vector<at::Tensor> hs;            // per layer [1, Q, d]
  std::vector<at::Tensor> references;    // per layer [1, Q, 3] refined reference points
  std::vector<at::Tensor> logits;        // per layer [1, N, 2] (before sigmoid)
  std::vector<at::Tensor> poses;         // per layer [1, N * J', 3] normalised (J' output joints)
  std::vector<at::Tensor> joint_logits;  // per layer [1, N, J', 2] per-joint class logits
  std::vector<LayerTrace> trace;         // per layer, when requested
};

// The backbone's arithmetic; the decoder always runs in float32. kFloat16 is CUDA only;
// kBFloat16 runs on CUDA or on a CPU with AVX512_BF16 (oneDNN's bf16 convolutions), where it is
// refused on other CPUs (oneDNN would emulate it, slower than float32).
enum class BackbonePrecision { kFloat32, kFloat16, kBFloat16 };

// Whether this CPU has the AVX512_BF16 instructions (from /proc/cpuinfo; false elsewhere).
bool cpu_has_avx512_bf16();

class MvPNetwork {
 public:
  // Validates the state dict against `config` and moves the used weights to `device`.
  // Errors: kInvalidInput for a bad state dict or a precision the device cannot run.
  static Result<MvPNetwork> create(const ModelConfig& config, const TensorDict& weights,
                                   const std::string& checkpoint_path, at::Device device,
                                   BackbonePrecision precision = BackbonePrecision::kFloat32);

  const ModelConfig& config() const { return config_; }
  at::Device device() const { return device_; }

  // images: [V, 3, H, W] float32 normalised network input on device(). Returns the levels in
  // decoder order (the official all_feats[::-1] filtered by use_feat_level).
  std::vector<at::Tensor> backbone(const at::Tensor& images) const;

  // Every ConvTranspose2d output of the PoseResNet head in network order (before its BatchNorm
  // + ReLU): what backbone() selects from, and what the 2-D heatmap pretraining builds its
  // final_layer on.
  std::vector<at::Tensor> backbone_deconvs(const at::Tensor& images) const;

  // Whether the checkpoint holds PoseResNet's 2-D head (the last deconv's BatchNorm and
  // final_layer, which the MvP graph leaves out) with one heatmap per output joint.
  bool has_heatmap_head() const { return heatmap_head_; }
  // backbone(), and into `heatmaps` [V, J, h, w] float32 the 2-D head on the last deconv
  // (inference-mode BatchNorm + ReLU + final_layer). Needs has_heatmap_head() (TORCH_CHECK).
  std::vector<at::Tensor> backbone(const at::Tensor& images, at::Tensor& heatmaps) const;

  // Backbone pretraining (mvpctl train --stage backbone): BatchNorm normalises with the batch's
  // statistics and updates the running statistics in place, as nn.BatchNorm2d.train() does.
  // Off (the default) for inference and for the authors' MvP stage (backbone.eval()).
  void set_batchnorm_training(bool training) { bn_training_ = training; }

  // Rays (or 2-D coordinates) per level for these views; depends only on geometry, so a caller
  // with a fixed rig can compute it once and pass it to decode().
  std::vector<at::Tensor> camera_embeddings(const std::vector<at::Tensor>& features,
                                            const std::vector<ViewInput>& views) const;

  // The transformer part. `rays` from camera_embeddings() (computed here when empty).
  // `present` (empty = every view) marks the views that have an image: an absent view (a lost
  // camera) is masked out of the network, its features zeroed for the query adaptation and its
  // projective attention treated as if no point projected into it, so the network decides from
  // the views it has. With every view present the graph is exactly the one without a mask.
  NetworkOutput decode(std::vector<at::Tensor> features, const std::vector<ViewInput>& views,
                       std::vector<at::Tensor> rays = {}, bool trace = false,
                       const std::vector<bool>& present = {}) const;

  // Normalised [.., 3] -> world mm (norm2absolute, float32).
  at::Tensor to_mm(const at::Tensor& normalized) const;

  // Two evaluation orders, equal in exact arithmetic, differing only by float32 rounding
  // (measured against the fixture in tests/inference/test_parity.cpp):
  //  - fast (default): stride-2 k4 ConvTranspose2d as four 2x2 polyphase convolutions (which run
  //    on oneDNN instead of LibTorch's im2col + BLAS transposed-conv path), and ProjAttn's rayconv
  //    applied after the bilinear sampling (sample(Wx + b) = W sample(x) + b sample(1)), or on the
  //    CPU to the touched pixels only (set_rayconv_order), never on every pixel of every level;
  //    the attention-weighted bilinear gather itself is one embedding_bag over pixel-major rows;
  //  - literal: the authors' operation order (conv_transpose2d; rayconv on all pixels).
  void set_literal_order(bool literal) { literal_ = literal; }
  // Fast order on the CPU in float32: ProjAttn's gathers, the camera projection and the
  // self-attention run as fused loops (network.cpp) and the linears above 20480 inputs as oneDNN
  // 1x1 convolutions, instead of ATen's index arithmetic + embedding_bag, bmm and linear, which
  // other devices use. Off: the ATen ops on the CPU too (tests compare the two).
  void set_fused_cpu_kernels(bool fused) { fused_cpu_ = fused; }
  // Fused CPU kernels, where ProjAttn's rayconv runs: before the sampling on the pixels the layer
  // touches (the authors' order; each sampled corner then reads one head's channels), after it
  // on each sampled sum (each corner reads its whole row), or whichever costs less for the
  // layer's counts of touched pixels and sampled corners (the default). Equal up to rounding;
  // the parity tests run each.
  enum class RayconvOrder { kCheaper, kBeforeSampling, kAfterSampling };
  void set_rayconv_order(RayconvOrder order) { rayconv_order_ = order; }
  bool literal_order() const { return literal_; }

  // Training graph (values unchanged): the reference points fed to each layer's camera
  // projection, and carried from layer to layer, are detached as in the authors' MvPDecoder
  // (`reference_points = new_reference_points.detach()`, detach_refpoints_cameraprj_firstlayer);
  // the first layer's pose output still back-propagates into the initial reference points.
  void set_detach_references(bool detach) { detach_refs_ = detach; }

  // Training only: dropout with probability `p` where the authors' MvPDecoderLayer has it in
  // train mode (the self-attention weights, the self-attention, projective-attention and
  // feed-forward residual branches, the feed-forward hidden layer). The masks are drawn on the
  // CPU from a generator seeded by seed_dropout(), so a run (and its resume) draws the same
  // masks. p = 0, the default, is inference: the graph is the one without dropout.
  void set_dropout(double p) { dropout_ = p; }
  void seed_dropout(std::uint64_t seed);

 private:
  // Weights by name, the name given in parts (a prefix such as "decoder.layers.2" and suffixes):
  // the parts are joined in a per-thread buffer that keeps its capacity, so the lookups of a
  // frame set allocate nothing (scripts/alloc-count.sh). Throws (TORCH_CHECK) on a missing name.
  const at::Tensor& w(std::string_view a, std::string_view b = {}, std::string_view c = {}) const;
  at::Tensor linear(const at::Tensor& x, std::string_view name, std::string_view sub = {}) const;
  // x @ weight^T + bias over x's last axis (weight [out, in] contiguous, as at::linear).
  at::Tensor dense(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias) const;
  at::Tensor batch_norm(const at::Tensor& x, std::string_view name,
                        std::string_view sub = {}) const;
  // conv2d (no bias) then BatchNorm `prefix + bn`, or the folded convolution on the fast path.
  at::Tensor conv_bn(const at::Tensor& x, std::string_view prefix, std::string_view conv,
                     std::string_view bn, int64_t stride, int64_t pad) const;
  const std::unordered_map<std::string, at::Tensor>& backbone_weights() const {
    return backbone_low_ ? low_weights_ : weights_;
  }
  at::Tensor activation(const at::Tensor& x) const;
  at::Tensor dropout(const at::Tensor& x) const;
  at::Tensor mlp(const at::Tensor& x, std::string_view name) const;
  // The rows ProjAttn samples, built once per frame set by decode(). Fused CPU kernels: the
  // features and the rays as two pixel-major row sets per level (the features a free view of the
  // channels-last backbone output, no copy); other devices: one [feature, ray] row set per level
  // for the ATen gathers. Empty in the literal order.
  struct SampleRows {
    bool fused = false;
    // On the stack for up to 4 levels: no heap allocation per frame set (scripts/alloc-count.sh).
    c10::SmallVector<at::Tensor, 4> features;  // per level: [V * h * w, C] (fused) or [.., C + R]
    c10::SmallVector<at::Tensor, 4> rays;      // per level: [V * h * w, R] (fused, with rays)
  };
  at::Tensor decoder_layer(int layer, const at::Tensor& tgt, const at::Tensor& query_pos,
                           const at::Tensor& reference, const std::vector<at::Tensor>& features,
                           const std::vector<at::Tensor>& rays, const SampleRows& rows,
                           const std::vector<ViewInput>& views, const at::Tensor& view_mask,
                           LayerTrace* trace) const;
  at::Tensor projective_attention(int layer, const at::Tensor& query, const at::Tensor& reference,
                                  const std::vector<at::Tensor>& features,
                                  const std::vector<at::Tensor>& rays,
                                  const SampleRows& rows) const;

  ModelConfig config_;
  at::Device device_{at::kCPU};
  at::ScalarType backbone_dtype_ = at::kFloat;
  bool backbone_low_ = false;  // backbone_dtype_ is not float32: weights in low_weights_
  // CPU fast path: the backbone runs in channels-last layout (oneDNN's native one), so the
  // convolutions skip their layout reorders and the decoder's pixel-major rows are free views.
  bool channels_last_ = false;
  bool literal_ = false;
  bool fused_cpu_ = true;
  RayconvOrder rayconv_order_ = RayconvOrder::kCheaper;
  bool detach_refs_ = false;
  bool bn_training_ = false;
  bool heatmap_head_ = false;
  // The 2-D head's tensors (the last deconv's BatchNorm, final_layer), held directly so that
  // backbone(images, heatmaps) looks up no names per frame set.
  at::Tensor head_bn_weight_, head_bn_bias_, head_bn_mean_, head_bn_var_, head_weight_, head_bias_;
  double dropout_ = 0;
  mutable at::Generator dropout_gen_;
  // Polyphase 2x2 kernels of the k4/s2/p1 deconvs ([4 * Cout, Cin, 2, 2]), by weight name.
  std::unordered_map<std::string, at::Tensor> polyphase_;
  // Per decoder layer, ProjAttn's rayconv weight [C, cin] as [H, cin, D] for the fused CPU
  // kernel, copied at create(): a network whose weights change afterwards (training) runs in the
  // literal order, which does not use them.
  std::vector<at::Tensor> rayconv_by_head_;
  // The same weights for rayconv before the sampling: the feature part as a [C, d_model, 1, 1]
  // channels-last convolution, the ray part per head [H, cin - d_model, D] (undefined if none).
  std::vector<at::Tensor> rayconv_f_, rayconv_r_;
  std::unordered_map<std::string, at::Tensor> weights_;
  std::unordered_map<std::string, at::Tensor> low_weights_;  // backbone in backbone_dtype_
  // Fast path: every backbone convolution followed by a BatchNorm, with the (inference-mode)
  // BatchNorm folded into its weight and a bias: w * g / sqrt(v + eps), b - m * g / sqrt(v + eps).
  // In backbone_dtype_ and the backbone's memory format. By convolution weight name.
  std::unordered_map<std::string, std::pair<at::Tensor, at::Tensor>> folded_;
};

}  // namespace mvpd::inference
