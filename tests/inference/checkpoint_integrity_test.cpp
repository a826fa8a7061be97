// Checkpoint integrity: the CRC-32 of every zip member is verified on load (PyTorch's reader
// skips CRC checks) and the path must be a regular file before anything opens it.
#include <ATen/ATen.h>
#include <caffe2/serialize/inline_container.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd_test/process.hpp"

namespace mvpd::inference {
namespace {

namespace fs = std::filesystem;

std::string write_small_checkpoint(const mvpd_test::TempDir& dir) {
  TensorDict dict;
  dict.entries.emplace_back("a.weight", at::arange(1000, at::kFloat));
  dict.entries.emplace_back("b.bias", at::ones({16}, at::kFloat));
  const std::string path = dir.file("small.pth");
  Status s = write_tensor_file(path, dict);
  EXPECT_TRUE(s.ok()) << s.error().message;
  return path;
}

// Flips one bit of the byte at `offset`.
void flip(const std::string& path, std::size_t offset) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x04);
  f.seekp(static_cast<std::streamoff>(offset));
  f.write(&c, 1);
}

// One flipped byte inside a tensor loaded "successfully" with different weights.
// Catches the CRC check being skipped, and a message that does not name member and file.
TEST(CheckpointIntegrity, FlippedTensorByteNamesTheMember) {
  mvpd_test::TempDir dir;
  const std::string path = write_small_checkpoint(dir);
  auto good = read_tensor_file(path);
  ASSERT_TRUE(good.ok()) << good.error().message;  // our own writer's CRCs are right
  std::size_t offset = 0;
  std::string member;
  {
    caffe2::serialize::PyTorchStreamReader reader(path);
    for (const std::string& name : reader.getAllRecords()) {
      if (name.rfind("data/", 0) == 0) {
        auto [ptr, size] = reader.getRecord(name);
        if (size < 1000) continue;  // the 1000-float tensor
        offset = reader.getRecordOffset(name) + size / 2;
        member = name;
        break;
      }
    }
  }
  ASSERT_FALSE(member.empty());
  flip(path, offset);
  auto bad = read_tensor_file(path);
  ASSERT_FALSE(bad.ok()) << "a flipped tensor byte loaded silently";
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(bad.error().message.find(path), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find(member), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("CRC-32"), std::string::npos) << bad.error().message;
}

// Every byte of the archive's members counts, data.pkl included (a mutated data.pkl
// loaded). Catches a check limited to tensor records.
TEST(CheckpointIntegrity, FlippedPickleByteIsFound) {
  mvpd_test::TempDir dir;
  const std::string path = write_small_checkpoint(dir);
  std::size_t offset = 0;
  {
    caffe2::serialize::PyTorchStreamReader reader(path);
    auto [ptr, size] = reader.getRecord("data.pkl");
    offset = reader.getRecordOffset("data.pkl") + size / 2;
  }
  flip(path, offset);
  auto bad = read_tensor_file(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("data.pkl"), std::string::npos) << bad.error().message;
}

// A directory, /dev/zero or a FIFO as checkpoint: refused at once by base's input hygiene,
// before PyTorchStreamReader opens (or waits on) the path. Catches the hang on a FIFO.
TEST(CheckpointIntegrity, NonRegularPathsAreRefusedAtOnce) {
  mvpd_test::TempDir dir;
  const std::string fifo = dir.file("fifo.pth");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& path : {dir.path().string(), std::string("/dev/zero"), fifo}) {
    const auto start = std::chrono::steady_clock::now();
    auto r = read_tensor_file(path);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(s, 2.0) << path;
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput) << path;
    EXPECT_NE(r.error().message.find("not a regular file"), std::string::npos) << r.error().message;
  }
}

}  // namespace
}  // namespace mvpd::inference
