// In-process tests of mvpd::transport: option validation, error reporting of bad Cyclone
// configuration, the C++ <-> wire conversion through a real DDS participant, and the reader's
// interrupt/callback machinery. Cross-process behaviour is in transport_process_test.cpp.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <dds/dds.h>

#include <cmath>
#include <limits>

#include "child.hpp"
#include "convert.hpp"  // transport/src: from_wire() on hand-made wire samples
#include "mvpd/transport/publisher.hpp"
#include "mvpd/transport/subscriber.hpp"
#include "mvpd/transport/synthetic.hpp"
#include "mvpd_test/process.hpp"

namespace tp = mvpd::transport;
using namespace std::chrono_literals;
using mvpd_test::loopback_options;
using mvpd_test::unique_topic;

namespace {

struct BadOption {
  const char* name;
  void (*mutate)(tp::Options&);
  const char* expected;  // substring of the message: names the field
};
// Names the case in test output instead of dumping its bytes.
void PrintTo(const BadOption& c, std::ostream* os) {
  *os << c.name;
}

class ValidateRejects : public ::testing::TestWithParam<BadOption> {};

// Catches a bad value reaching DDS (crash, hang or an obscure DDS error) instead of one clear
// message naming the field.
TEST_P(ValidateRejects, NamesTheField) {
  tp::Options o;
  GetParam().mutate(o);
  auto st = tp::validate(o);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, mvpd::ErrorCode::kInvalidInput);
  EXPECT_NE(st.error().message.find(GetParam().expected), std::string::npos) << st.error().message;
  // create() validates too: the same error, and no participant is made.
  auto pub = tp::PosePublisher::create(o);
  ASSERT_FALSE(pub.ok());
  EXPECT_EQ(pub.error().message, st.error().message);
}

INSTANTIATE_TEST_SUITE_P(
    Options, ValidateRejects,
    ::testing::Values(
        BadOption{"domain_negative", [](tp::Options& o) { o.domain = -1; }, "transport.domain"},
        BadOption{"domain_too_big", [](tp::Options& o) { o.domain = 233; }, "transport.domain"},
        BadOption{"empty_topic", [](tp::Options& o) { o.pose_topic = ""; }, "pose_topic"},
        BadOption{"topic_space", [](tp::Options& o) { o.pose_topic = "a b"; }, "pose_topic"},
        BadOption{"topic_digit", [](tp::Options& o) { o.skeleton_topic = "1x"; }, "skeleton_topic"},
        BadOption{"same_topics", [](tp::Options& o) { o.status_topic = o.pose_topic; },
                  "must differ"},
        BadOption{"depth_zero", [](tp::Options& o) { o.qos.history_depth = 0; }, "history_depth"},
        BadOption{"deadline_negative", [](tp::Options& o) { o.qos.deadline_ms = -1; },
                  "deadline_ms"},
        BadOption{"liveliness_nan", [](tp::Options& o) { o.qos.liveliness_ms = 0.0 / 0.0; },
                  "liveliness_ms"},
        BadOption{"timeout_zero", [](tp::Options& o) { o.publish_timeout_ms = 0; },
                  "publish_timeout_ms"},
        BadOption{"timeout_huge", [](tp::Options& o) { o.publish_timeout_ms = 5000; },
                  "publish_timeout_ms"}),
    [](const auto& info) { return std::string(info.param.name); });

// Catches accepting an unknown QoS word silently (e.g. as best effort).
TEST(TransportOptions, ParsesReliabilityWords) {
  EXPECT_EQ(*tp::parse_reliability("reliable"), tp::Reliability::kReliable);
  EXPECT_EQ(*tp::parse_reliability("best_effort"), tp::Reliability::kBestEffort);
  EXPECT_EQ(*tp::parse_reliability("best-effort"), tp::Reliability::kBestEffort);
  auto bad = tp::parse_reliability("sometimes");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("'sometimes'"), std::string::npos);
}

// Catches the ROS 2 switch not changing the wire names (ROS 2 nodes would not see the stream).
TEST(TransportOptions, Ros2PrefixesTopicNames) {
  tp::Options o;
  EXPECT_EQ(tp::dds_topic_name(o, o.pose_topic), "mvpd/poses");
  o.ros2_compatible = true;
  EXPECT_EQ(tp::dds_topic_name(o, o.pose_topic), "rt/mvpd/poses");
}

