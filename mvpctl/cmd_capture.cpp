// mvpctl record | replay-info | fake-gige (in mvpctl-capture, which links capture).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include "commands.hpp"
#include "mvpd/base/clock.hpp"
#include "mvpd/capture/ground_truth.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/capture/recording.hpp"
#include "mvpd/cli/percentile.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/cli/stop.hpp"
#ifdef MVPD_CAPTURE_HAVE_GIGE
#include "mvpd/capture/testing/fake_gige_camera.hpp"
#endif
#include "mvpd/config/load.hpp"

namespace mvpd::cli {

namespace {

namespace cap = mvpd::capture;

// SIGINT/SIGTERM as a stop request, so that a stopped recording is finished cleanly. Call before
// any capture thread starts, so that every thread inherits the blocked mask.
std::unique_ptr<SignalStop> start_signal_stop() {
  auto stop = SignalStop::start();
  if (!stop.ok()) fail(stop.error());
  return std::move(stop).value();
}

struct RecordFlags {
  std::string config;
  std::string out;
  double duration = 0;
  long frames = 0;
  std::string codec = "png";
  int jpeg_quality = 90;
};

void run_record(const RecordFlags& f) {
  if (f.duration <= 0 && f.frames <= 0)
    fail(kExitBadInput, "record: give --duration S or --frames N");
  auto codec = cap::parse_codec(f.codec);
  if (!codec.ok()) fail(kExitBadInput, "--codec: " + codec.error().message);
  if (f.jpeg_quality < 1 || f.jpeg_quality > 100)
    fail(kExitBadInput, "--jpeg-quality must be 1..100");
  const config::RigConfig rig = load_rig_or_fail(f.config, "--config");
  const auto signals = start_signal_stop();  // before any capture thread starts
  cap::PipelineOptions options;
  // A recording loses nothing it can keep.
  options.ring_policy = config::RingPolicy::kBlockProducer;
  auto pipeline = cap::CapturePipeline::create(rig, options);
  if (!pipeline.ok()) fail(pipeline.error());
  cap::CapturePipeline& p = **pipeline;
  // Synthetic rigs (and replays of recordings holding it) record their ground truth too.
  auto ground_truth = cap::make_ground_truth(rig);
  if (!ground_truth.ok()) fail(ground_truth.error());
  std::vector<cap::PersonPose> persons;
  if (Status s = p.start(); !s.ok()) fail(s.error());

  std::vector<std::string> names;
  std::vector<cap::FrameGeometry> geometry;
  for (int i = 0; i < p.num_cameras(); ++i) {
    names.push_back(p.source(i).name());
    geometry.push_back(p.source(i).geometry());
  }
  cap::RecorderOptions ro;
  ro.codec = *codec;
  ro.jpeg_quality = f.jpeg_quality;
  auto recorder = cap::Recorder::create(f.out, rig.name, config::to_yaml(rig), names, geometry, ro);
  if (!recorder.ok()) {
    p.stop();
    fail(recorder.error());
  }
  const std::int64_t start = mvpd::monotonic_ns();
  const std::int64_t end = f.duration > 0 ? start + static_cast<std::int64_t>(f.duration * 1e9) : 0;
  cap::FrameSet set;
  bool interrupted = false;
  std::optional<Error> failure;
  while (true) {
    if (f.frames > 0 && static_cast<long>((*recorder)->sets_written()) >= f.frames) break;
    if (end > 0 && mvpd::monotonic_ns() >= end) break;
    if (signals->token().stop_requested()) {
      interrupted = true;
      break;
    }
    if (!p.pop(set, 100)) {
      if (p.finished()) break;  // a replayed recording ended: nothing more will come
      continue;
    }
    const bool have_gt = *ground_truth && (*ground_truth)->poses(set.scene_index, persons);
    if (Status s = (*recorder)->write(set, have_gt ? &persons : nullptr); !s.ok()) {
      failure = s.error();
      break;
    }
  }
  const double seconds = static_cast<double>(mvpd::monotonic_ns() - start) / 1e9;
  p.stop();
  Status finished = (*recorder)->finish();
  if (failure) fail(kExitFailure, failure->message);
  if (!finished.ok()) fail(kExitFailure, finished.error().message);
  const auto sync = p.synchronizer().stats();
  std::uint64_t drops = 0, errors = 0, reconnects = 0;
  for (const auto& c : p.camera_status()) {
    drops += c.counters.drops;
    errors += c.counters.decode_errors;
    reconnects += c.counters.reconnects;
  }
  std::printf("recorded %llu frame sets from %d cameras to %s (%.1f MB, %.2f s%s)\n",
              static_cast<unsigned long long>((*recorder)->sets_written()), p.num_cameras(),
              f.out.c_str(), static_cast<double>((*recorder)->bytes_written()) / 1e6, seconds,
              interrupted ? ", interrupted" : "");
  std::printf(
      "incomplete sets dropped: %llu, camera frame drops: %llu, decode errors: %llu, "
      "reconnects: %llu, max skew %.3f ms\n",
      static_cast<unsigned long long>(sync.incomplete_sets), static_cast<unsigned long long>(drops),
      static_cast<unsigned long long>(errors), static_cast<unsigned long long>(reconnects),
      static_cast<double>(sync.skew_max_ns) / 1e6);
}

void run_replay_info(const std::string& dir, bool verify) {
  auto rec = cap::Recording::open(dir);
  if (!rec.ok()) fail(rec.error());
  cap::Recording& r = *rec;
  const auto& sets = r.sets();
  std::printf("recording: %s\n", r.dir().c_str());
  std::printf("rig: %s\n", r.rig_name().c_str());
  std::printf("cameras: %zu\n", r.cameras().size());
  for (const auto& c : r.cameras()) {
    std::printf("  %-16s %dx%d %s %s (%s)\n", c.name.c_str(), c.width, c.height,
                cap::to_string(c.format), cap::to_string(c.codec), c.file.c_str());
  }
  std::printf("frame sets: %zu\n", sets.size());
  if (!sets.empty()) {
    const double duration =
        static_cast<double>(sets.back().timestamp_ns - sets.front().timestamp_ns) / 1e9;
    std::printf("duration: %.3f s\n", duration);
    std::printf("rate: %.2f sets/s\n",
                duration > 0 ? static_cast<double>(sets.size() - 1) / duration : 0.0);
    std::vector<double> skew;
    for (const auto& s : sets) skew.push_back(static_cast<double>(s.skew_ns) / 1e6);
    double mean = 0;
    for (double v : skew) mean += v;
    mean /= static_cast<double>(skew.size());
    std::printf("skew: mean %.3f ms, p50 %.3f ms, p99 %.3f ms, max %.3f ms\n", mean,
                percentile(skew, 0.5), percentile(skew, 0.99),
                *std::max_element(skew.begin(), skew.end()));
    std::uint64_t gaps = 0;
    for (std::size_t i = 1; i < sets.size(); ++i)
      gaps += sets[i].source_index - sets[i - 1].source_index - 1;
    std::printf("sets skipped while recording: %llu\n", static_cast<unsigned long long>(gaps));
    std::printf("ground truth: %s\n",
                sets.front().ground_truth.empty()
                    ? "no"
                    : (std::to_string(sets.front().ground_truth.size()) + " persons").c_str());
  }
  if (!r.truncation_note().empty()) std::printf("truncated: %s\n", r.truncation_note().c_str());
  if (verify) {
    if (sets.empty()) {
      // Nothing to check is not a pass: an index cut before its first set leaves no frame.
      fail(kExitBadInput,
           r.dir() + ": no readable frame set to verify" +
               (r.truncation_note().empty() ? "" : " (" + r.truncation_note() + ")"));
    }
    std::vector<std::uint8_t> buf;
    for (std::size_t s = 0; s < sets.size(); ++s) {
      for (int c = 0; c < static_cast<int>(r.cameras().size()); ++c) {
        const auto& cam = r.cameras()[static_cast<std::size_t>(c)];
        buf.resize(static_cast<std::size_t>(cam.width) * cam.height *
                   cap::bytes_per_pixel(cam.format));
        Status st = r.read_frame(c, s, buf.data(), buf.size());
        if (!st.ok()) fail(kExitBadInput, st.error().message);
      }
    }
    if (r.has_checksums()) {
      std::printf("verified: every frame matches its CRC-32 and decodes\n");
    } else {
      std::printf(
          "verified: every frame decodes (this recording has no per-frame checksums: made "
          "before they were added, so the frames' bytes cannot be checked)\n");
    }
  }
}

}  // namespace

void add_capture_commands(CLI::App& app) {
  static RecordFlags record_flags;
  CLI::App* record = app.add_subcommand("record", describe("record"));
  record->add_option("--config", record_flags.config, "rig YAML file")->required();
  record->add_option("--out", record_flags.out, "new (or empty) output directory")->required();
  auto* duration = record->add_option("--duration", record_flags.duration, "seconds to record");
  auto* frames = record->add_option("--frames", record_flags.frames, "frame sets to record");
  duration->excludes(frames);
  record->add_option("--codec", record_flags.codec, "png (lossless, default) or mjpeg");
  record->add_option("--jpeg-quality", record_flags.jpeg_quality, "MJPEG quality 1..100 (90)");
  record->callback([] { run_record(record_flags); });

  static std::string info_dir;
  static bool info_verify = false;
  CLI::App* info = app.add_subcommand("replay-info", describe("replay-info"));
  info->add_option("DIR", info_dir, "recording directory")->required();
  info->add_flag("--verify", info_verify, "check every frame's CRC-32 and decode it");
  info->callback([] { run_replay_info(info_dir, info_verify); });

#ifdef MVPD_CAPTURE_HAVE_GIGE
  static std::string fake_address = "127.0.0.1";
  static std::string fake_serial = "MVPD-FAKE-0";
  static double fake_seconds = 0;
  CLI::App* fake = app.add_subcommand("fake-gige", describe("fake-gige"));
  fake->add_option("--address", fake_address, "loopback address to bind (127.0.0.1)");
  fake->add_option("--serial", fake_serial, "serial number the camera reports");
  fake->add_option("--seconds", fake_seconds,
                   "stop after this many seconds (0 = on SIGINT/SIGTERM)");
  fake->callback([] {
    // Test tool: it must never answer on a real network.
    if (fake_address.rfind("127.", 0) != 0)
      fail(kExitBadInput, "--address must be a loopback address (127.x.x.x)");
    const auto signals = start_signal_stop();
    auto cam = cap::testing::FakeGigeCamera::start(fake_address, fake_serial);
    if (!cam.ok()) fail(kExitFailure, cam.error().message);
    std::printf("fake GigE camera %s serving on %s\n", fake_serial.c_str(), fake_address.c_str());
    std::fflush(stdout);
    if (fake_seconds > 0) {
      signals->token().wait_until(
          std::chrono::steady_clock::now() +
          std::chrono::nanoseconds(static_cast<std::int64_t>(fake_seconds * 1e9)));
    } else {
      signals->token().wait();
    }
  });
#endif
}

}  // namespace mvpd::cli
