// mvpctl echo / pub / stats as users run them: two mvpctl processes talking over loopback DDS,
// and bad transport flags giving one clear line and exit 2, never a crash or hang.
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "child.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd_test/process.hpp"

namespace tp = mvpd::transport;
using namespace std::chrono_literals;
using mvpd_test::PipedChild;
using mvpd_test::unique_topic;

namespace {

std::vector<std::string> mvpctl(const std::string& sub, const std::string& topic,
                                std::vector<std::string> extra) {
  std::vector<std::string> argv = {MVPCTL_PATH,
                                   sub,
                                   "--loopback",
                                   "--topic",
                                   topic,
                                   "--skeleton-topic",
                                   topic + "_skeleton",
                                   "--status-topic",
                                   topic + "_status"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// The CLI's acceptance: pub --synthetic --persons 10 --rate 30 in one process, echo --json
// --count 5 --timeout 20 in another. Catches wrong JSON shape, person/joint counts, sequence
// order, or echo not exiting 0 after --count frames; and the track fields (ids 1..10, state
// "confirmed" as a word, age_s) lost between pub and echo.
TEST(TransportCli, EchoPrintsFiveJsonFramesFromPub) {
  const std::string topic = unique_topic("cli");
  PipedChild pub(mvpctl("pub", topic, {"--synthetic", "--persons", "10", "--rate", "30"}));
  PipedChild echo(mvpctl("echo", topic, {"--json", "--count", "5", "--timeout", "20"}));
  std::vector<std::string> lines;
  ASSERT_EQ(echo.wait(30s, &lines), 0) << echo.stderr_text() << pub.stderr_text();
  ASSERT_EQ(lines.size(), 5u);
  std::int64_t prev_seq = -1;
  for (const auto& line : lines) {
    const auto j = nlohmann::json::parse(line);
    for (const char* key : {"seq", "stamp_ns", "publish_ns", "rig", "persons"}) {
      EXPECT_TRUE(j.contains(key)) << key;
    }
    EXPECT_EQ(j["rig"], "synthetic");
    const auto seq = j["seq"].get<std::int64_t>();
    EXPECT_GT(seq, prev_seq);
    prev_seq = seq;
    ASSERT_EQ(j["persons"].size(), 10u);
    std::uint32_t expected_id = 1;
    for (const auto& p : j["persons"]) {
      EXPECT_TRUE(p.contains("id") && p.contains("score"));
      EXPECT_EQ(p["id"].get<std::uint32_t>(), expected_id++);
      EXPECT_EQ(p["state"], "confirmed");
      // make_synthetic_frame's age: (seq mod 3000) / 30 s, rounded to float.
      EXPECT_FLOAT_EQ(p["age_s"].get<float>(), static_cast<float>((seq % 3000) / 30.0));
      ASSERT_EQ(p["joints"].size(), 15u);
      for (const auto& q : p["joints"]) {
        for (const char* key : {"x", "y", "z", "confidence"}) ASSERT_TRUE(q[key].is_number());
      }
    }
  }
  EXPECT_TRUE(echo.stderr_text().empty()) << echo.stderr_text();
}

// Catches echo hanging, or exiting 0, or printing a stack of messages when nothing publishes.
TEST(TransportCli, EchoWithoutPublisherTimesOutWithOneLine) {
  PipedChild echo(
      mvpctl("echo", unique_topic("silent"), {"--json", "--count", "5", "--timeout", "1"}));
  std::vector<std::string> lines;
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = echo.wait(15s, &lines);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  EXPECT_EQ(rc, 1);
  EXPECT_TRUE(lines.empty());
  const std::string err = echo.stderr_text();
  EXPECT_EQ(count_lines(err), 1) << err;
  EXPECT_NE(err.find("no pose frame"), std::string::npos) << err;
}

// Catches the human-readable echo format and --skeleton printing nothing useful.
TEST(TransportCli, EchoTextAndSkeleton) {
  const std::string topic = unique_topic("text");
  PipedChild pub(
      mvpctl("pub", topic, {"--synthetic", "--persons", "2", "--rate", "30", "--rig", "txt"}));
  PipedChild echo(mvpctl("echo", topic, {"--count", "1", "--timeout", "20"}));
  std::vector<std::string> lines;
  ASSERT_EQ(echo.wait(30s, &lines), 0) << echo.stderr_text();
  std::string all;
  for (const auto& l : lines) all += l + "\n";
  EXPECT_NE(all.find("rig: txt"), std::string::npos) << all;
  EXPECT_NE(all.find("persons:"), std::string::npos) << all;
  EXPECT_EQ(all.substr(all.size() - 4), "---\n");

  PipedChild skel(mvpctl("echo", topic, {"--skeleton", "--json", "--timeout", "20"}));
  lines.clear();
  ASSERT_EQ(skel.wait(30s, &lines), 0) << skel.stderr_text();
  ASSERT_EQ(lines.size(), 1u);
  const auto j = nlohmann::json::parse(lines[0]);
  EXPECT_EQ(j["name"], "panoptic15");
  EXPECT_EQ(j["joint_names"].size(), 15u);
  EXPECT_EQ(j["rig"], "txt");
}

// Catches the status topic not reaching a subscriber in another process (pub sends one a second).
TEST(TransportCli, EchoStatus) {
  const std::string topic = unique_topic("status");
  PipedChild pub(
      mvpctl("pub", topic, {"--synthetic", "--persons", "1", "--rate", "50", "--rig", "st"}));
  PipedChild echo(mvpctl("echo", topic, {"--status", "--json", "--count", "2", "--timeout", "20"}));
  std::vector<std::string> lines;
  ASSERT_EQ(echo.wait(30s, &lines), 0) << echo.stderr_text();
  ASSERT_EQ(lines.size(), 2u);
  const auto first = nlohmann::json::parse(lines[0]);
  const auto second = nlohmann::json::parse(lines[1]);
  EXPECT_EQ(first["rig"], "st");
  EXPECT_EQ(first["state"], "running");
  EXPECT_GT(second["stamp_ns"].get<std::int64_t>(), first["stamp_ns"].get<std::int64_t>());
  EXPECT_GE(second["frames_published"].get<std::uint64_t>(),
            first["frames_published"].get<std::uint64_t>());
}

// Catches stats miscounting frames or sequence gaps, or not reporting latency.
TEST(TransportCli, StatsReportsRateLatencyAndGaps) {
  const std::string topic = unique_topic("stats");
  PipedChild stats(mvpctl("stats", topic,
                          {"--count", "40", "--json", "--timeout", "20", "--reliability",
                           "reliable", "--history", "64"}));
  // Two publishers in turn, the second starting at seq 30: one gap of 10 frames (20..29).
  {
    PipedChild pub(mvpctl("pub", topic,
                          {"--synthetic", "--persons", "5", "--rate", "100", "--count", "20",
                           "--reliability", "reliable", "--history", "64", "--publish-timeout-ms",
                           "1000", "--wait-subscribers", "1"}));
    EXPECT_EQ(pub.wait(30s), 0) << pub.stderr_text();
  }
  PipedChild pub2(mvpctl("pub", topic,
                         {"--synthetic", "--persons", "5", "--rate", "100", "--count", "20",
                          "--first-seq", "30", "--reliability", "reliable", "--history", "64",
                          "--publish-timeout-ms", "1000", "--wait-subscribers", "1"}));
  std::vector<std::string> lines;
  ASSERT_EQ(stats.wait(40s, &lines), 0) << stats.stderr_text();
  ASSERT_EQ(lines.size(), 1u);
  const auto j = nlohmann::json::parse(lines[0]);
  EXPECT_EQ(j["frames"], 40);
  EXPECT_EQ(j["gaps"], 1);
  EXPECT_EQ(j["missing"], 10);  // 20..29
  EXPECT_EQ(j["restarts"], 0);
  EXPECT_EQ(j["persons_mean"], 5.0);
  EXPECT_GT(j["latency_p50_ms"].get<double>(), 0.0);
  EXPECT_GE(j["latency_p99_ms"].get<double>(), j["latency_p50_ms"].get<double>());
  EXPECT_GT(j["rate_hz"].get<double>(), 0.0);
}

struct BadFlag {
  const char* name;
  std::vector<std::string> flags;
  const char* expected;
  const char* topic = nullptr;  // pose topic instead of a unique one
};
// Names the case in test output instead of dumping its bytes.
void PrintTo(const BadFlag& c, std::ostream* os) {
  *os << c.name;
}

class TransportCliRejects : public ::testing::TestWithParam<std::tuple<const char*, BadFlag>> {};

// Catches bad transport configuration crashing, hanging, exiting 0 or 1, or printing more than
// one line, for every transport subcommand.
TEST_P(TransportCliRejects, OneLineExit2) {
  const auto& [sub, bad] = GetParam();
  std::vector<std::string> extra = bad.flags;
  if (std::string(sub) == "pub") {
    extra.push_back("--synthetic");
  } else {
    extra.insert(extra.end(), {"--timeout", "1"});
  }
  const std::string topic = bad.topic ? bad.topic : unique_topic("bad");
  PipedChild child(mvpctl(sub, topic, extra));
  std::vector<std::string> lines;
  EXPECT_EQ(child.wait(20s, &lines), 2);
  const std::string err = child.stderr_text();
  EXPECT_EQ(count_lines(err), 1) << err;
  EXPECT_NE(err.find(bad.expected), std::string::npos) << err;
  EXPECT_EQ(err.rfind("mvpctl: ", 0), 0u) << err;
}

INSTANTIATE_TEST_SUITE_P(
    Flags, TransportCliRejects,
    ::testing::Combine(
        ::testing::Values("echo", "pub", "stats"),
        ::testing::Values(
            BadFlag{"unknown_qos_word", {"--reliability", "sometimes"}, "unknown reliability"},
            BadFlag{"domain_out_of_range", {"--domain", "300"}, "transport.domain"},
            BadFlag{"malformed_xml",
                    {"--cyclonedds-xml", "<CycloneDDS><Domain"},
                    "Cyclone DDS rejected the configuration"},
            BadFlag{"unknown_xml_element",
                    {"--cyclonedds-xml",
                     "<CycloneDDS><Domain id=\"any\"><Nope/></Domain>"
                     "</CycloneDDS>"},
                    "Nope: unknown element"},
            BadFlag{"missing_xml_file",
                    {"--cyclonedds-xml", "/nonexistent/c.xml"},
                    "neither inline XML"},
            BadFlag{"zero_history", {"--history", "0"}, "history_depth"},
            BadFlag{"bad_topic", {}, "pose_topic", "no spaces"})),
    [](const auto& info) {
      return std::string(std::get<0>(info.param)) + "_" + std::get<1>(info.param).name;
    });

std::string rig_yaml(const std::string& transport_section) {
  return R"(rig:
  name: cfgrig
cameras:
  - name: cam0
    source: {type: synthetic, fps: 30, width: 64, height: 48}
    calibration:
      width: 64
      height: 48
      K: [[50, 0, 32], [0, 50, 24], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
      t: [0, 0, 3000]
)" + transport_section;
}

// Catches the rig file's transport section not reaching DDS (domain, topics, QoS, XML) or the
// rig name not being used: pub and echo agree only through the file here.
TEST(TransportCli, ConfigFileSetsDomainTopicsAndQos) {
  mvpd_test::TempDir dir;
  const std::string topic = unique_topic("cfg");
  const std::string rig = dir.write(
      "rig.yaml", rig_yaml("transport:\n  domain: 7\n  topics:\n    poses: " + topic +
                           "\n    skeleton: " + topic + "_skeleton\n    status: " + topic +
                           "_status\n  qos:\n    reliability: reliable\n"
                           "    history_depth: 50\n  cyclonedds_xml: '" +
                           tp::kLoopbackXml + "'\n"));
  auto args = [&](const std::string& sub, std::vector<std::string> extra) {
    std::vector<std::string> argv = {MVPCTL_PATH, sub, "--config", rig};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return argv;
  };
  PipedChild pub(args("pub", {"--synthetic", "--persons", "3", "--rate", "30"}));
  PipedChild echo(args("echo", {"--json", "--count", "2", "--timeout", "20"}));
  std::vector<std::string> lines;
  ASSERT_EQ(echo.wait(30s, &lines), 0) << echo.stderr_text() << pub.stderr_text();
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(lines[0])["rig"], "cfgrig");
  auto line = pub.read_line(5s);
  ASSERT_TRUE(line);
  EXPECT_NE(line->find("(domain 7)"), std::string::npos) << *line;
  EXPECT_NE(line->find("(reliable)"), std::string::npos) << *line;
  // The same topic on the default domain sees nothing: the domain came from the file.
  PipedChild other(mvpctl("echo", topic, {"--count", "1", "--timeout", "2"}));
  EXPECT_EQ(other.wait(20s), 1);
}

// Catches an unknown QoS word in the rig file being accepted or crashing the tool.
TEST(TransportCli, ConfigFileWithUnknownQosWordIsRejected) {
  mvpd_test::TempDir dir;
  const std::string rig =
      dir.write("rig.yaml", rig_yaml("transport:\n  qos:\n    reliability: sometimes\n"));
  PipedChild echo({MVPCTL_PATH, "echo", "--config", rig, "--timeout", "1"});
  EXPECT_EQ(echo.wait(20s), 2);
  const std::string err = echo.stderr_text();
  EXPECT_NE(err.find("rig.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find("reliability"), std::string::npos) << err;
}

// Catches the ROS 2 switch not putting ROS 2's "rt/" prefix on the wire: a plain DDS reader of
// "rt/<topic>" must get the frames of `pub --ros2 --topic <topic>`, one of "<topic>" must not.
TEST(TransportCli, Ros2SwitchPrefixesWireTopicNames) {
  const std::string topic = unique_topic("ros2");
  PipedChild pub(mvpctl("pub", topic, {"--ros2", "--synthetic", "--persons", "1", "--rate", "50"}));
  PipedChild prefixed(mvpctl("echo", "rt/" + topic, {"--json", "--count", "2", "--timeout", "20"}));
  PipedChild plain(mvpctl("echo", topic, {"--json", "--count", "1", "--timeout", "3"}));
  PipedChild ros2(mvpctl("echo", topic, {"--ros2", "--json", "--count", "2", "--timeout", "20"}));
  EXPECT_EQ(prefixed.wait(30s), 0) << prefixed.stderr_text();
  EXPECT_EQ(ros2.wait(30s), 0) << ros2.stderr_text();
  EXPECT_EQ(plain.wait(30s), 1) << "frames arrived without the rt/ prefix";
}

// Catches pub silently doing nothing without a frame source.
TEST(TransportCli, PubNeedsSynthetic) {
  PipedChild pub(mvpctl("pub", unique_topic("nosrc"), {}));
  EXPECT_EQ(pub.wait(20s), 2);
  EXPECT_NE(pub.stderr_text().find("--synthetic"), std::string::npos);
}

}  // namespace