struct BadXml {
  const char* name;
  const char* xml;
  mvpd::ErrorCode code;
  const char* expected;
};
// Names the case in test output instead of dumping its bytes.
void PrintTo(const BadXml& c, std::ostream* os) {
  *os << c.name;
}

class CycloneXmlRejected : public ::testing::TestWithParam<BadXml> {};

// Catches a malformed or unknown Cyclone configuration crashing, hanging, or failing with a
// bare "Error" instead of Cyclone's own reason.
TEST_P(CycloneXmlRejected, WithCyclonesReason) {
  // A domain id no other test in this process uses, so the XML is really parsed here.
  static int next_domain = 200;
  auto o = loopback_options(unique_topic("xml"), next_domain++);
  o.cyclonedds_xml = GetParam().xml;
  auto reader = tp::PoseReader::create(o);
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.error().code, GetParam().code);
  EXPECT_NE(reader.error().message.find(GetParam().expected), std::string::npos)
      << reader.error().message;
  EXPECT_EQ(reader.error().message.find('\n'), std::string::npos) << "one line";
}

INSTANTIATE_TEST_SUITE_P(
    Xml, CycloneXmlRejected,
    ::testing::Values(
        BadXml{"truncated", "<CycloneDDS><Domain", mvpd::ErrorCode::kInvalidInput, "parser error"},
        BadXml{"unknown_element",
               "<CycloneDDS><Domain id=\"any\"><Bogus>1</Bogus></Domain>"
               "</CycloneDDS>",
               mvpd::ErrorCode::kInvalidInput, "Bogus: unknown element"},
        BadXml{"bad_value",
               "<CycloneDDS><Domain id=\"any\"><General><MaxMessageSize>abc</MaxMessageSize>"
               "</General></Domain></CycloneDDS>",
               mvpd::ErrorCode::kInvalidInput, "invalid value"},
        BadXml{"missing_file", "/nonexistent/cyclonedds.xml", mvpd::ErrorCode::kInvalidInput,
               "neither inline XML"},
        BadXml{"missing_file_uri", "file:///nonexistent/cyclonedds.xml", mvpd::ErrorCode::kNotFound,
               "does not exist"}),
    [](const auto& info) { return std::string(info.param.name); });

// Catches a config file path not being passed through (only inline XML working).
TEST(CycloneXml, FileIsPassedThrough) {
  mvpd_test::TempDir dir;
  const std::string path = dir.write("cyclonedds.xml", tp::kLoopbackXml);
  auto o = loopback_options(unique_topic("xmlfile"), 199);
  o.cyclonedds_xml = path;
  auto reader = tp::PoseReader::create(o);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
}

