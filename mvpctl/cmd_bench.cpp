// mvpctl bench: per-stage inference timing and peak memory over views x query instances.
// Each configuration runs in a forked child (the parent never touches LibTorch before forking),
// so its peak resident memory is that child's own ru_maxrss.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "mvpd/base/exit_code.hpp"
#include "mvpd/base/unique_fd.hpp"
#include "mvpd/cli/output.hpp"
#include "mvpd/inference/bench.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::cli {
namespace {

namespace inf = mvpd::inference;

struct BenchArgs {
  std::string model_config, checkpoint, device = "cpu", json;
  std::vector<int> views{1, 2, 3, 4, 5, 6, 7, 8};
  std::vector<int> instances{10};
  int iterations = 3;
  int threads = 0;
  int width = 1920, height = 1080;
  bool half = false, bf16 = false, device_preprocess = false;
  int contend = 0;  // busy processes running beside the timed runs
  int profile = 0;  // top operators per stage to print (0: no profiling)
};

// --contend N: N processes that each keep one core busy (a shell loop, so the load is another
// process as on a real host) from before a case's child starts until its result is in.
// Owned: the destructor kills and reaps them.
class BusyProcesses {
 public:
  explicit BusyProcesses(int count) {
    for (int i = 0; i < count; ++i) {
      pid_t pid = -1;
      char sh[] = "/bin/sh", c[] = "-c", loop[] = "while :; do :; done";
      char* argv[] = {sh, c, loop, nullptr};
      if (::posix_spawn(&pid, "/bin/sh", nullptr, nullptr, argv, environ) != 0) {
        fail(kExitFailure, "--contend: cannot start a busy process (/bin/sh)");
      }
      pids_.push_back(pid);
    }
  }
  BusyProcesses(const BusyProcesses&) = delete;
  BusyProcesses& operator=(const BusyProcesses&) = delete;
  ~BusyProcesses() {
    for (pid_t pid : pids_) ::kill(pid, SIGKILL);
    for (pid_t pid : pids_) ::waitpid(pid, nullptr, 0);
  }

 private:
  std::vector<pid_t> pids_;
};

struct CaseOutcome {
  bool ok = false;
  std::string error;
  int exit = kExitFailure;  // exit_status() of the child's error
  inf::BenchResult result;
  long peak_rss_kb = 0;
};

// Runs one case in a child process; the result comes back over a pipe as JSON.
CaseOutcome run_case(const inf::ModelConfig& cfg, const inf::BenchCase& bc) {
  CaseOutcome out;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    out.error = "pipe() failed";
    return out;
  }
  UniqueFd read_end(fds[0]), write_end(fds[1]);
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    out.error = "fork() failed";
    return out;
  }
  if (pid == 0) {
    read_end.reset();
    nlohmann::json j;
    auto r = inf::run_benchmark(cfg, bc);
    if (r.ok()) {
      auto stage = [](const inf::StageTimes& t) {
        return nlohmann::json{{"preprocess", t.preprocess_ms},
                              {"backbone", t.backbone_ms},
                              {"decoder", t.decoder_ms},
                              {"postprocess", t.postprocess_ms},
                              {"total", t.total_ms}};
      };
      j = {{"median", stage(r->median)},
           {"min", stage(r->min)},
           {"persons", r->persons},
           {"arena_misses", r->arena_misses_per_run},
           {"arena_hits", r->arena_hits_per_run}};
      nlohmann::json ops = nlohmann::json::array();
      for (const auto& op : r->profile)
        ops.push_back(
            {{"stage", op.stage}, {"op", op.op}, {"calls", op.calls}, {"self_ms", op.self_ms}});
      j["profile"] = ops;
    } else {
      j = {{"error", r.error().message}, {"exit", exit_status(r.error())}};
    }
    const std::string s = j.dump();
    ssize_t off = 0;
    while (off < static_cast<ssize_t>(s.size())) {
      const ssize_t n = ::write(write_end.get(), s.data() + off, s.size() - off);
      if (n <= 0) break;
      off += n;
    }
    write_end.reset();
    ::_exit(0);
  }
  write_end.reset();  // the child's copy is the only writer: EOF when it exits
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = ::read(read_end.get(), buf, sizeof buf)) > 0;) text.append(buf, n);
  read_end.reset();
  int status = 0;
  struct rusage usage {};
  ::wait4(pid, &status, 0, &usage);
  out.peak_rss_kb = usage.ru_maxrss;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || text.empty()) {
    out.error = "benchmark child process failed";
    return out;
  }
  auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    out.error = "benchmark child returned malformed output";
  } else if (j.contains("error")) {
    out.error = j["error"].get<std::string>();
    out.exit = j.value("exit", kExitFailure);
  } else {
    auto stage = [](const nlohmann::json& s) {
      inf::StageTimes t;
      t.preprocess_ms = s["preprocess"];
      t.backbone_ms = s["backbone"];
      t.decoder_ms = s["decoder"];
      t.postprocess_ms = s["postprocess"];
      t.total_ms = s["total"];
      return t;
    };
    out.result.median = stage(j["median"]);
    out.result.min = stage(j["min"]);
    out.result.persons = j["persons"];
    out.result.arena_misses_per_run = j["arena_misses"];
    out.result.arena_hits_per_run = j["arena_hits"];
    for (const auto& op : j["profile"])
      out.result.profile.push_back({op["stage"], op["op"], op["calls"], op["self_ms"]});
    out.ok = true;
  }
  return out;
}

