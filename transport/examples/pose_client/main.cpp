// pose_client [COUNT] [DOMAIN] [TOPIC]: prints COUNT pose frames (default 10), then exits 0.
#include <mvpd/transport/subscriber.hpp>

#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>

int main(int argc, char** argv) {
  const int count = argc > 1 ? std::atoi(argv[1]) : 10;
  mvpd::transport::Options options;  // same defaults as the rig YAML's transport section
  if (argc > 2) options.domain = std::atoi(argv[2]);
  if (argc > 3) options.pose_topic = argv[3];
  if (std::getenv("POSE_CLIENT_LOOPBACK")) options.cyclonedds_xml = mvpd::transport::kLoopbackXml;

  std::mutex mutex;
  std::condition_variable done;
  int received = 0;
  auto subscriber = mvpd::transport::PoseSubscriber::create(
      options,
      [&](const mvpd::transport::ReceivedFrame& r) {  // runs on the subscriber's thread
        std::printf("seq %llu: %zu persons\n", static_cast<unsigned long long>(r.frame.seq),
                    r.frame.persons.size());
        std::fflush(stdout);
        std::lock_guard<std::mutex> lock(mutex);
        if (++received >= count) done.notify_one();
      },
      [](const mvpd::transport::Skeleton& s) {
        std::printf("skeleton %s: %zu joints\n", s.name.c_str(), s.joint_names.size());
      });
  if (!subscriber.ok()) {
    std::fprintf(stderr, "pose_client: %s\n", subscriber.error().message.c_str());
    return 1;
  }
  std::unique_lock<std::mutex> lock(mutex);
  done.wait(lock, [&] { return received >= count; });
  return 0;  // ~PoseSubscriber stops its thread
}
