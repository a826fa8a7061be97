// The plain-text model description the inference-only build reads (inference/model/model_text):
// exact round trips of every field, and one located sentence for each kind of bad file.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "mvpd/inference/model/model_text.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::inference {
namespace {

// A config where every field differs from ModelConfig's defaults.
ModelConfig unusual_config() {
  ModelConfig c;
  c.num_views = 3;
  c.color_rgb = true;
  c.image_width = 320;
  c.image_height = 192;
  c.backbone_num_joints = 15;
  c.resnet_layers = 18;
  c.deconv_with_bias = true;
  c.deconv_filters = {128, 128, 128};
  c.deconv_kernels = {4, 3, 2};
  c.final_conv_kernel = 3;
  c.space_size = {8000.0, 7999.9999999999991, 2000.1};
  c.space_center = {0.1, -500.0, 1.0 / 3.0};
  c.d_model = 128;
  c.nhead = 4;
  c.dim_feedforward = 512;
  c.activation = "gelu";
  c.dec_n_points = 2;
  c.num_decoder_layers = 3;
  c.num_instance = 7;
  c.num_keypoints = 14;
  c.with_pose_refine = false;
  c.pred_class_fuse = "feat_max_pool";
  c.fuse_view_feats = "mean";
  c.query_embed_type = "per_joint";
  c.projattn_posembed_mode = "use_rayconv";
  c.pose_embed_layer = 2;
  c.use_feat_level = {0, 1, 2};
  c.query_adaptation = false;
  c.inference_conf_thr = {0.1, 0.35};
  c.convert_joint_format_indices = std::vector<int>{13, 12, 11};
  return c;
}

void expect_same(const ModelConfig& a, const ModelConfig& b) {
  EXPECT_EQ(a.num_views, b.num_views);
  EXPECT_EQ(a.color_rgb, b.color_rgb);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.image_height, b.image_height);
  EXPECT_EQ(a.backbone_num_joints, b.backbone_num_joints);
  EXPECT_EQ(a.resnet_layers, b.resnet_layers);
  EXPECT_EQ(a.deconv_with_bias, b.deconv_with_bias);
  EXPECT_EQ(a.deconv_filters, b.deconv_filters);
  EXPECT_EQ(a.deconv_kernels, b.deconv_kernels);
  EXPECT_EQ(a.final_conv_kernel, b.final_conv_kernel);
  EXPECT_EQ(a.space_size, b.space_size);  // exact: 17 significant digits
  EXPECT_EQ(a.space_center, b.space_center);
  EXPECT_EQ(a.d_model, b.d_model);
  EXPECT_EQ(a.nhead, b.nhead);
  EXPECT_EQ(a.dim_feedforward, b.dim_feedforward);
  EXPECT_EQ(a.activation, b.activation);
  EXPECT_EQ(a.num_feature_levels, b.num_feature_levels);
  EXPECT_EQ(a.dec_n_points, b.dec_n_points);
  EXPECT_EQ(a.num_decoder_layers, b.num_decoder_layers);
  EXPECT_EQ(a.num_instance, b.num_instance);
  EXPECT_EQ(a.num_keypoints, b.num_keypoints);
  EXPECT_EQ(a.with_pose_refine, b.with_pose_refine);
  EXPECT_EQ(a.pred_class_fuse, b.pred_class_fuse);
  EXPECT_EQ(a.fuse_view_feats, b.fuse_view_feats);
  EXPECT_EQ(a.query_embed_type, b.query_embed_type);
  EXPECT_EQ(a.projattn_posembed_mode, b.projattn_posembed_mode);
  EXPECT_EQ(a.pose_embed_layer, b.pose_embed_layer);
  EXPECT_EQ(a.use_feat_level, b.use_feat_level);
  EXPECT_EQ(a.query_adaptation, b.query_adaptation);
  EXPECT_EQ(a.inference_conf_thr, b.inference_conf_thr);
  EXPECT_EQ(a.convert_joint_format_indices, b.convert_joint_format_indices);
}

