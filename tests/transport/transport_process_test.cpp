// Cross-process tests: real Cyclone DDS between this test process and mvpctl children (pub or
// echo), all on loopback inside the test's network namespace. Every test uses its own topics
// (unique_topic), so tests may run in parallel on one domain.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "child.hpp"
#include "mvpd/base/exit_code.hpp"
#include "mvpd/transport/publisher.hpp"
#include "mvpd/transport/subscriber.hpp"
#include "mvpd/transport/synthetic.hpp"

namespace tp = mvpd::transport;
using namespace std::chrono_literals;
using mvpd_test::loopback_options;
using mvpd_test::PipedChild;
using mvpd_test::unique_topic;

namespace {

// mvpctl argv for `sub` ("pub" or "echo") on the topics of `o`, loopback only.
std::vector<std::string> mvpctl(const std::string& sub, const tp::Options& o,
                                std::vector<std::string> extra) {
  std::vector<std::string> argv = {
      MVPCTL_PATH,   sub,          "--loopback",       "--domain",       std::to_string(o.domain),
      "--topic",     o.pose_topic, "--skeleton-topic", o.skeleton_topic, "--status-topic",
      o.status_topic};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

struct ReliableCase {
  int persons;
  int frames;
  int rate;
};
// Names the case in test output instead of dumping its bytes.
void PrintTo(const ReliableCase& c, std::ostream* os) {
  *os << c.persons << " persons";
}

class ReliableStream : public ::testing::TestWithParam<ReliableCase> {};

// Catches lost, duplicated, reordered or corrupted frames on a reliable stream, including
// 100-person frames (~24 kB, several RTPS fragments each).
TEST_P(ReliableStream, FramesArriveIntactAndInOrder) {
  const auto c = GetParam();
  auto o = loopback_options(unique_topic("reliable"));
  o.qos.reliability = tp::Reliability::kReliable;
  o.qos.history_depth = c.frames;  // the reader keeps everything until taken
  auto reader = tp::PoseReader::create(o);
  ASSERT_TRUE(reader.ok()) << reader.error().message;

  PipedChild pub(
      mvpctl("pub", o,
             {"--synthetic", "--persons", std::to_string(c.persons), "--rate",
              std::to_string(c.rate), "--count", std::to_string(c.frames), "--rig", "relrig",
              "--reliability", "reliable", "--history", std::to_string(c.frames),
              "--publish-timeout-ms", "1000", "--wait-subscribers", "1"}));
  for (int i = 0; i < c.frames; ++i) {
    auto got = (*reader)->take_frame(20s);
    ASSERT_TRUE(got.ok()) << got.error().message;
    ASSERT_TRUE(*got) << "frame " << i
                      << " did not arrive; publisher stderr: " << pub.stderr_text();
    const tp::PoseFrame& f = (*got)->frame;
    ASSERT_EQ(f.seq, static_cast<std::uint64_t>(i)) << "out of order or lost";
    const auto expected = tp::make_synthetic_frame("relrig", f.seq, c.persons, f.stamp_ns);
    ASSERT_TRUE(f.same_content(expected)) << "frame " << i << " corrupted";
    EXPECT_GE(f.publish_ns, f.stamp_ns);
  }
  std::vector<std::string> lines;
  EXPECT_EQ(pub.wait(20s, &lines), 0) << pub.stderr_text();
  ASSERT_FALSE(lines.empty());
  EXPECT_NE(lines.back().find("published " + std::to_string(c.frames) + " frames (0 dropped"),
            std::string::npos)
      << lines.back();
  auto extra = (*reader)->take_frame(300ms);
  ASSERT_TRUE(extra.ok());
  EXPECT_FALSE(*extra) << "a frame arrived twice";
}

INSTANTIATE_TEST_SUITE_P(Persons, ReliableStream,
                         ::testing::Values(ReliableCase{1, 200, 400}, ReliableCase{10, 200, 400},
                                           ReliableCase{100, 100, 200}),
                         [](const auto& info) {
                           return std::to_string(info.param.persons) + "_persons";
                         });

// Catches the skeleton not being TRANSIENT_LOCAL: a subscriber that starts after the publisher
// must still learn the joint names.
TEST(TransportProcess, LateJoinerReceivesSkeleton) {
  auto o = loopback_options(unique_topic("late"));
  PipedChild pub(
      mvpctl("pub", o, {"--synthetic", "--persons", "2", "--rate", "20", "--rig", "late"}));
  // The start line comes after the skeleton was written.
  auto line = pub.read_line(20s);
  ASSERT_TRUE(line) << pub.stderr_text();
  ASSERT_NE(line->find("publishing"), std::string::npos) << *line;
  std::this_thread::sleep_for(300ms);  // well after: no reader existed when it was sent

  auto reader = tp::PoseReader::create(o);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  auto skeleton = (*reader)->take_skeleton(10s);
  ASSERT_TRUE(skeleton.ok());
  ASSERT_TRUE(*skeleton) << "late joiner got no skeleton";
  EXPECT_EQ(**skeleton, tp::panoptic15_skeleton("late"));
  auto frame = (*reader)->take_frame(10s);
  ASSERT_TRUE(frame.ok() && *frame);
  EXPECT_EQ((*frame)->frame.skeleton_id, (*skeleton)->skeleton_id);
}

// Catches a publisher that stalls, errors or stops when a subscriber dies (SIGKILL, no goodbye)
// and a new subscriber that cannot join a running stream.
TEST(TransportProcess, SubscriberKilledAndRestarted) {
  auto o = loopback_options(unique_topic("subrestart"));
  o.qos.reliability = tp::Reliability::kReliable;
  o.qos.history_depth = 4;
  auto pub = tp::PosePublisher::create(o);
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  std::atomic<bool> stop{false};
  std::atomic<int> publish_errors{0};
  std::atomic<std::uint64_t> published{0};
  std::thread publisher([&] {
    for (std::uint64_t seq = 0; !stop; ++seq) {
      if (!(*pub)
               ->publish(tp::make_synthetic_frame("subrestart", seq, 10, mvpd::monotonic_ns()))
               .ok()) {
        ++publish_errors;
      }
      published = seq + 1;
      std::this_thread::sleep_for(10ms);
    }
  });
  auto echo_args = [&](int count) {
    return mvpctl("echo", o,
                  {"--json", "--reliability", "reliable", "--history", "4", "--count",
                   std::to_string(count), "--timeout", "20"});
  };
  auto seq_of = [](const std::string& line) {
    return nlohmann::json::parse(line)["seq"].get<std::uint64_t>();
  };

  std::uint64_t last_seen = 0;
  {
    PipedChild first(echo_args(0));
    for (int i = 0; i < 3; ++i) {
      auto line = first.read_line(20s);
      ASSERT_TRUE(line) << first.stderr_text();
      last_seen = seq_of(*line);
    }
    first.signal(SIGKILL);
    EXPECT_EQ(first.wait(10s), 128 + SIGKILL);
  }
  const std::uint64_t published_at_kill = published;
  std::this_thread::sleep_for(200ms);
  PipedChild second(echo_args(5));
  std::vector<std::string> lines;
  EXPECT_EQ(second.wait(30s, &lines), 0) << second.stderr_text();
  ASSERT_EQ(lines.size(), 5u);
  std::uint64_t prev = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto seq = seq_of(lines[i]);
    EXPECT_GT(seq, last_seen);
    EXPECT_GE(seq, published_at_kill) << "the restarted subscriber got stale frames";
    if (i > 0) EXPECT_GT(seq, prev);
    prev = seq;
  }
  stop = true;
  publisher.join();
  EXPECT_EQ(publish_errors, 0) << "publisher disturbed by the dead subscriber";
}

class PublisherRestart : public ::testing::TestWithParam<int> {};

// Catches a subscriber that stays stuck on a dead writer, or ignores a new one whose sequence
// numbers start again, when the publisher is stopped (SIGTERM) or killed (SIGKILL) and restarted.
TEST_P(PublisherRestart, SubscriberSeesTheNewPublisher) {
  const int sig = GetParam();
  auto o = loopback_options(unique_topic("pubrestart"));
  auto reader = tp::PoseReader::create(o);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  auto pub_args = [&](int first_seq) {
    return mvpctl("pub", o,
                  {"--synthetic", "--persons", "3", "--rate", "50", "--first-seq",
                   std::to_string(first_seq), "--rig", "restart"});
  };
  {
    PipedChild first(pub_args(0));
    int got = 0;
    while (got < 5) {
      auto f = (*reader)->take_frame(20s);
      ASSERT_TRUE(f.ok() && *f) << first.stderr_text();
      EXPECT_LT((*f)->frame.seq, 1000u);
      ++got;
    }
    first.signal(sig);
    const int rc = first.wait(10s);
    if (sig == SIGTERM) {
      EXPECT_EQ(rc, 0) << "SIGTERM is a clean stop";
    } else {
      EXPECT_EQ(rc, 128 + SIGKILL);
    }
  }
  PipedChild second(pub_args(1000));
  bool seen_new = false;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!seen_new && std::chrono::steady_clock::now() < deadline) {
    auto f = (*reader)->take_frame(1s);
    ASSERT_TRUE(f.ok());
    if (*f && (*f)->frame.seq >= 1000) seen_new = true;
  }
  EXPECT_TRUE(seen_new) << "no frame of the restarted publisher; its stderr: "
                        << second.stderr_text();
  EXPECT_GE((*reader)->matched_publishers(), 1);
}

