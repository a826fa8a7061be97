// base's input hygiene (mvpd/base/input_file.hpp): what every tool's file reading goes through.
#include "mvpd/base/input_file.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>

#include "mvpd_test/process.hpp"

namespace mvpd {
namespace {

// What the modules above pass (each declares its own; these are the rig YAML's, a calibration
// file's and a checkpoint's).
constexpr InputLimits kRigYaml{"rig YAML", std::uint64_t{16} << 20};
constexpr InputLimits kCalibration{"calibration file", std::uint64_t{64} << 20};
constexpr InputLimits kCheckpoint{"checkpoint", std::uint64_t{16} << 30};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// A regular file is read whole; catches a short read or a size taken from fstat only.
TEST(InputFile, ReadsARegularFile) {
  mvpd_test::TempDir dir;
  const std::string path = dir.write("rig.yaml", "cameras: []\n");
  auto text = read_input_file(path, kRigYaml);
  ASSERT_TRUE(text.ok()) << text.error().message;
  EXPECT_EQ(*text, "cameras: []\n");
  auto file = open_input_file(path, kRigYaml);
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->size, 12u);
  // Blocking mode restored: later reads of the descriptor are ordinary reads.
  EXPECT_EQ(::fcntl(file->fd.get(), F_GETFL) & O_NONBLOCK, 0);
}

// Missing: kNotFound naming the file (exit 2 like every input error). Catches the old
// "cannot open" without a reason, or a kIo (exit 1) for a user's typo.
TEST(InputFile, MissingIsNotFound) {
  mvpd_test::TempDir dir;
  auto r = read_input_file(dir.file("nope.yaml"), kRigYaml);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
  EXPECT_NE(r.error().message.find(dir.file("nope.yaml")), std::string::npos);
}

// Devices and directories are refused before a byte is read, saying what they are. Catches the
// hang and 2.4 GB growth of reading /dev/zero or /dev/urandom as a calibration.
TEST(InputFile, DevicesAndDirectoriesAreRefusedAtOnce) {
  mvpd_test::TempDir dir;
  struct Case {
    std::string path;
    const char* what;
  };
  for (const Case& c :
       {Case{"/dev/zero", "a character device"}, Case{"/dev/urandom", "a character device"},
        Case{"/dev/null", "a character device"}, Case{dir.path().string(), "a directory"}}) {
    const auto start = std::chrono::steady_clock::now();
    auto r = read_input_file(c.path, kCalibration);
    EXPECT_LT(seconds_since(start), 2.0) << c.path;
    ASSERT_FALSE(r.ok()) << c.path;
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput) << c.path;
    EXPECT_NE(r.error().message.find(c.path), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(c.what), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("not a regular file"), std::string::npos);
  }
}

// A FIFO without a writer: a plain open() would block forever. Catches a lost
// O_NONBLOCK.
TEST(InputFile, FifoWithoutWriterDoesNotBlock) {
  mvpd_test::TempDir dir;
  const std::string fifo = dir.file("calib.json");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto start = std::chrono::steady_clock::now();
  auto r = read_input_file(fifo, kCalibration);
  EXPECT_LT(seconds_since(start), 2.0);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(r.error().message.find("FIFO"), std::string::npos) << r.error().message;
  EXPECT_FALSE(check_input_file(fifo, kCheckpoint).ok());
}

// A regular file over its kind's limit is refused from its size, unread. Catches a rig YAML of
// gigabytes being loaded into memory. (A sparse file: no disk space used.)
TEST(InputFile, OversizedFileIsRefusedBySize) {
  mvpd_test::TempDir dir;
  const std::string path = dir.file("huge.yaml");
  {
    mvpd::UniqueFd fd(::open(path.c_str(), O_WRONLY | O_CREAT, 0600));
    ASSERT_TRUE(fd);
    ASSERT_EQ(::ftruncate(fd.get(), static_cast<off_t>(kRigYaml.max_bytes + 1)), 0);
  }
  auto r = read_input_file(path, kRigYaml);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(r.error().message.find("16 MiB"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("rig YAML"), std::string::npos) << r.error().message;
  // The same size is fine for a kind with a larger limit (only checked, not read).
  EXPECT_TRUE(check_input_file(path, kCheckpoint).ok());
}

// The caller's name and limit are the ones the refusal gives; catches a limit or a name taken
// from anywhere but the caller's InputLimits.
TEST(InputFile, TheCallersLimitAndNameAreUsed) {
  mvpd_test::TempDir dir;
  const std::string path = dir.write("w.bin", std::string(101, 'x'));
  const InputLimits widget{"widget", 100};
  auto r = read_input_file(path, widget);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("more than the 100 bytes a widget may have"), std::string::npos)
      << r.error().message;
  EXPECT_TRUE(read_input_file(path, InputLimits{"widget", 101}).ok());
}

}  // namespace
}  // namespace mvpd
