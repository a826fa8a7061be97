// Checkpoint reader: official zip state dicts (fp32, fp16, wrapped), the fixture tensor dicts,
// and the errors users see for files that are not what the model needs.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fixture.hpp"
#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::inference {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir_path() {
  return fs::temp_directory_path() / ("mvpd_inference_test_" + std::to_string(::getpid()));
}

fs::path temp_dir() {
  auto dir = temp_dir_path();
  fs::create_directories(dir);
  return dir;
}

// Removes this process's scratch folder when its tests end: the checkpoint variants written
// there are ~120 MB per process, and /tmp filled up with them run after run.
class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(temp_dir_path(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kScratchCleanup =
    ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

// Writes `python` (run by /usr/bin/python3 with torch) and returns its exit status; used to
// produce checkpoint variants exactly as torch.save writes them.
int run_python(const std::string& script) {
  const auto path = temp_dir() / "make.py";
  std::ofstream(path) << script;
  return std::system(("/usr/bin/python3 " + path.string() + " >/dev/null 2>&1").c_str());
}

bool have_python_torch() {
  static const bool ok = std::system("/usr/bin/python3 -c 'import torch' >/dev/null 2>&1") == 0;
  return ok;
}

ModelConfig fixture_config() {
  auto cfg = load_official_config(test::fixture("model_config.yaml"));
  EXPECT_TRUE(cfg.ok()) << (cfg.ok() ? "" : cfg.error().message);
  return cfg.ok() ? cfg.value() : ModelConfig{};
}

// Catches a reader that loses entries, reorders them, or breaks the storage sharing of the
// decoder.pose_embed aliases; and a layout that disagrees with the official model.
TEST(Checkpoint, ReadsOfficialFixtureStateDict) {
  MVPD_REQUIRE_FIXTURE();
  auto dict = read_tensor_file(test::fixture("model.pth.tar"));
  ASSERT_TRUE(dict.ok()) << dict.error().message;
  const auto layout = official_state_dict_layout(fixture_config());
  ASSERT_EQ(dict->entries.size(), layout.size());
  for (std::size_t i = 0; i < layout.size(); ++i) EXPECT_EQ(dict->entries[i].first, layout[i].name);
  const at::Tensor* a = dict->find("decoder.pose_embed.0.layers.0.weight");
  const at::Tensor* b = dict->find("pose_embed.0.layers.0.weight");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->data_ptr(), b->data_ptr());
  EXPECT_EQ(dict->find("backbone.bn1.num_batches_tracked")->scalar_type(), at::kLong);
  EXPECT_TRUE(validate_state_dict(dict.value(), fixture_config(), "model.pth.tar").ok());
}

// Catches a layout (names, order, shapes) that differs from the released 5-view ResNet-50
// model: official-keys-5view.tsv lists every entry torch.save writes for it.
TEST(Checkpoint, LayoutMatchesOfficialFiveViewKeys) {
  const std::string tsv = std::string(MVPD_SHARED_DIR) + "/fixtures/mvp/official-keys-5view.tsv";
  std::ifstream in(tsv);
  if (!in) GTEST_SKIP() << tsv << " not found";
  auto cfg = load_official_config(std::string(MVPD_SOURCE_DIR) +
                                  "/tests/inference/data/best_model_config.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  const auto layout = official_state_dict_layout(cfg.value());
  std::string line;
  std::size_t i = 0;
  long long unique_elements = 0;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string name, shape, dtype;
    std::getline(fields, name, '\t');
    std::getline(fields, shape, '\t');
    std::getline(fields, dtype, '\t');
    ASSERT_LT(i, layout.size()) << "layout too short at " << name;
    EXPECT_EQ(layout[i].name, name) << "entry " << i;
    std::string ours;
    for (std::size_t k = 0; k < layout[i].shape.size(); ++k)
      ours += (k ? "," : "") + std::to_string(layout[i].shape[k]);
    EXPECT_EQ(ours, shape) << name;
    EXPECT_EQ(layout[i].integer, dtype == "int64") << name;
    ++i;
  }
  EXPECT_EQ(i, layout.size());
  EXPECT_EQ(i, 575u);
  // The README's count of unique parameter elements (nn.Parameters only, aliases counted once).
  for (const auto& spec : layout) {
    if (spec.name.rfind("decoder.pose_embed.", 0) == 0 || spec.integer ||
        spec.name.find(".running_") != std::string::npos || spec.name == "criterion.empty_weight")
      continue;
    long long n = 1;
    for (long d : spec.shape) n *= d;
    unique_elements += n;
  }
  EXPECT_EQ(unique_elements, 43446704);
}

// Catches fp16 files loading wrong or being rejected, and the 'state_dict' wrapper and
// DataParallel 'module.' prefix not being unwrapped.
TEST(Checkpoint, AcceptsHalfPrecisionAndWrappedDicts) {
  MVPD_REQUIRE_FIXTURE();
  if (!have_python_torch()) GTEST_SKIP() << "/usr/bin/python3 with torch not available";
  const auto dir = temp_dir();
  const std::string src = test::fixture("model.pth.tar");
  ASSERT_EQ(
      run_python("import torch\n"
                 "sd = torch.load('" +
                 src +
                 "')\n"
                 "half = {k: (v.half() if v.is_floating_point() else v) for k, v in sd.items()}\n"
                 "torch.save(half, '" +
                 (dir / "half.pth").string() +
                 "')\n"
                 "torch.save({'epoch': 3, 'state_dict': {'module.' + k: v for k, v in sd.items()},"
                 " 'precision': 0.5, 'names': ['a', ('b', None)]}, '" +
                 (dir / "wrapped.pth").string() + "')\n"),
      0);
  auto full = read_tensor_file(src);
  auto half = read_tensor_file((dir / "half.pth").string());
  auto wrapped = read_tensor_file((dir / "wrapped.pth").string());
  ASSERT_TRUE(full.ok() && half.ok() && wrapped.ok())
      << (half.ok() ? "" : half.error().message) << (wrapped.ok() ? "" : wrapped.error().message);
  const auto& w = *full->find("decoder.layers.0.linear1.weight");
  EXPECT_EQ(half->find("decoder.layers.0.linear1.weight")->scalar_type(), at::kHalf);
  EXPECT_TRUE(
      at::allclose(half->find("decoder.layers.0.linear1.weight")->to(at::kFloat), w, 1e-3, 1e-3));
  EXPECT_TRUE(at::equal(*wrapped->find("decoder.layers.0.linear1.weight"), w));
  EXPECT_TRUE(validate_state_dict(half.value(), fixture_config(), "half.pth").ok());
  EXPECT_TRUE(validate_state_dict(wrapped.value(), fixture_config(), "wrapped.pth").ok());
}

// Catches silent acceptance of a checkpoint for another model: the error must name the
// missing, unexpected and mis-shaped entries.
TEST(Checkpoint, MismatchNamesTheEntries) {
  MVPD_REQUIRE_FIXTURE();
  auto dict = read_tensor_file(test::fixture("model.pth.tar"));
  ASSERT_TRUE(dict.ok());
  auto& e = dict->entries;
  e.erase(std::remove_if(e.begin(), e.end(),
                         [](const auto& kv) { return kv.first == "reference_points.bias"; }),
          e.end());
  e.emplace_back("extra.weight", at::zeros({2}));
  for (auto& kv : e)
    if (kv.first == "decoder.layers.1.linear1.weight") kv.second = at::zeros({7, 256});
  auto status = validate_state_dict(dict.value(), fixture_config(), "x.pth");
  ASSERT_FALSE(status.ok());
  const std::string& m = status.error().message;
  EXPECT_NE(m.find("x.pth"), std::string::npos) << m;
  EXPECT_NE(m.find("missing: reference_points.bias"), std::string::npos) << m;
  EXPECT_NE(m.find("unexpected: extra.weight"), std::string::npos) << m;
  EXPECT_NE(m.find("decoder.layers.1.linear1.weight [7,256] (model: [1024,256])"),
            std::string::npos)
      << m;

  // The same checkpoint against a config with another view count: reference_feats and
  // fuse_view_projction change shape.
  auto cfg = fixture_config();
  cfg.num_views = 5;
  auto original = read_tensor_file(test::fixture("model.pth.tar"));
  auto status5 = validate_state_dict(original.value(), cfg, "x.pth");
  ASSERT_FALSE(status5.ok());
  EXPECT_NE(status5.error().message.find("reference_feats.weight"), std::string::npos);
}

// Catches crashes or vague messages on files that are not zip checkpoints.
TEST(Checkpoint, BadFilesGiveOneClearSentence) {
  const auto dir = temp_dir();
  auto missing = read_tensor_file((dir / "nope.pth").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message.find("nope.pth"), std::string::npos);

  std::ofstream(dir / "legacy.pth", std::ios::binary) << "\x80\x02\x8a\x0alegacy-pickle";
  auto legacy = read_tensor_file((dir / "legacy.pth").string());
  ASSERT_FALSE(legacy.ok());
  EXPECT_NE(legacy.error().message.find("legacy"), std::string::npos) << legacy.error().message;

  std::ofstream(dir / "text.pth") << "hello world, not a checkpoint";
  auto text = read_tensor_file((dir / "text.pth").string());
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.error().message.find("not a torch.save zip archive"), std::string::npos);

  MVPD_REQUIRE_FIXTURE();
  // A truncated copy of a real checkpoint: the zip directory is gone.
  std::ifstream src(test::fixture("inputs.pt"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(src)), {});
  std::ofstream(dir / "truncated.pth", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  auto truncated = read_tensor_file((dir / "truncated.pth").string());
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.error().message.find("truncated.pth"), std::string::npos);
}

