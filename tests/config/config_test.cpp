// Rig YAML loading: the shipped examples, every class of malformed input, resolution and the CLI.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>

#include "mvpd/config/load.hpp"
#include "mvpd_test/process.hpp"
#include "mvpd_test/rigs.hpp"

namespace mvpd::config {
namespace {

namespace fs = std::filesystem;

const char* const kGoodRig = mvpd_test::kMinimalRig;

// Every example shipped in config/examples/ must validate: catches examples rotting as the
// schema evolves.
TEST(Examples, AllValidate) {
  const fs::path dir = fs::path(MVPD_SOURCE_DIR) / "config" / "examples";
  int count = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    ++count;
    Diagnostics d;
    auto rig = load_rig_config(entry.path().string(), d);
    EXPECT_TRUE(rig.ok()) << entry.path() << ":\n" << d.format();
  }
  EXPECT_GE(count, 2);
}

// Catches calibration references that are not resolved relative to the rig file, or the
// wrong camera picked.
TEST(Resolve, CalibrationByReference) {
  const fs::path file = fs::path(MVPD_SOURCE_DIR) / "config/examples/studio-v4l2.yaml";
  Diagnostics d;
  auto rig = load_rig_config(file.string(), d);
  ASSERT_TRUE(rig.ok()) << d.format();
  ASSERT_EQ(rig->cameras.size(), 3u);
  EXPECT_EQ(rig->cameras[1].name, "00_06");
  EXPECT_EQ(rig->cameras[1].calibration.width, 640);
  EXPECT_NEAR(rig->cameras[1].calibration.fx(), 537.2152714678632, 1e-12);
  EXPECT_EQ(rig->cameras[0].source.width, 640);  // filled in from the calibration
  EXPECT_EQ(rig->transport.domain, 7);
  EXPECT_EQ(rig->transport.qos.reliability, Reliability::kReliable);
}

// Catches a units setting that is accepted but not applied.
TEST(Resolve, MetresBecomeMillimetres) {
  const fs::path file = fs::path(MVPD_SOURCE_DIR) / "config/examples/gige-triggered.yaml";
  Diagnostics d;
  auto rig = load_rig_config(file.string(), d);
  ASSERT_TRUE(rig.ok()) << d.format();
  EXPECT_DOUBLE_EQ(rig->cameras[0].calibration.t[2], 4000.0);
  EXPECT_EQ(rig->cameras[0].source.trigger, TriggerMode::kHardware);
  ASSERT_NE(rig->cameras[1].source.gige(), nullptr);
  EXPECT_EQ(rig->cameras[1].source.gige()->serial, "GV-000123");
}

// `config show` output is itself a valid rig that resolves to the same configuration:
// catches defaults that are printed but not re-readable, and precision loss.
TEST(Resolve, ShowRoundTrips) {
  mvpd_test::TempDir dir;
  const fs::path file = fs::path(MVPD_SOURCE_DIR) / "config/examples/studio-v4l2.yaml";
  Diagnostics d;
  auto rig = load_rig_config(file.string(), d);
  ASSERT_TRUE(rig.ok()) << d.format();
  const std::string shown = to_yaml(rig.value());
  const std::string again_path = dir.write("again.yaml", shown);
  Diagnostics d2;
  auto again = load_rig_config(again_path, d2);
  ASSERT_TRUE(again.ok()) << d2.format() << shown;
  const std::string again_shown = to_yaml(again.value());
  // Only the first line (the "resolved from" comment) differs.
  EXPECT_EQ(again_shown.substr(again_shown.find('\n')), shown.substr(shown.find('\n')));
  EXPECT_EQ(again->cameras[2].calibration.R, rig->cameras[2].calibration.R);
}

// service.http.listen: loopback 9464 by default, any IPv4 HOST:PORT when written, "" for off.
// Catches a default that binds beyond loopback and an "off" that is not parsed as off.
TEST(Resolve, ServiceHttpListen) {
  mvpd_test::TempDir dir;
  for (const auto& [section, want] : std::vector<std::pair<std::string, std::string>>{
           {"", "127.0.0.1:9464"},
           {"service: {http: {listen: 0.0.0.0:8000}}\n", "0.0.0.0:8000"},
           {"service: {http: {listen: \"127.0.0.1:0\"}}\n", "127.0.0.1:0"},
           {"service: {http: {listen: \"\"}}\n", ""}}) {
    Diagnostics d;
    auto rig = load_rig_config(dir.write("rig.yaml", std::string(kGoodRig) + section), d);
    ASSERT_TRUE(rig.ok()) << d.format();
    EXPECT_EQ(rig->service.http_listen, want) << section;
    // config show prints it back so that it reads the same.
    Diagnostics d2;
    auto again = load_rig_config(dir.write("again.yaml", to_yaml(rig.value())), d2);
    ASSERT_TRUE(again.ok()) << d2.format();
    EXPECT_EQ(again->service.http_listen, want);
  }
}

struct BadCase {
  const char* name;
  std::string yaml;
  const char* place;    // expected "line:column" of the (first) matching message
  const char* message;  // regex the message must match
};

std::string good_with(const std::string& from, const std::string& to) {
  std::string s = kGoodRig;
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

class Malformed : public ::testing::TestWithParam<BadCase> {};

// Each malformed input is rejected with the file, line and column of the problem and a clear
// sentence; catches crashes, silent acceptance and messages without a place.
TEST_P(Malformed, RejectedWithPlace) {
  mvpd_test::TempDir dir;
  const std::string path = dir.write("bad.yaml", GetParam().yaml);
  Diagnostics d;
  auto rig = load_rig_config(path, d);
  ASSERT_FALSE(rig.ok()) << "accepted:\n" << GetParam().yaml;
  ASSERT_FALSE(d.empty());
  bool found = false;
  for (const auto& item : d.items()) {
    EXPECT_EQ(
        item.file.find(path) != std::string::npos || fs::path(item.file) == fs::absolute(path),
        true)
        << item.format();
    const std::string place = std::to_string(item.line) + ":" + std::to_string(item.column);
    if (std::regex_search(item.message, std::regex(GetParam().message)) &&
        (std::string(GetParam().place).empty() || place == GetParam().place)) {
      found = true;
    }
  }
  EXPECT_TRUE(found) << "wanted " << GetParam().place << " /" << GetParam().message << "/ in:\n"
                     << d.format();
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, Malformed,
    ::testing::Values(
        BadCase{"unknown_key_suggests", good_with("fps: 30", "fsp: 30"), "5:31",
                "unknown key 'fsp'.*did you mean 'fps'"},
        BadCase{"unknown_top_key", std::string(kGoodRig) + "inferrence: {}\n", "13:1",
                "did you mean 'inference'"},
        BadCase{"wrong_type", good_with("fps: 30", "fps: fast"), "5:36", "fps must be a number"},
        BadCase{"out_of_range", good_with("fps: 30", "fps: 100000"), "5:36", "between"},
        BadCase{"huge_number", good_with("fps: 30", "fps: 1e999"), "5:36", "not a finite number"},
        BadCase{"bad_choice", good_with("synthetic", "usb"), "5:20",
                "type must be one of v4l2, gige, replay, synthetic"},
        BadCase{"missing_calibration",
                "cameras:\n  - name: a\n    source: {type: synthetic, width: 10, height: 10}\n",
                "2:5", "has no calibration"},
        BadCase{"duplicate_names",
                std::string(kGoodRig) +
                    "  - name: a\n    source: {type: synthetic}\n    calibration:\n"
                    "      K: [[500, 0, 320], [0, 500, 180], [0, 0, 1]]\n"
                    "      R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n      t: [0, 0, 1]\n"
                    "      width: 640\n      height: 360\n",
                "13:11", "duplicate camera name 'a'"},
        BadCase{"missing_file",
                good_with("    calibration:\n", "    calibration: {file: nowhere.yaml}\n    x:\n"),
                "", "does not exist"},
        BadCase{"not_rotation", good_with("[0, 1, 0]]", "[0, 2, 0]]"), "11:10", "not a rotation"},
        BadCase{"truncated", std::string(kGoodRig).substr(0, 120), "",
                "YAML syntax error|must|missing|has no"},
        BadCase{"syntax", "cameras: [a, b\n", "", "YAML syntax error"},
        BadCase{"non_utf8", std::string("rig:\n  name: \xff\xfe\n"), "2:9", "not valid UTF-8"},
        BadCase{"empty", "", "", "empty"}, BadCase{"scalar_root", "42\n", "", "must be a mapping"},
        BadCase{"size_mismatch", good_with("fps: 30", "fps: 30, width: 1920, height: 1080"), "",
                "calibrated at 640x360"},
        BadCase{"bad_domain", std::string(kGoodRig) + "transport: {domain: 500}\n", "13:21",
                "transport.domain must be between 0 and 232"},
        BadCase{"bad_qos", std::string(kGoodRig) + "transport: {qos: {reliability: sometimes}}\n",
                "", "reliability must be one of best-effort, reliable"},
        BadCase{"bad_http_listen",
                std::string(kGoodRig) + "service: {http: {listen: \"localhost:9464\"}}\n", "13:26",
                "service.http.listen: 'localhost:9464' is not HOST:PORT with an IPv4"},
        BadCase{"http_listen_port_range",
                std::string(kGoodRig) + "service: {http: {listen: 127.0.0.1:70000}}\n", "13:26",
                "service.http.listen"},
        BadCase{"http_unknown_key", std::string(kGoodRig) + "service: {http: {port: 9464}}\n", "",
                "unknown key 'port'"},
        BadCase{"gige_needs_address",
                good_with("{type: synthetic, fps: 30}", "{type: gige, address: 300.1.1.1}"), "",
                "not an IPv4 address"},
        BadCase{"preview_rate", std::string(kGoodRig) + "service: {preview: {rate_hz: 0}}\n",
                "13:30", "service.preview.rate_hz must be between 0.1 and 30"},
        BadCase{"preview_key", std::string(kGoodRig) + "service: {preview: {enable: true}}\n", "",
                "unknown key 'enable'.*did you mean 'enabled'"},
        BadCase{"preview_quality",
                std::string(kGoodRig) + "service: {preview: {enabled: true, quality: 101}}\n", "",
                "service.preview.quality must be between 1 and 100"},
        BadCase{"model_missing",
                std::string(kGoodRig) + "inference: {model_config: m.yaml, checkpoint: c.pth}\n",
                "", "does not exist"},
        BadCase{"refinement_views",
                std::string(kGoodRig) +
                    "inference: {heatmap_refinement: {enabled: true, min_views: 1}}\n",
                "", "inference.heatmap_refinement.min_views must be between 2 and 16"},
        BadCase{"refinement_key",
                std::string(kGoodRig) + "inference: {heatmap_refinement: {serch_px: 3}}\n", "",
                "unknown key 'serch_px'.*did you mean 'search_px'"},
        BadCase{"duplicates_fraction",
                std::string(kGoodRig) + "inference: {duplicates: {joint_fraction: 0}}\n", "",
                "inference.duplicates.joint_fraction must be between 0.01 and 1"}),
    [](const auto& info) { return std::string(info.param.name); });

// A stand-in for the caller's model reader (the service passes inference's official-config
// reader): the number after "CAMERA_NUM:" in the file, or an error.
LoadOptions views_from_file() {
  LoadOptions o;
  o.model_views = [](const std::string& path) -> Result<int> {
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find("CAMERA_NUM:");
    if (at == std::string::npos) return make_error(ErrorCode::kInvalidInput, "no CAMERA_NUM");
    return std::stoi(text.substr(at + 11));
  };
  return o;
}

// The model's view count must equal the rig's camera count: catches a rig that would start and
// then fail inside the network on every frame set.
TEST(CrossChecks, CameraCountMatchesModelViews) {
  mvpd_test::TempDir dir;
  dir.write("model.yaml", "DATASET:\n  CAMERA_NUM: 5\nDECODER:\n  num_views: 5\n");
  dir.write("ckpt.pth", "x");
  const std::string path =
      dir.write("rig.yaml", std::string(kGoodRig) +
                                "inference: {model_config: model.yaml, checkpoint: ckpt.pth}\n");
  Diagnostics d;
  auto rig = load_rig_config(path, d, views_from_file());
  ASSERT_FALSE(rig.ok());
  EXPECT_NE(d.format().find("the rig has 1 cameras but the model"), std::string::npos)
      << d.format();
  // At the cameras list (its first entry, 4:3), where the user adds or removes cameras.
  EXPECT_NE(d.format().find("rig.yaml:4:3: the rig has 1 cameras"), std::string::npos)
      << d.format();
  dir.write("model.yaml", "DATASET:\n  CAMERA_NUM: 1\n");
  Diagnostics d2;
  auto ok = load_rig_config(path, d2, views_from_file());
  ASSERT_TRUE(ok.ok()) << d2.format();
  EXPECT_EQ(ok->inference.model_views, 1);
  EXPECT_EQ(ok->inference.checkpoint, dir.file("ckpt.pth"));
}

// Catches a model reader's error getting lost or placed away from inference.model_config, and
// config reading the model file itself when no reader is given (the old double parse).
TEST(CrossChecks, ModelReaderErrorsArePlacedAndConfigDoesNotReadModels) {
  mvpd_test::TempDir dir;
  dir.write("model.yaml", "not: [an MvP config\n");
  dir.write("ckpt.pth", "x");
  const std::string path =
      dir.write("rig.yaml", std::string(kGoodRig) +
                                "inference: {model_config: model.yaml, checkpoint: ckpt.pth}\n");
  Diagnostics d;
  ASSERT_FALSE(load_rig_config(path, d, views_from_file()).ok());
  EXPECT_NE(d.format().find("rig.yaml:13:27: inference.model_config: no CAMERA_NUM"),
            std::string::npos)
      << d.format();
  Diagnostics d2;
  auto plain = load_rig_config(path, d2);
  ASSERT_TRUE(plain.ok()) << d2.format();
  EXPECT_EQ(plain->inference.model_views, 0);
}

// All problems of a file are reported at once, not just the first.
TEST(Diagnostics, CollectsEveryProblem) {
  mvpd_test::TempDir dir;
  const std::string path = dir.write(
      "bad.yaml", good_with("fps: 30", "fps: -1, colour: red") + "sync: {tolerance_ms: x}\n");
  Diagnostics d;
  ASSERT_FALSE(load_rig_config(path, d).ok());
  EXPECT_GE(d.size(), 3u) << d.format();
}

// The CLI contract: exit 0 + one summary line per valid file; exit 2 + file:line:col messages.
TEST(ConfigCli, CheckExitCodesAndMessages) {
  mvpd_test::TempDir dir;
  const std::string good = dir.write("good.yaml", kGoodRig);
  const std::string bad = dir.write("bad.yaml", good_with("fps: 30", "fsp: 30"));
  auto ok = mvpd_test::run({MVPCTL_PATH, "config", "check", good});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("OK: rig 'unit', 1 camera"), std::string::npos) << ok.out;
  auto fail = mvpd_test::run({MVPCTL_PATH, "config", "check", good, bad});
  EXPECT_EQ(fail.exit_code, 2);
  EXPECT_NE(fail.err.find("bad.yaml:5:31: unknown key 'fsp'"), std::string::npos) << fail.err;
  auto show = mvpd_test::run({MVPCTL_PATH, "config", "show", good});
  EXPECT_EQ(show.exit_code, 0);
  EXPECT_NE(show.out.find("ring_policy: latest"), std::string::npos) << show.out;
  auto flag = mvpd_test::run({MVPCTL_PATH, "config", "check", "--bogus", good});
  EXPECT_EQ(flag.exit_code, 2);
}

}  // namespace
}  // namespace mvpd::config
