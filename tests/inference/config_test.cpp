// Official MvP config YAML reader: values the network depends on, defaults of the authors'
// config.py, and one-sentence errors naming file, line and key.
#include <gtest/gtest.h>

#include "fixture.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::inference {
namespace {

// Catches misread keys of the released model's config (view count, image size, backbone,
// layers, embedding and fusion modes) and wrong defaults for keys it omits.
TEST(OfficialConfig, ReadsReleasedFiveViewConfig) {
  auto cfg = load_official_config(std::string(MVPD_SOURCE_DIR) +
                                  "/tests/inference/data/best_model_config.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  EXPECT_EQ(cfg->num_views, 5);
  EXPECT_EQ(cfg->image_width, 960);
  EXPECT_EQ(cfg->image_height, 512);
  EXPECT_EQ(cfg->resnet_layers, 50);
  EXPECT_EQ(cfg->num_decoder_layers, 6);
  EXPECT_TRUE(cfg->color_rgb);
  EXPECT_EQ(cfg->projattn_posembed_mode, "use_rayconv");
  EXPECT_EQ(cfg->fuse_view_feats, "cat_proj");
  EXPECT_EQ(cfg->space_center[1], -500.0);
  // Omitted in the file: config.py defaults.
  EXPECT_EQ(cfg->use_feat_level, (std::vector<int>{0, 1, 2}));
  EXPECT_TRUE(cfg->query_adaptation);
  EXPECT_EQ(cfg->pose_embed_layer, 3);
  EXPECT_DOUBLE_EQ(cfg->default_threshold(), 0.1);
  EXPECT_FALSE(cfg->convert_joint_format_indices.has_value());
}

// Catches the Shelf/Campus joint conversion and flow-style lists being ignored.
TEST(OfficialConfig, ShelfJointConversionAndFlowLists) {
  auto cfg = parse_official_config(
      "DATASET: {CAMERA_NUM: 5}\n"
      "DECODER:\n"
      "  projattn_posembed_mode: use_rayconv\n"
      "  inference_conf_thr: [0.0,]\n"
      "  convert_joint_format_indices: [14, 13, 12, 6, 7, 8, 11, 10, 9, 3, 4, 5, 0, 1]\n",
      "shelf.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  EXPECT_EQ(cfg->output_joints(), 14);
  EXPECT_EQ(cfg->convert_joint_format_indices->front(), 14);
  EXPECT_DOUBLE_EQ(cfg->default_threshold(), 0.0);
}

struct BadConfig {
  const char* name;
  const char* yaml;
  const char* expected_fragment;
};

class OfficialConfigErrors : public ::testing::TestWithParam<BadConfig> {};

// Catches bad input slipping through (or crashing) instead of one sentence with file:line.
TEST_P(OfficialConfigErrors, OneSentenceNamingThePlace) {
  auto cfg = parse_official_config(GetParam().yaml, "cfg.yaml");
  ASSERT_FALSE(cfg.ok());
  EXPECT_EQ(cfg.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(cfg.error().message.find(GetParam().expected_fragment), std::string::npos)
      << cfg.error().message;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, OfficialConfigErrors,
    ::testing::Values(
        BadConfig{"wrong_type", "DECODER: {nhead: eight, projattn_posembed_mode: use_rayconv}\n",
                  "cfg.yaml:1:"},
        BadConfig{"unknown_key", "DECODER:\n  nheads: 8\n",
                  "cfg.yaml:2:3: unknown key DECODER.nheads (did you mean 'nhead'?)"},
        BadConfig{"unknown_section", "NETWRK: {}\n",
                  "unknown section 'NETWRK' (did you mean 'NETWORK'?)"},
        BadConfig{"image_size", "NETWORK: {IMAGE_SIZE: [1, 2, 3]}\n",
                  "NETWORK.IMAGE_SIZE must be [width, height]"},
        BadConfig{"resnet_depth",
                  "POSE_RESNET: {NUM_LAYERS: 42}\nDECODER: {projattn_posembed_mode: use_rayconv}\n",
                  "POSE_RESNET.NUM_LAYERS must be 18, 34, 50, 101 or 152"},
        BadConfig{"feature_levels",
                  "DECODER: {num_feature_levels: 3, projattn_posembed_mode: use_rayconv}\n",
                  "DECODER.num_feature_levels must be 1"},
        BadConfig{"posembed_mode", "DECODER: {projattn_posembed_mode: no_use}\n",
                  "projattn_posembed_mode"},
        BadConfig{"broken_yaml", "DECODER: [1, 2\n", "not valid YAML"},
        BadConfig{"not_a_mapping", "- just\n- a list\n", "not an MvP config"}),
    [](const auto& info) { return std::string(info.param.name); });

// Catches a missing config file reported as bad input or an internal error instead of kNotFound.
TEST(OfficialConfig, MissingFileIsNotFound) {
  auto cfg = load_official_config("/nonexistent/cfg.yaml");
  ASSERT_FALSE(cfg.ok());
  EXPECT_EQ(cfg.error().code, ErrorCode::kNotFound);
}

}  // namespace
}  // namespace mvpd::inference