// Catches dtype handling of the fixtures' plain dicts (float64 camera data, bool masks).
TEST(Checkpoint, ReadsFixtureTensorDicts) {
  MVPD_REQUIRE_FIXTURE();
  auto inputs = test::read_fixture("inputs.pt");
  EXPECT_EQ(test::get(inputs, "views").sizes(), (std::vector<int64_t>{3, 3, 192, 320}));
  EXPECT_EQ(test::get(inputs, "camera.R").scalar_type(), at::kDouble);
  EXPECT_EQ(test::get(inputs, "scale").scalar_type(), at::kFloat);
  auto expected = test::read_fixture("expected.pt");
  EXPECT_EQ(test::get(expected, "layer_0_bounding").scalar_type(), at::kBool);
  EXPECT_EQ(test::get(expected, "decoder_hs").sizes(), (std::vector<int64_t>{3, 1, 150, 256}));
}

}  // namespace
}  // namespace mvpd::inference

namespace mvpd::inference {
namespace {

struct BadPickle {
  const char* name;
  const char* python_bytes;  // data.pkl content as a Python bytes expression
  const char* fragment;      // expected in the error message
};

class MalformedArchive : public ::testing::TestWithParam<BadPickle> {};

// Catches crashes, hangs or silent success of the pickle interpreter on hostile data.pkl
// content inside an otherwise valid torch.save archive.
TEST_P(MalformedArchive, RejectedWithAMessage) {
  if (!have_python_torch()) GTEST_SKIP() << "/usr/bin/python3 with torch not available";
  const auto path = temp_dir() / (std::string(GetParam().name) + ".pth");
  ASSERT_EQ(run_python(std::string("import zipfile\n"
                                   "with zipfile.ZipFile('") +
                       path.string() +
                       "', 'w') as z:\n"
                       "    z.writestr('archive/version', '3\\n')\n"
                       "    z.writestr('archive/data.pkl', " +
                       GetParam().python_bytes + ")\n"),
            0);
  auto r = read_tensor_file(path.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(path.string()), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(GetParam().fragment), std::string::npos) << r.error().message;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, MalformedArchive,
    ::testing::Values(
        BadPickle{"empty", "b''", "ends without STOP"},
        BadPickle{"truncated_string", "b'\\x80\\x02X\\xff\\xff\\x00\\x00ab'", "truncated"},
        BadPickle{"bad_opcode", "b'\\x80\\x02\\xfe.'", "unsupported pickle opcode 0xfe"},
        BadPickle{"underflow", "b'\\x80\\x02R.'", "stack underflow"},
        BadPickle{"memo", "b'\\x80\\x02h\\x07.'", "memo entry 7 missing"},
        BadPickle{"not_dict", "b'\\x80\\x02K\\x05.'", "not a dict of tensors"},
        BadPickle{"missing_storage",
                  "b'\\x80\\x02}X\\x01\\x00\\x00\\x00actorch._utils\\n_rebuild_tensor_v2\\n(("
                  "X\\x07\\x00\\x00\\x00storagectorch\\nFloatStorage\\nX\\x01\\x00\\x00\\x000X\\x03"
                  "\\x00\\x00\\x00cpuK\\x04tQK\\x00K\\x04\\x85K\\x01\\x85\\x89NtRs.'",
                  "storage record data/0 is missing"},
        BadPickle{"non_tensor", "b'\\x80\\x02}X\\x01\\x00\\x00\\x00aK\\x01s.'",
                  "entry 'a' is not a tensor"}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace mvpd::inference