void run_bench(const BenchArgs& a) {
  auto cfg = inf::load_official_config(a.model_config);
  if (!cfg.ok()) fail(cfg.error());
  if (a.iterations < 1) fail(kExitBadInput, "--iterations must be at least 1");
  if (a.contend < 0 || a.contend > 256) fail(kExitBadInput, "--contend must be 0..256");
  if (a.contend > 0) std::printf("contention: %d busy process(es) beside every case\n", a.contend);
  if (const char* policy = std::getenv("OMP_WAIT_POLICY"))
    std::printf("OMP_WAIT_POLICY=%s\n", policy);
  nlohmann::json all = nlohmann::json::array();
  std::vector<std::pair<std::string, inf::BenchResult>> profiles;
  std::printf(
      "| views | instances | preprocess ms | backbone ms | decoder ms | postprocess ms | total ms "
      "| peak RSS MiB | new maps/run |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int v : a.views) {
    for (int n : a.instances) {
      inf::BenchCase bc;
      bc.views = v;
      bc.instances = n;
      bc.iterations = a.iterations;
      bc.raw_width = a.width;
      bc.raw_height = a.height;
      bc.checkpoint = a.checkpoint;
      bc.options.device = a.device;
      bc.options.threads =
          a.threads > 0 ? a.threads
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      bc.options.half = a.half;
      bc.options.bf16 = a.bf16;
      bc.options.device_preprocess = a.device_preprocess;
      bc.profile = a.profile > 0;
      CaseOutcome o;
      {
        BusyProcesses load(a.contend);
        o = run_case(cfg.value(), bc);
      }
      if (!o.ok)
        fail(o.exit, "bench views=" + std::to_string(v) + " instances=" + std::to_string(n) + ": " +
                         o.error);
      const auto& t = o.result.median;
      // new maps/run: large CPU blocks the arena had to map per timed run (0 in steady state;
      // 0 too on other devices, whose memory is not the arena's).
      std::printf("| %d | %d | %.1f | %.1f | %.1f | %.2f | %.1f | %.0f | %.1f |\n", v, n,
                  t.preprocess_ms, t.backbone_ms, t.decoder_ms, t.postprocess_ms, t.total_ms,
                  o.peak_rss_kb / 1024.0, o.result.arena_misses_per_run);
      std::fflush(stdout);
      all.push_back({{"views", v},
                     {"instances", n},
                     {"median_ms",
                      {{"preprocess", t.preprocess_ms},
                       {"backbone", t.backbone_ms},
                       {"decoder", t.decoder_ms},
                       {"postprocess", t.postprocess_ms},
                       {"total", t.total_ms}}},
                     {"min_total_ms", o.result.min.total_ms},
                     {"arena_new_maps_per_run", o.result.arena_misses_per_run},
                     {"arena_reuses_per_run", o.result.arena_hits_per_run},
                     {"peak_rss_kb", o.peak_rss_kb}});
      if (a.profile > 0) {
        nlohmann::json ops = nlohmann::json::array();
        for (const auto& op : o.result.profile)
          ops.push_back(
              {{"stage", op.stage}, {"op", op.op}, {"calls", op.calls}, {"self_ms", op.self_ms}});
        all.back()["profile"] = ops;
        profiles.push_back(
            {"views=" + std::to_string(v) + " instances=" + std::to_string(n), o.result});
      }
    }
  }
  // The operator tables follow the stage table, so that one stays a single Markdown table.
  for (const auto& [label, result] : profiles) {
    std::printf(
        "\nprofile %s (self time per timed run, LibTorch's CPU profiler, top %d per stage)\n",
        label.c_str(), a.profile);
    std::printf(
        "| stage | operator | calls | self ms | share of stage |\n|---|---|---:|---:|---:|\n");
    std::map<std::string, double> stage_total;
    for (const auto& op : result.profile) stage_total[op.stage] += op.self_ms;
    for (const auto& [stage, total] : stage_total) {
      int shown = 0;
      for (const auto& op : result.profile) {
        if (op.stage != stage || shown++ >= a.profile) continue;
        std::printf("| %s | %s | %.0f | %.2f | %.0f %% |\n", stage.c_str(), op.op.c_str(), op.calls,
                    op.self_ms, total > 0 ? 100.0 * op.self_ms / total : 0.0);
      }
      std::printf("| %s | (all operators) | | %.2f | 100 %% |\n", stage.c_str(), total);
    }
  }
  if (!a.json.empty()) write_output(a.json, all.dump(2) + "\n", "--json");
}

}  // namespace

