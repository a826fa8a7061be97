// The torch-free checkpoint index (inference/model/checkpoint_index.hpp) that `mvpctl config
// check` uses: it must see what the LibTorch reader sees (names, shapes, floating point) and
// refuse what the LibTorch reader refuses (CRC-32, layout), so the 2 s check is not a
// weaker check.
#include <ATen/ATen.h>
#include <caffe2/serialize/inline_container.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "fixture.hpp"
#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd/inference/model/checkpoint_index.hpp"
#include "mvpd/inference/model/official_config.hpp"
#include "mvpd_test/process.hpp"

namespace mvpd::inference {
namespace {

ModelConfig fixture_config() {
  auto cfg = load_official_config(test::fixture("model_config.yaml"));
  EXPECT_TRUE(cfg.ok()) << cfg.error().message;
  return cfg.value();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Catches the torch-free reader disagreeing with the LibTorch one on the official fixture (fp32
// state dict wrapped in a training checkpoint) and on our own fp16 writer's output: a tensor
// missed, a shape or dtype read wrongly, the wrapper or 'module.' prefix not handled alike.
TEST(CheckpointIndex, SeesWhatTheTorchReaderSees) {
  if (!can_verify_checkpoint_without_torch()) GTEST_SKIP() << "built without libzip";
  mvpd_test::TempDir dir;
  const ModelConfig config = fixture_config();
  auto full = read_tensor_file(test::fixture("model.pth.tar"));
  ASSERT_TRUE(full.ok()) << full.error().message;
  TensorDict half = full.value();
  for (auto& [name, t] : half.entries)
    if (t.is_floating_point()) t = t.to(at::kHalf);
  const std::string half_path = dir.file("half.pth");
  ASSERT_TRUE(write_tensor_file(half_path, half).ok());

  for (const std::string& path : {test::fixture("model.pth.tar"), half_path}) {
    auto torch_dict = read_tensor_file(path);
    ASSERT_TRUE(torch_dict.ok()) << torch_dict.error().message;
    auto n = verify_checkpoint_without_torch(path, config);
    ASSERT_TRUE(n.ok()) << n.error().message;
    EXPECT_EQ(*n, torch_dict->entries.size()) << path;
    // The index's own view, tensor by tensor, through the pickle of the same file.
    std::vector<TensorShape> shapes;
    for (const auto& [name, t] : torch_dict->entries)
      shapes.push_back({name, t.sizes().vec(), t.is_floating_point()});
    EXPECT_TRUE(match_state_dict_layout(shapes, config, path).ok()) << path;
  }
}

// Catches a flipped byte inside a tensor, or in data.pkl, passing the torch-free check (the
// original bug: 15 of 60 corrupted checkpoints loaded): the error names the member and the file.
TEST(CheckpointIndex, FlippedBytesAreFound) {
  if (!can_verify_checkpoint_without_torch()) GTEST_SKIP() << "built without libzip";
  mvpd_test::TempDir dir;
  const ModelConfig config = fixture_config();
  const std::string bytes = slurp(test::fixture("model.pth.tar"));
  ASSERT_GT(bytes.size(), 1000u);
  for (const std::size_t offset : {bytes.size() / 2, bytes.size() / 3}) {
    std::string mutated = bytes;
    mutated[offset] = static_cast<char>(mutated[offset] ^ 0x10);
    const std::string path = dir.file("flip-" + std::to_string(offset) + ".pth");
    std::ofstream(path, std::ios::binary) << mutated;
    auto torch_result = read_tensor_file(path);
    auto light = verify_checkpoint_without_torch(path, config);
    ASSERT_FALSE(light.ok()) << "flipped byte at " << offset << " passed";
    EXPECT_FALSE(torch_result.ok()) << "the LibTorch reader loaded what the index refused";
    EXPECT_EQ(light.error().code, ErrorCode::kInvalidInput) << light.error().message;
    EXPECT_NE(light.error().message.find(path), std::string::npos) << light.error().message;
  }
}

// Catches a layout mismatch (a checkpoint of another model) passing the torch-free check.
TEST(CheckpointIndex, WrongModelConfigIsRefused) {
  if (!can_verify_checkpoint_without_torch()) GTEST_SKIP() << "built without libzip";
  ModelConfig other = fixture_config();
  other.num_decoder_layers += 1;
  auto r = verify_checkpoint_without_torch(test::fixture("model.pth.tar"), other);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("does not match the model config"), std::string::npos)
      << r.error().message;
}

// Catches the parser reading past its input or trusting sizes from it: truncated pickles, a view
// past its storage, negative sizes. Each is one clear kInvalidInput, never a crash.
TEST(CheckpointIndex, MalformedPicklesAreErrors) {
  const std::string cases[] = {
      std::string(),                                        // empty
      std::string("\x80\x02}q"),                            // memo index missing
      std::string("\x80\x02K\x05."),                        // not a dict
      std::string("(((((((t"),                              // no STOP
      std::string("\x8d\xff\xff\xff\xff\xff\xff\xff\xff"),  // 2^64-byte string
  };
  // A million-deep nesting (recursive destruction overflowed the stack) and a list appended to
  // itself (a shared_ptr cycle: a leak under the asan preset).
  const std::string deep =
      std::string("\x80\x02") + std::string(1 << 20, ']') + std::string((1 << 20) - 1, 'a') + ".";
  const std::string cycle = std::string("\x80\x02]q") + '\0' + "h" + '\0' + "a.";
  for (const std::string& bad : std::vector<std::string>(std::begin(cases), std::end(cases))) {
    auto r = parse_state_dict_pickle(bad);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput) << r.error().message;
  }
  for (const std::string& bad : {deep, cycle}) {
    auto r = parse_state_dict_pickle(bad);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput) << r.error().message;
  }
}

// The same two pickles inside a real archive, through both readers (LibTorch's included): each
// is refused with one error. Catches the stack overflow and the leak in inference/core's
// interpreter (it had the torch-free one's recursive teardown).
TEST(CheckpointIndex, BothReadersSurviveDeepAndCyclicPickles) {
  mvpd_test::TempDir dir;
  const std::string deep =
      std::string("\x80\x02") + std::string(1 << 20, ']') + std::string((1 << 20) - 1, 'a') + ".";
  const std::string cycle = std::string("\x80\x02]q") + '\0' + "h" + '\0' + "a.";
  int k = 0;
  for (const std::string& pickle : {deep, cycle}) {
    const std::string path = dir.file("hostile" + std::to_string(k++) + ".pth");
    {
      caffe2::serialize::PyTorchStreamWriter writer(path);
      writer.writeRecord("data.pkl", pickle.data(), pickle.size());
      writer.writeEndOfFile();
    }
    auto torch_result = read_tensor_file(path);
    ASSERT_FALSE(torch_result.ok());
    EXPECT_EQ(torch_result.error().code, ErrorCode::kInvalidInput) << torch_result.error().message;
    if (can_verify_checkpoint_without_torch()) {
      auto light = verify_checkpoint_without_torch(path, fixture_config());
      ASSERT_FALSE(light.ok());
      EXPECT_EQ(light.error().code, ErrorCode::kInvalidInput) << light.error().message;
    }
  }
}

}  // namespace
}  // namespace mvpd::inference