// Catches field mix-ups in the C++ <-> C conversion of every type (a swapped float, a lost
// string, joints of one person attributed to another), with real DDS serialisation.
TEST(TransportRoundTrip, AllTypesSurviveDds) {
  auto o = loopback_options(unique_topic("roundtrip"));
  o.qos.reliability = tp::Reliability::kReliable;
  o.qos.history_depth = 16;
  auto reader = tp::PoseReader::create(o, tp::ReaderTopics{true, true});
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  auto pub = tp::PosePublisher::create(o);
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  ASSERT_TRUE(*(*pub)->wait_for_subscribers(1, 10s));

  tp::PoseFrame frame = tp::make_synthetic_frame("rig-ü", 42, 7, 123456789);
  frame.persons[3].joints.resize(3);  // persons need not have equal joint counts
  frame.persons[5].joints.clear();
  // Every track state, distinct ages (the field after the one-byte state: alignment mix-ups).
  frame.persons[0].id = 0;
  frame.persons[0].state = tp::TrackState::kUntracked;
  frame.persons[0].age_s = 0;
  frame.persons[1].state = tp::TrackState::kTentative;
  frame.persons[1].age_s = 0.125f;
  frame.persons[2].state = tp::TrackState::kCoasting;
  frame.persons[2].age_s = 3.75f;
  frame.persons[4].id = 4000000000u;
  frame.persons[4].age_s = 86400.5f;
  frame.publish_ns = 987654321;
  tp::Skeleton skeleton = tp::shelf14_skeleton("rig-ü");
  tp::PipelineStatus status;
  status.rig = "rig-ü";
  status.stamp_ns = 5;
  status.state = "degraded";
  status.cameras = {{"cam0", 29.5f, 1000, 3}, {"cam1", 30.0f, 1001, 0}};
  status.sync_drops = 7;
  status.inference_fps = 4.5f;
  status.inference_p50_ms = 180.25f;
  status.inference_p99_ms = 250.5f;
  status.frames_published = 999;
  status.publish_drops = 2;

  ASSERT_TRUE((*pub)->publish_skeleton(skeleton).ok());
  ASSERT_TRUE((*pub)->publish(frame).ok());

  auto got_skeleton = (*reader)->take_skeleton(10s);
  ASSERT_TRUE(got_skeleton.ok() && *got_skeleton);
  EXPECT_EQ(**got_skeleton, skeleton);
  auto got = (*reader)->take_frame(10s);
  ASSERT_TRUE(got.ok() && *got);
  EXPECT_TRUE((*got)->frame.same_content(frame));
  const auto& persons = (*got)->frame.persons;
  ASSERT_EQ(persons.size(), 7u);
  EXPECT_EQ(persons[0].state, tp::TrackState::kUntracked);
  EXPECT_EQ(persons[1].state, tp::TrackState::kTentative);
  EXPECT_EQ(persons[1].age_s, 0.125f);
  EXPECT_EQ(persons[2].state, tp::TrackState::kCoasting);
  EXPECT_EQ(persons[2].age_s, 3.75f);
  EXPECT_EQ(persons[3].state, tp::TrackState::kConfirmed);
  EXPECT_EQ(persons[4].id, 4000000000u);
  EXPECT_EQ(persons[4].age_s, 86400.5f);
  EXPECT_EQ((*reader)->rejected_frames(), 0u);
  EXPECT_EQ((*got)->frame.publish_ns, 987654321);
  EXPECT_GT((*got)->receive_ns, 0);

  // Status is best effort: publish until one arrives (the reader is matched already).
  std::optional<tp::PipelineStatus> got_status;
  for (int i = 0; i < 50 && !got_status; ++i) {
    ASSERT_TRUE((*pub)->publish_status(status).ok());
    auto s = (*reader)->take_status(100ms);
    ASSERT_TRUE(s.ok());
    got_status = *s;
  }
  ASSERT_TRUE(got_status);
  EXPECT_EQ(got_status->rig, status.rig);
  EXPECT_EQ(got_status->state, "degraded");
  ASSERT_EQ(got_status->cameras.size(), 2u);
  EXPECT_EQ(got_status->cameras[0].name, "cam0");
  EXPECT_EQ(got_status->cameras[0].fps, 29.5f);
  EXPECT_EQ(got_status->cameras[0].drops, 3u);
  EXPECT_EQ(got_status->cameras[1].frames, 1001u);
  EXPECT_EQ(got_status->sync_drops, 7u);
  EXPECT_EQ(got_status->inference_p50_ms, 180.25f);
  EXPECT_EQ(got_status->inference_p99_ms, 250.5f);
  EXPECT_EQ(got_status->publish_drops, 2u);
  EXPECT_EQ((*pub)->counters().frames_published, 1u);
}

// A hand-made wire frame of `persons` persons of one joint, person 0 with `state` and `age_s`.
struct WireFrame {
  mvpd_msgs_msg_dds__Joint_ joint{1, 2, 3, 0.5f};
  std::vector<mvpd_msgs_msg_dds__Person_> persons;
  mvpd_msgs_msg_dds__PoseFrame_ frame{};
  char rig[4] = "raw";

  WireFrame(std::uint64_t seq, std::uint8_t state, float age_s) {
    persons.resize(2);
    for (auto& p : persons) {
      p.score = 0.5f;
      p.id = 1;
      p.state = 2;
      p.age_s = 1;
      p.joints._length = p.joints._maximum = 1;
      p.joints._buffer = &joint;
      p.joints._release = false;
    }
    persons[1].id = 2;
    persons[0].state = state;
    persons[0].age_s = age_s;
    frame.rig = rig;
    frame.seq = seq;
    frame.skeleton_id = tp::kSkeletonPanoptic15;
    frame.persons._length = frame.persons._maximum = static_cast<std::uint32_t>(persons.size());
    frame.persons._buffer = persons.data();
    frame.persons._release = false;
  }
};