INSTANTIATE_TEST_SUITE_P(Signals, PublisherRestart, ::testing::Values(SIGTERM, SIGKILL),
                         [](const auto& info) {
                           return std::string(info.param == SIGTERM ? "sigterm" : "sigkill");
                         });

// Catches cross-talk between rigs: frames of a rig on another topic or another DDS domain must
// never reach a subscriber.
TEST(TransportProcess, TwoRigsOnDifferentTopicsAndDomainsDoNotMix) {
  const std::string topic_a = unique_topic("rigs");
  const std::string topic_b = unique_topic("rigs");
  auto oa = loopback_options(topic_a, 0);
  auto ob = loopback_options(topic_b, 0);
  auto oc = loopback_options(topic_a, 1);  // same topic as A, other domain
  auto ra = tp::PoseReader::create(oa);
  auto rb = tp::PoseReader::create(ob);
  auto rc = tp::PoseReader::create(oc);
  ASSERT_TRUE(ra.ok() && rb.ok() && rc.ok());
  auto args = [&](const tp::Options& o, const char* rig) {
    return mvpctl("pub", o, {"--synthetic", "--persons", "1", "--rate", "100", "--rig", rig});
  };
  PipedChild pa(args(oa, "alpha")), pb(args(ob, "beta")), pc(args(oc, "gamma"));
  struct Expect {
    tp::PoseReader* reader;
    const char* rig;
  } expects[] = {{ra->get(), "alpha"}, {rb->get(), "beta"}, {rc->get(), "gamma"}};
  for (const auto& e : expects) {
    for (int i = 0; i < 30; ++i) {
      auto f = e.reader->take_frame(20s);
      ASSERT_TRUE(f.ok() && *f) << "no frame for " << e.rig;
      ASSERT_EQ((*f)->frame.rig, e.rig) << "frame of another rig received";
    }
  }
}