// Catches a field that is written but not read back (or read into another member), and doubles
// that lose bits on the way (the GPU machine would run a different model than the CPU side).
TEST(ModelText, EveryFieldRoundTripsExactly) {
  const ModelConfig c = unusual_config();
  ASSERT_TRUE(c.validate().ok()) << c.validate().error().message;
  auto back = parse_model_text(format_model_text(c, "unit test"), "mem");
  ASSERT_TRUE(back.ok()) << back.error().message;
  expect_same(c, back.value());
}

// Catches the authors' released config changing on its way to the inference-only build.
TEST(ModelText, ReleasedConfigRoundTrips) {
  auto cfg = load_official_config(std::string(MVPD_SOURCE_DIR) +
                                  "/tests/inference/data/best_model_config.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  const std::string text = format_model_text(cfg.value());
  auto back = parse_model_text(text, "released.model");
  ASSERT_TRUE(back.ok()) << back.error().message;
  expect_same(cfg.value(), back.value());
  EXPECT_FALSE(back->convert_joint_format_indices.has_value());
  EXPECT_EQ(format_model_text(back.value()), text);
}

struct BadText {
  const char* what;
  std::string text;
  std::string message;  // expected substring
};

class ModelTextErrors : public ::testing::TestWithParam<BadText> {};

// Catches a bad file being accepted, or rejected without naming the file, the line and the key.
TEST_P(ModelTextErrors, NamesFileLineAndKey) {
  const BadText& bad = GetParam();
  auto r = parse_model_text(bad.text, "m.model");
  ASSERT_FALSE(r.ok()) << bad.what;
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(r.error().message.find(bad.message), std::string::npos)
      << bad.what << ": " << r.error().message;
}

std::string valid_text() {
  return format_model_text(unusual_config());
}

std::string replace_line(const std::string& key, const std::string& line) {
  std::string t = valid_text();
  const auto at = t.find("\n" + key + " ");
  const auto end = t.find('\n', at + 1);
  return t.substr(0, at + 1) + line + t.substr(end);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ModelTextErrors,
    ::testing::Values(
        BadText{"empty", "", "m.model:0: empty model description"},
        BadText{"yaml", "DATASET:\n  CAMERA_NUM: 5\n", "m.model:1: not an mvpd model description"},
        BadText{"version", "mvpd-model 2\n", "m.model:1: model description version 2"},
        BadText{"unknown key", valid_text() + "num_vews 5\n", "unknown key 'num_vews'"},
        BadText{"twice", valid_text() + "nhead 4\n", "nhead is given twice"},
        BadText{"not an int", replace_line("num_views", "num_views five"),
                ":3: num_views must be one integer, not 'five'"},
        BadText{"bool", replace_line("color_rgb", "color_rgb true"), "color_rgb must be 0 or 1"},
        BadText{"triple", replace_line("space_size", "space_size 1 2"),
                "space_size must be three numbers"},
        BadText{"missing", "mvpd-model 1\nnum_views 5\n", "missing keys: color_rgb, image_width"},
        BadText{"invalid", replace_line("resnet_layers", "resnet_layers 19"),
                "m.model: model config: POSE_RESNET.NUM_LAYERS must be 18"}));

// Catches an unbounded read of a file that is not a model description, and a missing file
// reported as anything but kNotFound.
TEST(ModelText, LoadBoundsTheFileAndNamesMissingOnes) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("mvpd_model_text_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto missing = load_model_text((dir / "absent.model").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  const auto big = (dir / "big.model").string();
  std::ofstream(big) << std::string(70 * 1024, '#');
  auto large = load_model_text(big);
  ASSERT_FALSE(large.ok());
  EXPECT_NE(large.error().message.find("larger than 64 KiB"), std::string::npos);
  const auto good = (dir / "good.model").string();
  std::ofstream(good) << valid_text();
  auto ok = load_model_text(good);
  EXPECT_TRUE(ok.ok()) << (ok.ok() ? "" : ok.error().message);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mvpd::inference