void add_bench_commands(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand("bench", describe("bench"));
  cmd->add_option("--model-config", a->model_config, "official MvP config YAML (the architecture)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--checkpoint", a->checkpoint,
                  "weights to use (default: random weights; "
                  "then any --views/--instances work)");
  cmd->add_option("--views", a->views, "view counts to time (e.g. 1,2,5)")->delimiter(',');
  cmd->add_option("--instances", a->instances, "query instance counts (e.g. 10,50,100)")
      ->delimiter(',');
  cmd->add_option("--iterations", a->iterations, "timed runs per case after one warm-up")
      ->capture_default_str();
  cmd->add_option("--device", a->device, "cpu, cuda or cuda:N")->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU threads (default: all cores)");
  cmd->add_option("--width", a->width, "raw frame width")->capture_default_str();
  cmd->add_option("--height", a->height, "raw frame height")->capture_default_str();
  cmd->add_flag("--half", a->half, "CUDA: backbone in float16");
  cmd->add_flag("--bf16", a->bf16, "backbone in bfloat16 (CUDA, or a CPU with AVX512_BF16)");
  cmd->add_flag("--device-preprocess", a->device_preprocess, "crop with tensor ops on the device");
  cmd->add_option("--contend", a->contend,
                  "run N busy processes (one core each) beside the timed runs: contention");
  cmd->add_option("--profile", a->profile,
                  "also print the N operators with the most self time per stage (LibTorch's CPU "
                  "profiler on the calling thread; adds a little overhead per operator)");
  cmd->add_option("--json", a->json, "also write the results as JSON here");
  cmd->callback([a] { run_bench(*a); });
}

}  // namespace mvpd::cli