// Catches a publish() that blocks the inference worker when a reliable subscriber stops
// acknowledging (here: SIGSTOPped), and a stalled subscriber that cannot catch up afterwards.
// Reliable pose writers are KEEP_LAST, which Cyclone never throttles (a stalled reader loses the
// oldest frames instead); publish() must stay far inside publish_timeout_ms.
TEST(TransportProcess, PublishNeverBlocksOnAStalledReliableSubscriber) {
  auto o = loopback_options(unique_topic("bound"));
  o.qos.reliability = tp::Reliability::kReliable;
  o.qos.history_depth = 100;
  o.publish_timeout_ms = 20;
  auto pub = tp::PosePublisher::create(o);
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  PipedChild echo(mvpctl("echo", o, {"--json", "--reliability", "reliable", "--history", "100"}));
  ASSERT_TRUE(*(*pub)->wait_for_subscribers(1, 20s)) << echo.stderr_text();
  // Let the reader receive (and acknowledge) a frame before it stalls.
  ASSERT_TRUE((*pub)->publish(tp::make_synthetic_frame("bound", 0, 100, 1)).ok());
  ASSERT_TRUE(echo.read_line(20s)) << echo.stderr_text();
  echo.signal(SIGSTOP);

  std::chrono::nanoseconds longest{0};
  std::uint64_t seq = 1;
  for (; seq < 2000; ++seq) {  // ~48 MB of 100-person frames into a reader that takes nothing
    const auto frame = tp::make_synthetic_frame("bound", seq, 100, 1);
    const auto t0 = std::chrono::steady_clock::now();
    auto st = (*pub)->publish(frame);
    longest = std::max(longest, std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::steady_clock::now() - t0));
    ASSERT_TRUE(st.ok()) << st.error().message;
  }
  // 20 ms bound; generous slack for a loaded 2-core machine, far below an unbounded wait.
  EXPECT_LT(longest, 20ms + 250ms)
      << "publish blocked for " << std::chrono::duration<double, std::milli>(longest).count()
      << " ms";
  EXPECT_EQ((*pub)->counters().frames_dropped, 0u);

  // The subscriber resumes and gets frames published after it woke up.
  echo.signal(SIGCONT);
  const std::uint64_t resumed_from = seq + 1000;
  bool caught_up = false;
  std::thread more([&] {
    for (std::uint64_t s = resumed_from; s < resumed_from + 200; ++s) {
      (void)(*pub)->publish(tp::make_synthetic_frame("bound", s, 1, 1));
      std::this_thread::sleep_for(10ms);
    }
  });
  while (auto line = echo.read_line(20s)) {
    if (nlohmann::json::parse(*line)["seq"].get<std::uint64_t>() >= resumed_from) {
      caught_up = true;
      break;
    }
  }
  more.join();
  EXPECT_TRUE(caught_up) << echo.stderr_text();
}

}  // namespace