// Catches an unknown track state (a newer publisher, a broken writer) or an impossible age
// passing into the C++ enum unchecked (an enum value no switch handles, `echo` printing garbage),
// and the refusal not naming the frame, the person and the value.
TEST(TransportConvert, RefusesUnknownTrackStateAndBadAge) {
  for (std::uint8_t state = 0; state <= tp::kMaxTrackState; ++state) {
    WireFrame w(5, state, 2.5f);
    auto f = tp::detail::from_wire(w.frame);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_EQ(static_cast<int>(f->persons[0].state), state);
    EXPECT_EQ(f->persons[0].age_s, 2.5f);
  }
  WireFrame bad_state(5, 4, 1.0f);
  auto f = tp::detail::from_wire(bad_state.frame);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().code, mvpd::ErrorCode::kInvalidInput);
  EXPECT_EQ(f.error().message, "pose frame 5: person 0 has unknown track state 4 (expected 0..3)");
  for (float age :
       {-1.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    WireFrame bad_age(6, 2, age);
    auto g = tp::detail::from_wire(bad_age.frame);
    ASSERT_FALSE(g.ok()) << age;
    EXPECT_NE(g.error().message.find("pose frame 6: person 0 has track age"), std::string::npos)
        << g.error().message;
  }
  WireFrame second(7, 2, 1.0f);
  second.persons[1].state = 255;
  auto h = tp::detail::from_wire(second.frame);
  ASSERT_FALSE(h.ok());
  EXPECT_NE(h.error().message.find("person 1 has unknown track state 255"), std::string::npos)
      << h.error().message;
}

