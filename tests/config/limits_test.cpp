// The rig loader's limits and the YAML shapes it refuses with a sentence instead of a crash later
// or a silent misreading: a rig name too long for DDS user data, more cameras than a rig may
// have, nesting past the parser's depth, a second YAML document, a `<<` merge key. Each is
// refused by load_rig_config itself, so `mvpctl config check` refuses it as mvpd does.
#include <gtest/gtest.h>

#include <string>

#include "mvpd/base/yaml/reader.hpp"
#include "mvpd/config/load.hpp"
#include "mvpd/transport/writer_identity.hpp"
#include "mvpd_test/process.hpp"
#include "mvpd_test/rigs.hpp"

namespace mvpd::config {
namespace {

const std::string kCamera =
    "  - {name: CAM, source: {type: synthetic, fps: 30}, calibration: {width: 640, height: 360, "
    "K: [[500, 0, 320], [0, 500, 180], [0, 0, 1]], dist: [0, 0, 0, 0, 0], "
    "R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]], t: [0, 0, 3000]}}\n";

std::string camera(const std::string& name) {
  std::string c = kCamera;
  c.replace(c.find("CAM"), 3, name);
  return c;
}

std::string rig_named(const std::string& name) {
  return "rig: {name: " + name + "}\ncameras:\n" + camera("a");
}

Result<RigConfig> load(const mvpd_test::TempDir& dir, const std::string& text, Diagnostics& d) {
  return load_rig_config(dir.write("rig.yaml", text), d);
}

// Catches a rig name that config check accepted and that crashed mvpd in dds_create_writer (a
// 70 KB name overflows the 16-bit length of the USER_DATA parameter): the longest accepted name
// must fit the user data with the rest of the writer identity, one byte more is refused.
TEST(Limits, RigNameLongerThanDdsUserDataIsRefused) {
  transport::WriterIdentity id;
  id.host = std::string(64, 'h');  // HOST_NAME_MAX
  id.pid = 4194304;                // the kernel's pid_max ceiling
  id.start_unix_ns = INT64_MAX;
  id.rig = std::string(kMaxRigNameBytes, 'r');
  EXPECT_LE(transport::encode_user_data(id).size(), transport::kMaxUserDataBytes);

  mvpd_test::TempDir dir;
  Diagnostics d;
  EXPECT_TRUE(load(dir, rig_named(std::string(kMaxRigNameBytes, 'r')), d).ok()) << d.format();
  Diagnostics d2;
  EXPECT_FALSE(load(dir, rig_named(std::string(kMaxRigNameBytes + 1, 'r')), d2).ok());
  EXPECT_NE(d2.format().find("rig.name is 65273 bytes long"), std::string::npos) << d2.format();
  EXPECT_NE(d2.format().find("rig.yaml:1:"), std::string::npos) << d2.format();

  // The same through mvpctl config check (what an operator runs before deploying).
  dir.write("long.yaml", rig_named(std::string(70000, 'r')));
  auto r = mvpd_test::run({MVPCTL_PATH, "config", "check", dir.file("long.yaml")});
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("fit a DDS writer's user data"), std::string::npos) << r.err;
}

// Catches a rig of 10,000 cameras that config check accepted and on which mvpd grew to 10 GB:
// more than kMaxCameras is refused before any camera is parsed.
TEST(Limits, MoreCamerasThanARigMayHaveAreRefused) {
  std::string rig = "rig: {name: many}\ncameras:\n";
  for (std::size_t i = 0; i <= kMaxCameras; ++i) rig += camera("c" + std::to_string(i));
  mvpd_test::TempDir dir;
  Diagnostics d;
  EXPECT_FALSE(load(dir, rig, d).ok());
  EXPECT_NE(d.format().find("cameras lists 1025 cameras, more than the 1024"), std::string::npos)
      << d.format().substr(0, 500);
  EXPECT_EQ(d.size(), 1u) << "refused as a whole, not camera by camera";
}

// Catches a rig within the camera count whose frame buffers cannot fit: each camera's pool holds
// a frame per camera thread, so memory grows with the square of the count (mvpd grew at
// 250 MB/s to 10.5 GB on such a rig, without a model to refuse it). 200 cameras of 4096x3000
// would pin 1.6 TB; refused naming the size, the count and the machine's memory.
TEST(Limits, FrameBuffersLargerThanTheMachinesMemoryAreRefused) {
  std::string big = kCamera;
  big.replace(big.find("width: 640, height: 360"), 23, "width: 4096, height: 3000");
  std::string rig = "rig: {name: big}\ncameras:\n";
  for (int i = 0; i < 200; ++i) {
    std::string c = big;
    c.replace(c.find("CAM"), 3, "c" + std::to_string(i));
    rig += c;
  }
  mvpd_test::TempDir dir;
  Diagnostics d;
  EXPECT_FALSE(load(dir, rig, d).ok());
  EXPECT_NE(d.format().find("frame buffers would take"), std::string::npos) << d.format();
  EXPECT_NE(d.format().find("200 cameras, 224 frames each"), std::string::npos) << d.format();
}

// Catches "YAML syntax error: bad file" (yaml-cpp's words for its depth guard) for deep
// nesting: the message says what and names the limit; one level less still parses.
TEST(Limits, DeepNestingNamesTheLimit) {
  auto nested = [](int depth) {
    return "rig: {name: deep}\ncameras: " + std::string(depth, '[') + std::string(depth, ']') +
           "\n";
  };
  mvpd_test::TempDir dir;
  Diagnostics d;
  EXPECT_FALSE(load(dir, nested(kYamlMaxDepth), d).ok());
  EXPECT_NE(d.format().find("YAML nesting too deep"), std::string::npos) << d.format();
  EXPECT_NE(d.format().find("limit of 499 levels"), std::string::npos) << d.format();
  Diagnostics shallow;
  EXPECT_FALSE(load(dir, nested(kYamlMaxDepth - 1), shallow).ok());  // parses; a list is wrong
  EXPECT_EQ(shallow.format().find("too deep"), std::string::npos) << shallow.format();
}

// Catches a hang: on this input yaml-cpp 0.7's parser finds a new empty document after every
// other without end (YAML::LoadAll never returned; fuzz/regressions/fuzz_rig_yaml).
TEST(Limits, InputWithEndlessDocumentsIsRefusedAtOnce) {
  mvpd_test::TempDir dir;
  Diagnostics d;
  EXPECT_FALSE(load(dir, "# c\n      persons: 3\n,     x", d).ok());
  EXPECT_NE(d.format().find("more than one YAML document"), std::string::npos) << d.format();
}

// Catches a second YAML document in a rig file being ignored silently (YAML::Load reads the
// first only): the file is refused at the second document's separator.
TEST(Limits, SecondYamlDocumentIsRefused) {
  mvpd_test::TempDir dir;
  Diagnostics d;
  EXPECT_FALSE(load(dir, rig_named("one") + "---\n" + rig_named("two"), d).ok());
  EXPECT_NE(d.format().find("holds more than one YAML document"), std::string::npos) << d.format();
  EXPECT_NE(d.format().find("rig.yaml:4:"), std::string::npos) << d.format();
  Diagnostics single;
  EXPECT_TRUE(load(dir, "---\n" + rig_named("one"), single).ok()) << single.format();
}

// Catches `<<` merge keys surfacing as "source has no 'type'" (yaml-cpp reads `<<` as a plain
// key): the merge key itself is named, at its place.
TEST(Limits, MergeKeyIsRefusedWithASentence) {
  const std::string rig =
      "rig: {name: merge}\nx-source: &s {type: synthetic, fps: 30}\n"
      "cameras:\n  - name: a\n    source: {<<: *s}\n";
  mvpd_test::TempDir dir;
  Diagnostics d;
  EXPECT_FALSE(load(dir, rig, d).ok());
  EXPECT_NE(d.format().find("merge keys ('<<') are not supported"), std::string::npos)
      << d.format();
  EXPECT_NE(d.format().find("rig.yaml:5:"), std::string::npos) << d.format();
  EXPECT_EQ(d.format().find("has no 'type'"), std::string::npos) << d.format();
}

}  // namespace
}  // namespace mvpd::config
