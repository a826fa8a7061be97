// The identity a pose writer announces in its DDS user data (host, pid, rig, start time) and who
// yields when two instances publish one rig. In-process publishers on a private domain.
#include "mvpd/transport/writer_identity.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "mvpd/transport/frames.hpp"
#include "mvpd/transport/publisher.hpp"
#include "mvpd/transport/subscriber.hpp"

namespace mvpd::transport {
namespace {

using namespace std::chrono_literals;

// Round trip, including a rig name with a newline (replaced, so it cannot forge a line).
// Catches an encoding the decoder does not read back.
TEST(WriterIdentity, UserDataRoundTrip) {
  WriterIdentity id{"host-a", 4242, "demo\nrig=evil", 1'700'000'000'123'456'789, ""};
  auto back = decode_user_data(encode_user_data(id));
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->host, "host-a");
  EXPECT_EQ(back->pid, 4242);
  EXPECT_EQ(back->rig, "demo rig=evil");
  EXPECT_EQ(back->start_unix_ns, id.start_unix_ns);
  EXPECT_FALSE(decode_user_data("").has_value());
  EXPECT_FALSE(decode_user_data("something else").has_value());
  EXPECT_FALSE(decode_user_data("mvpd-writer/1\nhost=x\n").has_value());  // no pid, rig, start
  EXPECT_FALSE(decode_user_data("mvpd-writer/1\npid=12x\nrig=a\nstart_ns=1\n").has_value());
}

// Exactly one of two instances is the newcomer, by start time then (host, pid, guid): catches
// both (or neither) yielding when they start in the same nanosecond.
TEST(WriterIdentity, ExactlyOneIsTheNewcomer) {
  WriterIdentity a{"h", 1, "r", 100, "aa"}, b{"h", 2, "r", 200, "bb"};
  EXPECT_TRUE(started_after(b, a));
  EXPECT_FALSE(started_after(a, b));
  b.start_unix_ns = 100;  // a tie: the larger pid yields
  EXPECT_NE(started_after(a, b), started_after(b, a));
  EXPECT_TRUE(started_after(b, a));
  EXPECT_FALSE(started_after(a, a));
  EXPECT_NE(describe(a).find("pid 1"), std::string::npos) << describe(a);
  EXPECT_NE(describe(a).find("host h"), std::string::npos) << describe(a);
}

// Two publishers of one rig (one process, two participants) find each other through DDS
// discovery, and a reader lists both matched writers' identities; a writer of another rig is
// not reported. Catches the user data not reaching discovery, the own writer counted as
// another, or the topic/rig filter missing.
TEST(WriterIdentity, DiscoveryReportsTheOtherWriterOfTheRig) {
  Options o;
  o.domain = 189;
  const auto a_id = this_process_identity("same");
  auto a = PosePublisher::create(o, a_id);
  ASSERT_TRUE(a.ok()) << a.error().message;
  auto b = PosePublisher::create(o, WriterIdentity{"other-host", 77, "same", 1, ""});
  ASSERT_TRUE(b.ok()) << b.error().message;
  auto c = PosePublisher::create(o, WriterIdentity{"h3", 78, "different", 2, ""});
  ASSERT_TRUE(c.ok()) << c.error().message;
  auto reader = PoseReader::create(o);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  std::vector<WriterIdentity> seen;
  for (int i = 0; i < 200; ++i) {  // discovery takes tens of ms; bounded at 10 s
    auto others = (*a)->other_writers_of_rig();
    ASSERT_TRUE(others.ok()) << others.error().message;
    seen = *others;
    if (!seen.empty() && (*reader)->matched_writers().size() == 3) break;
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].host, "other-host");
  EXPECT_EQ(seen[0].pid, 77);
  EXPECT_FALSE(seen[0].guid.empty());
  EXPECT_NE(seen[0].guid, (*a)->identity().guid);
  EXPECT_TRUE(started_after((*a)->identity(), seen[0]));  // b claims to have started at 1 ns
  EXPECT_EQ((*reader)->matched_writers().size(), 3u);
  // Without an identity nothing is announced or watched.
  auto plain = PosePublisher::create(o);
  ASSERT_TRUE(plain.ok());
  auto none = (*plain)->other_writers_of_rig();
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

// The daemon's failed start waits for discovery to show a duplicate instead of sleep-polling:
// with no other writer of the rig the wait runs to its deadline and returns none; once another
// publisher of the rig exists, it returns that writer before a long deadline. Catches a wait that
// returns at once (the duplicate then goes unreported) or never wakes on discovery.
TEST(WriterIdentity, WaitForOtherWritersWakesOnDiscovery) {
  Options o;
  o.domain = 183;
  auto a = PosePublisher::create(o, this_process_identity("waited"));
  ASSERT_TRUE(a.ok()) << a.error().message;
  auto start = std::chrono::steady_clock::now();
  auto none = (*a)->wait_for_other_writers_of_rig(300ms);
  ASSERT_TRUE(none.ok()) << none.error().message;
  EXPECT_TRUE(none->empty());
  EXPECT_GE(std::chrono::steady_clock::now() - start, 300ms);

  auto b = PosePublisher::create(o, WriterIdentity{"other-host", 77, "waited", 1, ""});
  ASSERT_TRUE(b.ok()) << b.error().message;
  start = std::chrono::steady_clock::now();
  auto found = (*a)->wait_for_other_writers_of_rig(60s);
  ASSERT_TRUE(found.ok()) << found.error().message;
  ASSERT_EQ(found->size(), 1u);
  EXPECT_EQ((*found)[0].host, "other-host");
  EXPECT_LT(std::chrono::steady_clock::now() - start, 60s);
}

}  // namespace
}  // namespace mvpd::transport

namespace mvpd::transport {
namespace {

// Catches mvpd crashing (SIGSEGV in dds_create_writer) on a rig name too long for USER_DATA: the
// largest identity that fits kMaxUserDataBytes creates its writers, one byte more is an error
// naming the limit, and neither crashes.
TEST(WriterIdentity, UserDataAtTheDdsLimitWorksAndBeyondIsRefused) {
  Options o;
  o.domain = 191;
  WriterIdentity id{"h", 1, "", 1, ""};
  const std::size_t overhead = encode_user_data(id).size();
  id.rig = std::string(kMaxUserDataBytes - overhead, 'r');
  ASSERT_EQ(encode_user_data(id).size(), kMaxUserDataBytes);
  auto fits = PosePublisher::create(o, id);
  ASSERT_TRUE(fits.ok()) << fits.error().message;
  id.rig += 'r';
  auto beyond = PosePublisher::create(o, id);
  ASSERT_FALSE(beyond.ok());
  EXPECT_EQ(beyond.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(beyond.error().message.find("at most 65528"), std::string::npos)
      << beyond.error().message;
  auto frames = FramePublisher::create(o, id);
  ASSERT_FALSE(frames.ok());
  EXPECT_EQ(frames.error().code, ErrorCode::kInvalidInput);
}

}  // namespace
}  // namespace mvpd::transport