// Catches a refused sample over real DDS stopping the stream (take_frame() failing or returning
// nothing although a good frame follows), being returned anyway, or not being counted.
TEST(TransportReader, BadTrackStateIsDroppedAndCounted) {
  auto o = loopback_options(unique_topic("badstate"));
  o.qos.reliability = tp::Reliability::kReliable;
  o.qos.history_depth = 16;
  auto reader = tp::PoseReader::create(o, tp::ReaderTopics{false, false});
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  // A raw writer with the generated C type: PosePublisher cannot send a bad state. The reader
  // made the domain with the loopback XML; this participant joins it.
  const dds_entity_t pp = dds_create_participant(o.domain, nullptr, nullptr);
  ASSERT_GT(pp, 0);
  const std::string name = tp::dds_topic_name(o, o.pose_topic);
  const dds_entity_t topic =
      dds_create_topic(pp, &mvpd_msgs_msg_dds__PoseFrame__desc, name.c_str(), nullptr, nullptr);
  ASSERT_GT(topic, 0);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 16);
  const dds_entity_t writer = dds_create_writer(pp, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(writer, 0);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while ((*reader)->matched_publishers() < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(10ms);
  ASSERT_EQ((*reader)->matched_publishers(), 1);

  WireFrame bad(1, 7, 1.0f), nan_age(2, 2, std::numeric_limits<float>::quiet_NaN()),
      good(3, 3, 0.5f);
  ASSERT_EQ(dds_write(writer, &bad.frame), DDS_RETCODE_OK);
  ASSERT_EQ(dds_write(writer, &nan_age.frame), DDS_RETCODE_OK);
  ASSERT_EQ(dds_write(writer, &good.frame), DDS_RETCODE_OK);
  auto got = (*reader)->take_frame(10s);
  ASSERT_TRUE(got.ok()) << got.error().message;
  ASSERT_TRUE(*got);
  EXPECT_EQ((*got)->frame.seq, 3u);
  EXPECT_EQ((*got)->frame.persons[0].state, tp::TrackState::kCoasting);
  EXPECT_EQ((*got)->frame.persons[0].age_s, 0.5f);
  EXPECT_EQ((*reader)->rejected_frames(), 2u);
  dds_delete(pp);
}

// Catches interrupt() not waking a reader blocked without timeout (a tool that cannot be
// stopped by SIGINT, a PoseSubscriber destructor that hangs).
TEST(TransportReader, InterruptWakesBlockedTake) {
  auto reader = tp::PoseReader::create(loopback_options(unique_topic("interrupt")));
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  std::thread waker([&] {
    std::this_thread::sleep_for(200ms);
    (*reader)->interrupt();
  });
  auto got = (*reader)->take_frame(std::chrono::nanoseconds::max());
  waker.join();
  ASSERT_TRUE(got.ok());
  EXPECT_FALSE(*got);
  // Later calls return at once, even with an infinite timeout.
  auto again = (*reader)->take_frame(std::chrono::nanoseconds::max());
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(*again);
}

// Catches a timeout that is not honoured (take_frame returning early or never).
TEST(TransportReader, TakeTimesOutWithoutData) {
  auto reader = tp::PoseReader::create(loopback_options(unique_topic("timeout")));
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  const auto t0 = std::chrono::steady_clock::now();
  auto got = (*reader)->take_frame(300ms);
  const auto waited = std::chrono::steady_clock::now() - t0;
  ASSERT_TRUE(got.ok());
  EXPECT_FALSE(*got);
  EXPECT_GE(waited, 290ms);
}

// Catches the callback API losing frames or skeletons, calling back after destruction, or a
// destructor that does not stop its thread.
TEST(TransportSubscriber, CallbacksGetFramesAndSkeleton) {
  auto o = loopback_options(unique_topic("callback"));
  o.qos.reliability = tp::Reliability::kReliable;
  o.qos.history_depth = 64;
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::uint64_t> seqs;
  int skeletons = 0;
  auto sub = tp::PoseSubscriber::create(
      o,
      [&](const tp::ReceivedFrame& f) {
        std::lock_guard<std::mutex> lock(mutex);
        seqs.push_back(f.frame.seq);
        cv.notify_all();
      },
      [&](const tp::Skeleton& s) {
        std::lock_guard<std::mutex> lock(mutex);
        if (s.name == "panoptic15") ++skeletons;
        cv.notify_all();
      });
  ASSERT_TRUE(sub.ok()) << sub.error().message;
  auto pub = tp::PosePublisher::create(o);
  ASSERT_TRUE(pub.ok());
  ASSERT_TRUE(*(*pub)->wait_for_subscribers(1, 10s));
  ASSERT_TRUE((*pub)->publish_skeleton(tp::panoptic15_skeleton("r")).ok());
  for (std::uint64_t i = 0; i < 20; ++i) {
    ASSERT_TRUE((*pub)->publish(tp::make_synthetic_frame("r", i, 2, 1)).ok());
  }
  {
    std::unique_lock<std::mutex> lock(mutex);
    ASSERT_TRUE(cv.wait_for(lock, 10s, [&] { return seqs.size() == 20 && skeletons == 1; }));
  }
  sub->reset();  // joins
  std::lock_guard<std::mutex> lock(mutex);
  for (std::uint64_t i = 0; i < 20; ++i) EXPECT_EQ(seqs[i], i);
}

// Catches synthetic frames that are not reproducible (receivers could not verify them).
TEST(TransportSynthetic, DeterministicPerSeq) {
  auto a = tp::make_synthetic_frame("r", 12345, 100, 1);
  auto b = tp::make_synthetic_frame("r", 12345, 100, 1);
  auto c = tp::make_synthetic_frame("r", 12346, 100, 1);
  EXPECT_TRUE(a.same_content(b));
  EXPECT_FALSE(a.persons == c.persons);
  ASSERT_EQ(a.persons.size(), 100u);
  EXPECT_EQ(a.persons[99].joints.size(), 15u);
  EXPECT_EQ(a.persons[99].id, 100u);
  // What a tracker publishes: ids >= 1 and confirmed tracks.
  for (const auto& p : a.persons) {
    EXPECT_GE(p.id, 1u);
    EXPECT_EQ(p.state, tp::TrackState::kConfirmed);
    EXPECT_EQ(p.age_s, a.persons[0].age_s);
  }
  EXPECT_GT(a.persons[0].age_s, 0.0f);
  EXPECT_EQ(std::string(tp::to_string(tp::TrackState::kCoasting)), "coasting");
  EXPECT_EQ(std::string(tp::to_string(static_cast<tp::TrackState>(9))), "invalid");
}

}  // namespace
