// Stage-by-stage parity of the C++ MvP network with the authors' PyTorch code on the r18-3view
// reference fixture (official checkpoint format, official config YAML, official preprocessed
// inputs), at the tolerances the fixture README derives from a float64 re-run.
#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <memory>

#include "fixture.hpp"
#include "mvpd/inference/core/network.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::inference {
namespace {

using test::get;
using test::max_abs_diff;

// Prints a measured gap so the test log documents how close the port is.
double measured(const std::string& what, double value) {
  std::cout << "[ measured ] " << what << " = " << value << "\n";
  return value;
}

// max |a - b| / (1 + |b|): for projected pixels, which reach 1e12 for points near a camera plane.
#define MEASURED(expr) measured(#expr, (expr))

double max_rel_diff(const at::Tensor& a, const at::Tensor& b) {
  auto bd = b.to(at::kDouble);
  return ((a.to(at::kDouble) - bd).abs() / (1 + bd.abs())).max().item<double>();
}

struct Run {
  ModelConfig config;
  std::unique_ptr<MvPNetwork> net;
  TensorDict inputs, expected;
  NetworkOutput out;
};

// One forward pass shared by the tests of this file (the suite must stay fast on 2 cores).
const Run& run() {
  static std::unique_ptr<Run> r = [] {
    at::set_num_threads(2);
    auto run = std::make_unique<Run>();
    auto cfg = load_official_config(test::fixture("model_config.yaml"));
    EXPECT_TRUE(cfg.ok()) << (cfg.ok() ? "" : cfg.error().message);
    if (!cfg.ok()) return run;
    run->config = cfg.value();
    const std::string ckpt = test::fixture("model.pth.tar");
    auto weights = read_tensor_file(ckpt);
    EXPECT_TRUE(weights.ok()) << (weights.ok() ? "" : weights.error().message);
    if (!weights.ok()) return run;
    auto net = MvPNetwork::create(run->config, weights.value(), ckpt, at::kCPU);
    EXPECT_TRUE(net.ok()) << (net.ok() ? "" : net.error().message);
    if (!net.ok()) return run;
    run->net = std::make_unique<MvPNetwork>(std::move(net).value());
    run->inputs = test::read_fixture("inputs.pt");
    run->expected = test::read_fixture("expected.pt");
    at::NoGradGuard no_grad;
    auto features = run->net->backbone(get(run->inputs, "views"));
    run->out = run->net->decode(features, test::views_from_inputs(run->inputs), {}, true);
    return run;
  }();
  return *r;
}

// A network of its own on the fixture's config and checkpoint, for a test that changes its
// evaluation settings (the shared run() keeps the defaults).
Result<MvPNetwork> fixture_network() {
  auto cfg = load_official_config(test::fixture("model_config.yaml"));
  if (!cfg.ok()) return cfg.error();
  const std::string ckpt = test::fixture("model.pth.tar");
  auto weights = read_tensor_file(ckpt);
  if (!weights.ok()) return weights.error();
  return MvPNetwork::create(cfg.value(), weights.value(), ckpt, at::kCPU);
}

class Parity : public ::testing::Test {
 protected:
  void SetUp() override {
    MVPD_REQUIRE_FIXTURE();
    ASSERT_TRUE(run().net) << "network could not be built from the fixture";
  }
  const NetworkOutput& out() const { return run().out; }
  std::vector<at::Tensor> out_features() const { return run().out.features; }
  at::Tensor expected(const std::string& key) const { return get(run().expected, key); }
  // Every decoder layer's logits and poses of `out` (from `net`) at the acceptance tolerances.
  void expect_layers_match_the_authors(const MvPNetwork& net, const NetworkOutput& out) const {
    for (int l = 0; l < 3; ++l) {
      const std::string s = std::to_string(l);
      EXPECT_LE(MEASURED(max_abs_diff(out.logits[l], expected("pred_logits_" + s))), 1e-4);
      EXPECT_LE(MEASURED(max_abs_diff(net.to_mm(out.poses[l]), expected("pred_poses_mm_" + s))),
                0.05);
    }
  }
};

// Catches a wrong PoseResNet (block layout, deconv padding, BN in eval mode, level order, taking
// features after instead of before the deconv BatchNorm).
TEST_F(Parity, BackboneLevelsWithinRelative1e4) {
  ASSERT_EQ(out().features.size(), 3u);
  for (int l = 0; l < 3; ++l) {
    auto want = expected("backbone_level_" + std::to_string(l));
    const double scale = want.abs().max().item<double>();
    EXPECT_LE(MEASURED(max_abs_diff(out().features[l], want) / scale), 1e-4) << "level " << l;
  }
}

// Catches ray errors: K scaling per level (non-accumulating), transpose of R, pixel grid offset.
TEST_F(Parity, CameraRaysMatchWithinFloat32Noise) {
  for (int l = 0; l < 3; ++l)
    EXPECT_LE(
        MEASURED(max_abs_diff(out().rays[l], expected("camera_rays_level_" + std::to_string(l)))),
        1e-3)
        << "level " << l;
}

// Catches query embedding order (instance-major) and the query-adaptation pooling layout.
TEST_F(Parity, InitialReferencePoints) {
  EXPECT_LE(MEASURED(max_abs_diff(out().reference_points_init, expected("reference_points_init"))),
            1e-5);
}

// Catches projection (distortion model, R (X - T)), clamping, the affine crop and per-level
// normalisation: the projected pixels and projective-attention reference points of each layer.
// Tolerances: float32 rounding of the refined 3-D points, amplified by the projection of a few
// ill-conditioned queries (README: "query 59"); 1e-4 of the image is 0.03 network pixels.
TEST_F(Parity, ProjectionAndReferencePointsPerLayer) {
  ASSERT_EQ(out().trace.size(), 3u);
  for (int l = 0; l < 3; ++l) {
    const std::string p = "layer_" + std::to_string(l) + "_";
    EXPECT_LE(MEASURED(max_rel_diff(out().trace[l].ref_points_2d_px,
                                    expected(p + "ref_points_2d_projected_px"))),
              5e-3)
        << "layer " << l;
    EXPECT_LE(MEASURED(max_abs_diff(out().trace[l].projattn_reference_points,
                                    expected(p + "projattn_reference_points"))),
              1e-4)
        << "layer " << l;
  }
}

// Catches any flip of the visibility mask (evaluated before clamping, against raw W x H).
TEST_F(Parity, BoundingMasksExact) {
  for (int l = 0; l < 3; ++l) {
    auto want = expected("layer_" + std::to_string(l) + "_bounding");
    EXPECT_TRUE(at::equal(out().trace[l].bounding, want)) << "layer " << l;
  }
}

// Catches the scrambled offset/weight reshape of ProjAttn, the softmax axis, rayconv input
// layout (level-major, features then ray) and the deformable sampling convention. A layout error
// gives O(1) relative differences; float32 rounding of the sampling locations gives ~1e-4.
TEST_F(Parity, ProjectiveAttentionOutputPerLayer) {
  for (int l = 0; l < 3; ++l) {
    auto want = expected("layer_" + std::to_string(l) + "_projattn_output");
    const double scale = want.abs().max().item<double>();
    EXPECT_LE(MEASURED(max_abs_diff(out().trace[l].projattn_output, want) / scale), 5e-4)
        << "layer " << l;
  }
}

// Catches decoder-layer errors (post-norm order, view fusion, FFN) and refinement.
TEST_F(Parity, DecoderHiddenStatesAndReferences) {
  auto hs = expected("decoder_hs");
  auto refs = expected("decoder_inter_references");
  for (int l = 0; l < 3; ++l) {
    EXPECT_LE(MEASURED(max_abs_diff(out().hs[l], hs[l])), 1e-3) << "layer " << l;
    EXPECT_LE(MEASURED(max_abs_diff(out().references[l], refs[l])), 1e-5) << "layer " << l;
  }
}

// The acceptance numbers: every layer's logits (1e-4) and poses (1e-5 normalised, 0.05 mm).
TEST_F(Parity, LogitsAndPosesEveryLayer) {
  for (int l = 0; l < 3; ++l) {
    const std::string s = std::to_string(l);
    EXPECT_LE(MEASURED(max_abs_diff(out().logits[l], expected("pred_logits_" + s))), 1e-4)
        << "layer " << l;
    EXPECT_LE(MEASURED(max_abs_diff(out().poses[l], expected("pred_poses_" + s))), 1e-5)
        << "layer " << l;
    EXPECT_LE(
        MEASURED(max_abs_diff(run().net->to_mm(out().poses[l]), expected("pred_poses_mm_" + s))),
        0.05)
        << "layer " << l;
  }
}

// Catches score/threshold post-processing: final scores (1e-5) and exact valid flags.
TEST_F(Parity, FinalScoresAndValidFlags) {
  auto scores = out().logits.back().select(2, 1).sigmoid().view({-1});
  EXPECT_LE(MEASURED(max_abs_diff(scores, expected("final_scores"))), 1e-5);
  auto valid = (scores > run().config.default_threshold()).to(at::kFloat) - 1;
  EXPECT_TRUE(at::equal(valid, expected("final_valid")));
  auto poses = run().net->to_mm(out().poses.back()).view({run().config.num_instance, -1, 3});
  EXPECT_LE(MEASURED(max_abs_diff(poses, expected("final_poses_mm"))), 0.05);
}

// Catches a divergence between the fast evaluation order (polyphase deconvs, rayconv after
// sampling) and the authors' literal order: both must meet the acceptance tolerances.
TEST_F(Parity, LiteralOperationOrderAlsoMatches) {
  auto net = fixture_network();
  ASSERT_TRUE(net.ok()) << net.error().message;
  net->set_literal_order(true);
  at::NoGradGuard no_grad;
  auto features = net->backbone(get(run().inputs, "views"));
  for (int l = 0; l < 3; ++l) {
    auto want = expected("backbone_level_" + std::to_string(l));
    EXPECT_LE(MEASURED(max_abs_diff(features[l], want) / want.abs().max().item<double>()), 1e-4);
  }
  auto out = net->decode(features, test::views_from_inputs(run().inputs));
  expect_layers_match_the_authors(*net, out);
}

// An absent view (a lost camera): catches a presence mask that changes the all-present graph,
// one that leaves the absent view's features in the query adaptation or the view fusion (the
// output would then depend on them), and a mask without effect.
TEST_F(Parity, AbsentViewIsMaskedOut) {
  at::NoGradGuard no_grad;
  const auto views = test::views_from_inputs(run().inputs);
  auto all =
      run().net->decode(out_features(), views, {}, false, std::vector<bool>(views.size(), true));
  EXPECT_LE(max_abs_diff(all.poses.back(), out().poses.back()), 1e-6);
  EXPECT_LE(max_abs_diff(all.logits.back(), out().logits.back()), 1e-6);
  std::vector<bool> present(views.size(), true);
  present[1] = false;
  auto lost = run().net->decode(out_features(), views, {}, false, present);
  auto noisy = out_features();
  for (auto& f : noisy) {
    f = f.clone();
    f.select(0, 1).normal_();
  }
  auto lost_noisy = run().net->decode(noisy, views, {}, false, present);
  EXPECT_LE(max_abs_diff(lost.poses.back(), lost_noisy.poses.back()), 1e-6);
  EXPECT_LE(max_abs_diff(lost.logits.back(), lost_noisy.logits.back()), 1e-6);
  EXPECT_GT(max_abs_diff(run().net->to_mm(lost.poses.back()), run().net->to_mm(all.poses.back())),
            1.0);
}

// Catches a divergence between the fused CPU gathers of the fast order and the ATen ops that
// CUDA runs for the same step (index arithmetic + embedding_bag): both must meet the
// acceptance tolerances, so the GPU path's arithmetic is checked on every CPU-only machine.
TEST_F(Parity, AtenGatherPathAlsoMatches) {
  auto net = fixture_network();
  ASSERT_TRUE(net.ok()) << net.error().message;
  net->set_fused_cpu_kernels(false);
  at::NoGradGuard no_grad;
  auto out = net->decode(out_features(), test::views_from_inputs(run().inputs));
  expect_layers_match_the_authors(*net, out);
}

// Catches a divergence between the orders of the fused CPU ProjAttn (rayconv on the touched
// pixels before the sampling, on each sampled sum after it, and the default that picks the
// cheaper per layer): each must meet the acceptance tolerances, and they differ only by float32
// rounding.
class RayconvOrders : public Parity,
                      public ::testing::WithParamInterface<MvPNetwork::RayconvOrder> {};

TEST_P(RayconvOrders, MatchTheAuthors) {
  auto net = fixture_network();
  ASSERT_TRUE(net.ok()) << net.error().message;
  net->set_rayconv_order(GetParam());
  at::NoGradGuard no_grad;
  auto out = net->decode(out_features(), test::views_from_inputs(run().inputs));
  expect_layers_match_the_authors(*net, out);
  for (int l = 0; l < 3; ++l)
    EXPECT_LE(MEASURED(max_abs_diff(net->to_mm(out.poses[l]), net->to_mm(run().out.poses[l]))),
              0.05);
}

INSTANTIATE_TEST_SUITE_P(Cases, RayconvOrders,
                         ::testing::Values(MvPNetwork::RayconvOrder::kBeforeSampling,
                                           MvPNetwork::RayconvOrder::kAfterSampling));

// bfloat16 backbone (opt-in precision, AVX512_BF16 CPUs): catches a broken low-precision path
// (wrong dtype conversions, channels-last layout mix-ups, folded BatchNorm in the wrong type)
// while measuring what bfloat16's 8-bit mantissa costs against the authors' float32 output.
// Measured on this fixture: features within 0.6-0.7 % of their range, the same valid persons,
// each within 0.23 mm (mean joint) and 0.41 mm (worst joint) of float32; the bounds leave margin
// for other CPUs' oneDNN kernels but are far below what a broken path gives.
TEST_F(Parity, BFloat16BackboneStaysCloseToFloat32) {
  if (!cpu_has_avx512_bf16()) GTEST_SKIP() << "this CPU has no AVX512_BF16";
  auto cfg = load_official_config(test::fixture("model_config.yaml"));
  ASSERT_TRUE(cfg.ok());
  const std::string ckpt = test::fixture("model.pth.tar");
  auto weights = read_tensor_file(ckpt);
  ASSERT_TRUE(weights.ok());
  auto net = MvPNetwork::create(cfg.value(), weights.value(), ckpt, at::kCPU,
                                BackbonePrecision::kBFloat16);
  ASSERT_TRUE(net.ok()) << net.error().message;
  at::NoGradGuard no_grad;
  auto features = net->backbone(get(run().inputs, "views"));
  for (int l = 0; l < 3; ++l) {
    auto want = expected("backbone_level_" + std::to_string(l));
    EXPECT_EQ(features[l].scalar_type(), at::kFloat);
    EXPECT_LE(MEASURED(max_abs_diff(features[l], want) / want.abs().max().item<double>()), 0.05);
  }
  auto out = net->decode(features, test::views_from_inputs(run().inputs));
  auto scores = out.logits.back().select(2, 1).sigmoid().view({-1});
  auto valid = scores > run().config.default_threshold();
  auto want_valid = expected("final_valid") == 0;
  EXPECT_TRUE(at::equal(valid, want_valid)) << "the same persons must pass the threshold";
  MEASURED(max_abs_diff(scores, expected("final_scores")));
  auto poses = net->to_mm(out.poses.back()).view({run().config.num_instance, -1, 3});
  auto want_poses = expected("final_poses_mm");
  auto person_err = (poses - want_poses).norm(2, -1).mean(-1);  // mean joint error per query
  auto valid_err = person_err.masked_select(want_valid);
  ASSERT_GT(valid_err.numel(), 0);
  EXPECT_LE(MEASURED(valid_err.max().item<double>()), 2.0) << "mm, mean per joint, worst person";
  EXPECT_LE(MEASURED((poses - want_poses)
                         .norm(2, -1)
                         .masked_select(want_valid.unsqueeze(-1))
                         .max()
                         .item<double>()),
            5.0)
      << "mm, worst joint of a valid person";
}

}  // namespace
}  // namespace mvpd::inference
