#include "fixture.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>

namespace mvpd::inference::test {

std::string fixture_dir() {
  const std::string dir = std::string(MVPD_SHARED_DIR) + "/fixtures/mvp/r18-3view";
  return std::filesystem::exists(dir + "/expected.pt") ? dir : "";
}

std::string fixture(const std::string& name) { return fixture_dir() + "/" + name; }

TensorDict read_fixture(const std::string& name) {
  auto dict = read_tensor_file(fixture(name));
  EXPECT_TRUE(dict.ok()) << (dict.ok() ? "" : dict.error().message);
  return dict.ok() ? std::move(dict).value() : TensorDict{};
}

at::Tensor get(const TensorDict& dict, const std::string& key) {
  const at::Tensor* t = dict.find(key);
  EXPECT_NE(t, nullptr) << "fixture entry " << key << " missing";
  return t ? *t : at::Tensor();
}

std::vector<ViewInput> views_from_inputs(const TensorDict& inputs) {
  auto R = get(inputs, "camera.R").to(at::kDouble).contiguous();
  auto T = get(inputs, "camera.T").to(at::kDouble).contiguous();
  auto k = get(inputs, "camera.k").to(at::kDouble).contiguous();
  auto p = get(inputs, "camera.p").to(at::kDouble).contiguous();
  auto fx = get(inputs, "camera.fx").to(at::kDouble), fy = get(inputs, "camera.fy").to(at::kDouble);
  auto cx = get(inputs, "camera.cx").to(at::kDouble), cy = get(inputs, "camera.cy").to(at::kDouble);
  auto center = get(inputs, "center").to(at::kDouble);
  auto affine = get(inputs, "affine_trans").to(at::kDouble);
  std::vector<ViewInput> views(R.size(0));
  for (int64_t v = 0; v < R.size(0); ++v) {
    auto& cam = views[v].camera;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) cam.R[r][c] = R[v][r][c].item<double>();
      cam.T[r] = T[v][r][0].item<double>();
      cam.k[r] = k[v][r][0].item<double>();
    }
    cam.p = {p[v][0][0].item<double>(), p[v][1][0].item<double>()};
    cam.fx = fx[v].item<double>();
    cam.fy = fy[v].item<double>();
    cam.cx = cx[v].item<double>();
    cam.cy = cy[v].item<double>();
    cam.width = static_cast<int>(center[v][0].item<double>() * 2);
    cam.height = static_cast<int>(center[v][1].item<double>() * 2);
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c) views[v].affine[r * 3 + c] = affine[v][r][c].item<double>();
  }
  return views;
}

double max_abs_diff(const at::Tensor& a, const at::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  if (a.sizes() != b.sizes()) return 1e30;
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
}

}  // namespace mvpd::inference::test