namespace {

// True once every thread of `pid` is stopped (state T in /proc/<pid>/task/*/stat).
bool all_threads_stopped(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const std::string tasks = "/proc/" + std::to_string(pid) + "/task";
  while (std::chrono::steady_clock::now() < deadline) {
    bool all = true, any = false;
    std::error_code ec;
    for (const auto& task : std::filesystem::directory_iterator(tasks, ec)) {
      std::ifstream stat(task.path() / "stat");
      std::string line;
      std::getline(stat, line);
      const auto close = line.rfind(')');  // the command name may contain spaces
      any = true;
      if (close == std::string::npos || close + 2 >= line.size() || line[close + 2] != 'T') {
        all = false;
        break;
      }
    }
    if (any && all) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

// A real DDS timeout: a reliable reader that stopped (SIGSTOP) never acknowledges, so flush()'s
// dds_wait_for_acks runs out. Catches the timeout being reported with a code the caller must
// re-pick (it used to be chosen at each call site) or one that maps to exit 2 ("bad input").
TEST(TransportTimeout, UnacknowledgedFlushIsTimeoutAndExitsOne) {
  auto o = loopback_options(unique_topic("acks"));
  o.qos.reliability = tp::Reliability::kReliable;
  auto pub = tp::PosePublisher::create(o);
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  PipedChild echo(mvpctl("echo", o, {"--json", "--reliability", "reliable"}));
  auto matched = (*pub)->wait_for_subscribers(1, 20s);
  ASSERT_TRUE(matched.ok()) << matched.error().message;
  ASSERT_TRUE(*matched) << echo.stderr_text();
  // One frame delivered and acknowledged first: Cyclone does not hold a writer up for a reader
  // that has never answered a heartbeat, so the reader must be known to be responsive.
  ASSERT_TRUE((*pub)->publish(tp::make_synthetic_frame("acks", 1, 1, 1)).ok());
  ASSERT_TRUE(echo.read_line(20s)) << echo.stderr_text();
  const auto first = (*pub)->flush(20s);
  ASSERT_TRUE(first.ok()) << first.error().message;
  echo.signal(SIGSTOP);
  // kill() returns before every thread of the child has stopped; a DDS receive thread still
  // running could acknowledge. Publish only once all of them are in state T.
  ASSERT_TRUE(all_threads_stopped(echo.pid(), 10s)) << "the echo child did not stop";
  ASSERT_TRUE((*pub)->publish(tp::make_synthetic_frame("acks", 2, 1, 1)).ok());
  const auto st = (*pub)->flush(300ms);
  echo.signal(SIGCONT);
  ASSERT_FALSE(st.ok()) << "a stopped reader acknowledged the frame";
  EXPECT_EQ(st.error().code, mvpd::ErrorCode::kTimeout) << st.error().message;
  EXPECT_EQ(mvpd::exit_status(st.error()), mvpd::kExitFailure);
}

}  // namespace
