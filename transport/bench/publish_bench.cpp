// Cost of PosePublisher::publish() to its caller (the inference worker), for 1, 10 and 100
// persons: with no subscriber (conversion + serialisation only) and with one subscriber in a
// child process taking every frame over loopback (best effort and reliable). Run inside a
// private network namespace (transport/bench/bench_transport.sh does).
#include <benchmark/benchmark.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "mvpd/transport/publisher.hpp"
#include "mvpd/transport/subscriber.hpp"
#include "mvpd/transport/synthetic.hpp"

namespace tp = mvpd::transport;

namespace {

tp::Options options(bool reliable, const std::string& topic) {
  tp::Options o;
  o.pose_topic = topic;
  o.skeleton_topic = topic + "_skeleton";
  o.status_topic = topic + "_status";
  o.cyclonedds_xml = tp::kLoopbackXml;
  o.qos.reliability = reliable ? tp::Reliability::kReliable : tp::Reliability::kBestEffort;
  o.qos.history_depth = 16;
  return o;
}

// A subscriber process that takes frames until killed: this binary re-executed (a forked copy of
// a process with DDS threads running cannot use DDS).
pid_t spawn_reader(bool reliable, const std::string& topic) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/proc/self/exe", "publish_bench", "--reader", reliable ? "reliable" : "best_effort",
          topic.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int run_reader(bool reliable, const std::string& topic) {
  auto reader = tp::PoseReader::create(options(reliable, topic), tp::ReaderTopics{false, false});
  if (!reader.ok()) {
    std::fprintf(stderr, "reader: %s\n", reader.error().message.c_str());
    return 1;
  }
  while (true) (void)(*reader)->take_frame(std::chrono::seconds(1));
}

// range(0): persons; range(1): 0 = no subscriber, 1 = best-effort subscriber, 2 = reliable one.
void BM_Publish(benchmark::State& state) {
  const int persons = static_cast<int>(state.range(0));
  const int mode = static_cast<int>(state.range(1));
  const std::string topic = "bench/publish_" + std::to_string(getpid()) + "_" +
                            std::to_string(persons) + "_" + std::to_string(mode);
  const auto o = options(mode == 2, topic);
  auto pub = tp::PosePublisher::create(o);
  if (!pub.ok()) {
    state.SkipWithError(pub.error().message.c_str());
    return;
  }
  pid_t child = -1;
  if (mode > 0) {
    child = spawn_reader(mode == 2, topic);
    if (!*(*pub)->wait_for_subscribers(1, std::chrono::seconds(10))) {
      state.SkipWithError("subscriber did not match");
    }
  }
  auto frame = tp::make_synthetic_frame("bench", 0, persons, mvpd::monotonic_ns());
  for (auto _ : state) {
    ++frame.seq;
    frame.publish_ns = 0;
    auto st = (*pub)->publish(frame);
    if (!st.ok()) state.SkipWithError(st.error().message.c_str());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["dropped"] = static_cast<double>((*pub)->counters().frames_dropped);
  if (child > 0) {
    kill(child, SIGKILL);
    waitpid(child, nullptr, 0);
  }
}

BENCHMARK(BM_Publish)
    ->ArgNames({"persons", "sub"})
    ->ArgsProduct({{1, 10, 100}, {0, 1, 2}})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--reader") {
    return run_reader(std::string(argv[2]) == "reliable", argv[3]);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
