// Preprocessing: the official crop geometry, the exact OpenCV path and the device tensor-op
// path, against the fixture's network input tensor and against cv::warpAffine itself.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "fixture.hpp"
#include "mvpd/inference/core/preprocess.hpp"
#include "mvpd/inference/image.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::inference {
namespace {

at::Tensor mat_to_tensor(const cv::Mat& m) {
  return at::from_blob(m.data, {m.rows, m.cols, m.channels()}, at::kByte).clone();
}

// Catches a crop matrix that differs from the official get_scale/get_affine_transform
// (float32 points, getAffineTransform's LU solve) in any bit.
TEST(Preprocess, OfficialAffineEqualsFixtureMeta) {
  MVPD_REQUIRE_FIXTURE();
  auto inputs = test::read_fixture("inputs.pt");
  auto trans = test::get(inputs, "affine_trans");
  auto scale = test::get(inputs, "scale");
  const auto s = official_scale(640, 360, 320, 192);
  EXPECT_EQ(s[0], scale[0][0].item<float>());
  EXPECT_EQ(s[1], scale[0][1].item<float>());
  const auto a = official_affine(640, 360, 320, 192);
  for (int v = 0; v < trans.size(0); ++v)
    for (int i = 0; i < 6; ++i) EXPECT_EQ(a[i], trans[v][i / 3][i % 3].item<double>()) << i;
}

// Catches a solver or point construction that differs from cv::getAffineTransform for the raw
// and network sizes users have (the fixture alone exercises one pair).
TEST(Preprocess, AffineSolverMatchesOpenCv) {
  for (int w : {320, 640, 641, 1920}) {
    for (int h : {180, 360, 1080, 1081}) {
      for (auto [nw, nh] : {std::pair{320, 192}, {960, 512}, {800, 608}, {256, 256}}) {
        const auto scale = official_scale(w, h, nw, nh);
        const float sw = scale[0] * 200.0f, sh = scale[1] * 200.0f;
        const double cx = w / 2.0, cy = h / 2.0;
        cv::Point2f src[3], dst[3];
        src[0] = {static_cast<float>(cx), static_cast<float>(cy)};
        dst[0] = {nw * 0.5f, nh * 0.5f};
        if (sw >= sh) {
          src[1] = {static_cast<float>(cx), static_cast<float>(cy + sw * -0.5f)};
          dst[1] = {nw * 0.5f, nh * 0.5f + nw * -0.5f};
        } else {
          src[1] = {static_cast<float>(cx + sh * -0.5f), static_cast<float>(cy)};
          dst[1] = {nw * 0.5f + nh * -0.5f, nh * 0.5f};
        }
        for (auto* p : {src, dst}) {
          const cv::Point2f d = p[0] - p[1];
          p[2] = {p[1].x - d.y, p[1].y + d.x};
        }
        cv::Mat ref = cv::getAffineTransform(src, dst);
        const auto a = official_affine(w, h, nw, nh);
        // Debian's OpenCV solves the 6x6 system with another elimination order than the
        // authors' pip cv2 (whose result the fixture pins exactly, see the test above): the
        // two agree to the last bits of double precision.
        for (int i = 0; i < 6; ++i)
          EXPECT_NEAR(a[i], ref.at<double>(i / 3, i % 3), 1e-12 * (1 + std::abs(a[i])))
              << w << "x" << h << " -> " << nw << "x" << nh;
      }
    }
  }
}

// Catches any deviation of either preprocessing path from the official network input (PNG
// decode, BGR->RGB, warpAffine fixed point, /255, mean/std): both must be bit-exact.
TEST(Preprocess, BothPathsReproduceFixtureViewsExactly) {
  MVPD_REQUIRE_FIXTURE();
  auto cfg = load_official_config(test::fixture("model_config.yaml"));
  ASSERT_TRUE(cfg.ok());
  auto views = test::get(test::read_fixture("inputs.pt"), "views");
  for (int v = 0; v < views.size(0); ++v) {
    auto img = load_image(test::fixture("images/view_" + std::to_string(v) + ".png"));
    ASSERT_TRUE(img.ok()) << img.error().message;
    const auto affine = official_affine(img->cols, img->rows, cfg->image_width, cfg->image_height);
    const cv::Mat original = img->clone();
    cv::Mat crop =
        crop_exact(img.value(), affine, cfg->image_width, cfg->image_height, cfg->color_rgb);
    auto exact = normalize_image(mat_to_tensor(crop), false);
    EXPECT_EQ(test::max_abs_diff(exact, views[v]), 0.0) << "OpenCV path, view " << v;
    EXPECT_EQ(cv::norm(original, img.value(), cv::NORM_INF), 0.0) << "crop_exact changed its input";

    auto device_crop = warp_affine_linear_u8(mat_to_tensor(img.value()), affine, cfg->image_width,
                                             cfg->image_height);
    auto device = normalize_image(device_crop, cfg->color_rgb);
    EXPECT_EQ(test::max_abs_diff(device, views[v]), 0.0) << "tensor path, view " << v;
  }
}

// Catches the Pipeline's fused host path (BGR warp into a reused crop, then one pass for the
// channel swap, HWC->CHW, /255 and mean/std) deviating from the official network input by even
// one bit, and a reused crop buffer carrying anything over from the previous view.
TEST(Preprocess, FusedHostPathReproducesFixtureViewsExactly) {
  MVPD_REQUIRE_FIXTURE();
  auto cfg = load_official_config(test::fixture("model_config.yaml"));
  ASSERT_TRUE(cfg.ok());
  auto views = test::get(test::read_fixture("inputs.pt"), "views");
  const InputNormalizer normalize;
  cv::Mat crop;  // reused across views, as the Pipeline does
  auto input = at::empty({views.size(0), 3, cfg->image_height, cfg->image_width}, at::kFloat);
  for (int v = 0; v < views.size(0); ++v) {
    auto img = load_image(test::fixture("images/view_" + std::to_string(v) + ".png"));
    ASSERT_TRUE(img.ok()) << img.error().message;
    const cv::Mat original = img->clone();
    const auto affine = official_affine(img->cols, img->rows, cfg->image_width, cfg->image_height);
    warp_crop(img.value(), affine, cfg->image_width, cfg->image_height, crop);
    normalize(crop.data, crop.cols, crop.rows, crop.step[0], cfg->color_rgb,
              input[v].data_ptr<float>());
    EXPECT_EQ(test::max_abs_diff(input[v], views[v]), 0.0) << "fused path, view " << v;
    EXPECT_EQ(cv::norm(original, img.value(), cv::NORM_INF), 0.0) << "warp_crop changed its input";
  }
}

// Catches the swap or the table disagreeing with normalize_image for some byte value or for the
// no-swap (COLOR_RGB false) case, over random crops with a row stride wider than the row.
TEST(Preprocess, InputNormalizerEqualsNormalizeImage) {
  const InputNormalizer normalize;
  cv::Mat wide(37, 64, CV_8UC3);
  cv::randu(wide, 0, 256);
  const cv::Mat crop = wide(cv::Rect(3, 0, 41, 37));  // not continuous
  for (bool swap : {false, true}) {
    auto out = at::empty({3, crop.rows, crop.cols}, at::kFloat);
    normalize(crop.data, crop.cols, crop.rows, crop.step[0], swap, out.data_ptr<float>());
    auto reference = normalize_image(mat_to_tensor(crop.clone()), swap);
    EXPECT_EQ(test::max_abs_diff(out, reference), 0.0) << "swap " << swap;
  }
}

struct WarpCase {
  const char* name;
  int src_w, src_h, dst_w, dst_h;
  double angle_deg, scale;
};

class WarpMatchesOpenCv : public ::testing::TestWithParam<WarpCase> {};

// Catches rounding differences of the tensor-op warp against cv::warpAffine (INTER_LINEAR,
// constant border) for rotations, up/down-scaling and crops reaching past the border.
TEST_P(WarpMatchesOpenCv, ByteExact) {
  const auto c = GetParam();
  std::mt19937 rng(c.src_w * 31 + c.dst_h);
  cv::Mat src(c.src_h, c.src_w, CV_8UC3);
  std::uniform_int_distribution<int> px(0, 255);
  for (int i = 0; i < src.rows * src.cols * 3; ++i) src.data[i] = static_cast<uint8_t>(px(rng));
  cv::Mat m = cv::getRotationMatrix2D({c.src_w / 2.0f, c.src_h / 2.0f}, c.angle_deg, c.scale);
  m.at<double>(0, 2) += (c.dst_w - c.src_w) / 2.0;
  m.at<double>(1, 2) += (c.dst_h - c.src_h) / 2.0;
  Affine2x3 a;
  for (int i = 0; i < 6; ++i) a[i] = m.at<double>(i / 3, i % 3);
  cv::Mat ref;
  cv::warpAffine(src, ref, m, {c.dst_w, c.dst_h}, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  auto ours = warp_affine_linear_u8(mat_to_tensor(src), a, c.dst_w, c.dst_h);
  auto diff = (ours.to(at::kInt) - mat_to_tensor(ref).to(at::kInt)).abs();
  EXPECT_EQ(diff.max().item<int>(), 0) << "pixels differing: " << (diff > 0).sum().item<int64_t>();
}

INSTANTIATE_TEST_SUITE_P(Cases, WarpMatchesOpenCv,
                         ::testing::Values(WarpCase{"half", 640, 360, 320, 192, 0, 0.5},
                                           WarpCase{"upscale", 200, 150, 320, 240, 0, 1.7},
                                           WarpCase{"rotate", 300, 200, 300, 200, 17.5, 1.0},
                                           WarpCase{"odd_sizes", 257, 129, 160, 96, -33, 0.61},
                                           WarpCase{"past_border", 128, 128, 256, 256, 90, 2.3}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace mvpd::inference
