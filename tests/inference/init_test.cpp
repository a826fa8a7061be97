// A checkpoint made from scratch (mvpctl model init, mvpctl train without --init) against the
// statistics of the authors' own fresh model (fixtures/init/r18-3view.json, made with their
// get_mvp over seeds 1-3): fixed tensors equal, random tensors with the same spread, decoder
// layers and per-layer heads as copies where theirs are.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>

#include "fixture.hpp"
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::inference {
namespace {

constexpr std::uint64_t kSeeds[] = {1, 2, 3};

std::string init_fixture() {
  const std::string path = std::string(MVPD_SHARED_DIR) + "/fixtures/init/r18-3view.json";
  return std::filesystem::exists(path) ? path : "";
}

struct Stats {
  double mean = 0, std = 0, amax = 0;
};

// Mean, standard deviation (unbiased, as torch.std) and max |x|, averaged over the seeds' dicts,
// as the fixture's generator averages them.
Stats averaged(const std::vector<TensorDict>& dicts, const std::string& name) {
  Stats s;
  for (const auto& d : dicts) {
    auto t = d.find(name)->to(at::kDouble);
    s.mean += t.mean().item<double>();
    s.std += t.numel() > 1 ? t.std().item<double>() : 0.0;
    s.amax += t.abs().max().item<double>();
  }
  const double n = static_cast<double>(dicts.size());
  return {s.mean / n, s.std / n, s.amax / n};
}

class Initialisation : public ::testing::Test {
 protected:
  void SetUp() override {
    if (init_fixture().empty() || test::fixture_dir().empty())
      GTEST_SKIP() << "fixtures/init/r18-3view.json or fixtures/mvp/r18-3view not found under "
                   << MVPD_SHARED_DIR;
    // Python's json writes NaN and Infinity (level_embed's statistics), which JSON lacks.
    std::ifstream in(init_fixture());
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text = std::regex_replace(text, std::regex(R"(-?\b(NaN|Infinity)\b)"), "null");
    ref_ = nlohmann::json::parse(text);
    auto cfg = load_official_config(test::fixture("model_config.yaml"));
    ASSERT_TRUE(cfg.ok()) << cfg.error().message;
    config_ = *cfg;
    for (auto seed : kSeeds) {
      auto dict = initialized_state_dict(config_, seed, false);
      ASSERT_TRUE(dict.ok()) << dict.error().message;
      dicts_.push_back(std::move(dict).value());
    }
  }
  nlohmann::json ref_;
  ModelConfig config_;
  std::vector<TensorDict> dicts_;
};

// Catches a tensor the writer leaves out, adds, or shapes differently from the authors' model.
TEST_F(Initialisation, SameTensorsAndShapes) {
  const auto& tensors = ref_["tensors"];
  // The fixture lists the floating-point tensors (not BatchNorm's num_batches_tracked).
  std::size_t floating = 0;
  for (const auto& [name, t] : dicts_[0].entries) floating += t.is_floating_point() ? 1 : 0;
  EXPECT_EQ(floating, tensors.size());
  for (const auto& [name, spec] : tensors.items()) {
    const at::Tensor* t = dicts_[0].find(name);
    ASSERT_NE(t, nullptr) << name << " missing";
    EXPECT_EQ(t->sizes().vec(), spec["shape"].get<std::vector<int64_t>>()) << name;
  }
}

// Catches a constant of the authors' initialisation that differs: the sampling-offset grid
// (zero offsets leave every sampling point on the reference point), zero attention and pose-head
// weights, the focal prior, empty_weight [1, 1, eos], BatchNorm and LayerNorm constants.
TEST_F(Initialisation, FixedTensorsEqualTheAuthors) {
  int checked = 0;
  for (const auto& [name, spec] : ref_["tensors"].items()) {
    if (!spec["fixed"].get<bool>()) continue;
    for (const auto& dict : dicts_) {
      auto t = dict.find(name)->to(at::kFloat).contiguous().reshape({-1});
      if (spec.contains("values") && spec["values"].is_array() && !spec["values"].empty()) {
        const auto values = spec["values"].get<std::vector<float>>();
        ASSERT_EQ(t.numel(), static_cast<int64_t>(values.size())) << name;
        const float* p = t.data_ptr<float>();
        for (std::size_t i = 0; i < values.size(); ++i)
          ASSERT_EQ(p[i], values[i]) << name << "[" << i << "]";
      }
      EXPECT_NEAR(t.to(at::kDouble).sum().item<double>(), spec["sum"].get<double>(),
                  1e-6 * std::max(1.0, std::abs(spec["sum"].get<double>())))
          << name;
    }
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

// Catches a random tensor drawn from another distribution than the authors': xavier where they
// keep nn.Linear's default (about twice the spread), N(0, 1) class weights (28x), normal where
// uniform (the max |x| tells them apart at the same std).
TEST_F(Initialisation, RandomTensorsHaveTheAuthorsSpread) {
  int checked = 0;
  for (const auto& [name, spec] : ref_["tensors"].items()) {
    // level_embed is uninitialised memory in the authors' code (fixtures/init/README.md).
    if (spec["fixed"].get<bool>() || name == "level_embed") continue;
    const Stats ours = averaged(dicts_, name);
    const double ref_std = spec["std"].get<double>();
    const double ref_mean = spec["mean"].get<double>();
    const double ref_amax = spec["amax"].get<double>();
    const double n = static_cast<double>(dicts_[0].find(name)->numel());
    // Sampling noise of three draws of n values: std and mean within a few standard errors.
    const double se = ref_std / std::sqrt(3.0 * n);
    EXPECT_NEAR(ours.std, ref_std, 0.05 * ref_std + 6 * se) << name;
    EXPECT_NEAR(ours.mean, ref_mean, 8 * se + 1e-9) << name;
    EXPECT_NEAR(ours.amax, ref_amax, 0.2 * ref_amax) << name;
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

// Catches decoder layers drawn independently where the authors deep-copy one layer, and the
// reverse; the fixture names each layer's tensor and whether it equals layer 0's.
TEST_F(Initialisation, DecoderLayersAreCopiesWhereTheAuthorsAre) {
  const std::regex index(R"(layers\.[0-9]+\.)");
  int copies = 0;
  for (const auto& [name, copy] : ref_["copies_of_layer0"].items()) {
    const std::string first =
        std::regex_replace(name, index, "layers.0.", std::regex_constants::format_first_only);
    const at::Tensor* a = dicts_[0].find(name);
    const at::Tensor* b = dicts_[0].find(first);
    ASSERT_NE(a, nullptr) << name;
    ASSERT_NE(b, nullptr) << first;
    const bool equal = a->sizes() == b->sizes() && at::equal(*a, *b);
    EXPECT_EQ(equal, copy.get<bool>()) << name << " vs " << first;
    copies += copy.get<bool>() ? 1 : 0;
  }
  EXPECT_GT(copies, 40);
}

// Catches per-layer class and pose heads drawn independently: the authors' are deep copies of
// one head (their statistics agree exactly across layers), and decoder.pose_embed is the same
// modules as pose_embed.
TEST_F(Initialisation, PerLayerHeadsAreCopiesAndDecoderPoseEmbedAliases) {
  const auto& dict = dicts_[0];
  for (int l = 1; l < config_.num_decoder_layers; ++l) {
    for (const std::string& rest : {"layers.0.weight", "layers.0.bias", "layers.1.weight"}) {
      const std::string a = "pose_embed." + std::to_string(l) + "." + rest;
      const std::string b = "pose_embed.0." + rest;
      EXPECT_EQ(ref_["tensors"][a]["std"], ref_["tensors"][b]["std"]) << a;
      EXPECT_TRUE(at::equal(*dict.find(a), *dict.find(b))) << a;
      EXPECT_NE(dict.find(a)->data_ptr(), dict.find(b)->data_ptr())
          << a << " is a copy, not an alias";
    }
    const std::string c = "class_embed." + std::to_string(l) + ".weight";
    EXPECT_TRUE(at::equal(*dict.find(c), *dict.find("class_embed.0.weight"))) << c;
  }
  for (const auto& [name, t] : dict.entries) {
    if (name.rfind("decoder.pose_embed.", 0) != 0) continue;
    const at::Tensor* same = dict.find(name.substr(8));
    ASSERT_NE(same, nullptr) << name;
    EXPECT_EQ(t.data_ptr(), same->data_ptr()) << name;
  }
}

// Catches an initialisation that is not reproducible from its seed, or ignores it.
TEST_F(Initialisation, SeedReproduces) {
  auto again = initialized_state_dict(config_, kSeeds[0], false);
  ASSERT_TRUE(again.ok());
  const std::string name = "decoder.layers.0.linear1.weight";
  EXPECT_TRUE(at::equal(*again->find(name), *dicts_[0].find(name)));
  EXPECT_FALSE(at::equal(*dicts_[1].find(name), *dicts_[0].find(name)));
}

// Catches the variant the fixture does not cover: without per-layer refinement the authors share
// one head across layers and start the pose head's z logit at -2.
TEST(InitialisationVariants, WithoutPoseRefineHeadsAreSharedAndZStartsAtMinusTwo) {
  if (test::fixture_dir().empty()) GTEST_SKIP() << "fixtures/mvp/r18-3view not found";
  auto cfg = load_official_config(test::fixture("model_config.yaml"));
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  cfg->with_pose_refine = false;
  cfg->nhead = 4;
  auto dict = initialized_state_dict(*cfg, 7, false);
  ASSERT_TRUE(dict.ok()) << dict.error().message;
  EXPECT_EQ(dict->find("pose_embed.1.layers.0.weight")->data_ptr(),
            dict->find("pose_embed.0.layers.0.weight")->data_ptr());
  auto bias = *dict->find("pose_embed.0.layers.2.bias");
  EXPECT_EQ(bias[0].item<float>(), 0.0f);
  EXPECT_EQ(bias[2].item<float>(), -2.0f);
  // Four heads: directions 0, 90, 180, 270 degrees, points at distance 1..4.
  auto grid = dict->find("decoder.layers.0.proj_attn.sampling_offsets.bias")->view({4, 1, 4, 2});
  EXPECT_FLOAT_EQ(grid[0][0][3][0].item<float>(), 4.0f);
  EXPECT_FLOAT_EQ(grid[1][0][1][1].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(grid[2][0][0][0].item<float>(), -1.0f);
}

}  // namespace
}  // namespace mvpd::inference
