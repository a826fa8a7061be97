#include <fcntl.h>
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <filesystem>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <thread>

#include "capture_util.hpp"
#include "mvpd/capture/ground_truth.hpp"
#include "mvpd/capture/pipeline.hpp"
#include "mvpd/capture/recording.hpp"
#include "mvpd/capture/replay.hpp"
#include "mvpd_test/process.hpp"

namespace {

using namespace mvpd::capture;
namespace cap = mvpd::capture;

struct Kept {
  std::vector<std::vector<std::uint8_t>> pixels;  // per camera
  std::vector<Frame> meta;                        // stamps only (no buffer)
};

// Records `sets` sets of a small synthetic rig into dir, keeping copies of what was recorded.
std::vector<Kept> record(const std::string& dir, int cams, int sets, Codec codec) {
  auto rig = capture_test::synthetic_rig(cams, 96, 72);
  PipelineOptions po;
  po.ring_policy = cap::RingPolicy::kBlockProducer;
  auto p = CapturePipeline::create(rig, po);
  EXPECT_TRUE(p.ok());
  EXPECT_TRUE((*p)->start().ok());
  std::vector<std::string> names;
  std::vector<FrameGeometry> geom;
  for (int i = 0; i < cams; ++i) {
    names.push_back((*p)->source(i).name());
    geom.push_back((*p)->source(i).geometry());
  }
  RecorderOptions ro;
  ro.codec = codec;
  auto rec = Recorder::create(dir, "test-synthetic", "rig: {name: test}\n", names, geom, ro);
  EXPECT_TRUE(rec.ok()) << rec.error().message;
  // The recorder's consumer owns the ground truth, as `mvpctl record` does.
  auto gt = make_ground_truth(rig);
  EXPECT_TRUE(gt.ok() && *gt != nullptr);
  std::vector<PersonPose> persons;
  std::vector<Kept> kept;
  FrameSet set;
  while (static_cast<int>(kept.size()) < sets) {
    EXPECT_TRUE((*p)->pop(set, 2000));
    EXPECT_TRUE((*gt)->poses(set.scene_index, persons));
    EXPECT_TRUE((*rec)->write(set, &persons).ok());
    Kept k;
    for (const auto& f : set.frames) {
      k.pixels.emplace_back(f.data(), f.data() + f.bytes());
      Frame m;
      m.seq = f.seq;
      m.device_ts_ns = f.device_ts_ns;
      m.host_ts_ns = f.host_ts_ns;
      k.meta.push_back(std::move(m));
    }
    kept.push_back(std::move(k));
  }
  (*p)->stop();
  EXPECT_TRUE((*rec)->finish().ok());
  return kept;
}

cap::RigOptions replay_rig(const std::string& dir, int cams, bool loop = false) {
  cap::RigOptions rig;
  for (int i = 0; i < cams; ++i) {
    cap::CameraOptions c;
    c.name = "cam" + std::to_string(i);
    ReplayOptions replay;
    replay.path = dir;
    replay.realtime = false;
    replay.loop = loop;
    replay.camera = c.name;
    c.source.device = replay;
    c.calibration = capture_test::ring_camera(i, cams, 96, 72);
    rig.cameras.push_back(c);
  }
  rig.sync.ring_policy = cap::RingPolicy::kBlockProducer;
  return rig;
}

// Catches: lossy or shifted pixels, lost or altered timestamps through record -> replay: a
// replay rig must reproduce every recorded set bit-exactly with its original stamps.
TEST(Recording, LosslessReplayIsBitExactWithTimestamps) {
  mvpd_test::TempDir tmp;
  const std::string dir = tmp.file("take");
  auto kept = record(dir, 3, 20, Codec::kPng);
  auto r = Recording::open(dir);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->cameras().size(), 3u);
  ASSERT_EQ(r->sets().size(), 20u);
  EXPECT_TRUE(r->truncation_note().empty());
  EXPECT_EQ(r->sets()[0].ground_truth.size(), 3u);

  // A replay's consumer gets the recorded ground truth by the replayed set's scene index.
  auto gt = make_ground_truth(replay_rig(dir, 3));
  ASSERT_TRUE(gt.ok()) << gt.error().message;
  ASSERT_NE(*gt, nullptr) << "the recording's ground truth was not found";
  std::vector<PersonPose> persons;
  auto p = CapturePipeline::create(replay_rig(dir, 3));
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_TRUE((*p)->start().ok());
  FrameSet set;
  for (std::size_t s = 0; s < kept.size(); ++s) {
    ASSERT_TRUE((*p)->pop(set, 2000)) << "set " << s;
    EXPECT_EQ(set.scene_index, static_cast<std::int64_t>(s));
    ASSERT_TRUE((*gt)->poses(set.scene_index, persons)) << "set " << s;
    ASSERT_EQ(persons.size(), r->sets()[s].ground_truth.size());
    EXPECT_EQ(persons[0].joints[3], r->sets()[s].ground_truth[0].joints[3]);
    for (int c = 0; c < 3; ++c) {
      const Frame& f = set.frames[c];
      ASSERT_EQ(f.bytes(), kept[s].pixels[c].size());
      EXPECT_EQ(0, std::memcmp(f.data(), kept[s].pixels[c].data(), f.bytes()))
          << "set " << s << " camera " << c << " differs";
      EXPECT_EQ(f.seq, kept[s].meta[c].seq);
      EXPECT_EQ(f.device_ts_ns, kept[s].meta[c].device_ts_ns);
      EXPECT_EQ(f.host_ts_ns, kept[s].meta[c].host_ts_ns);
    }
  }
  EXPECT_FALSE((*p)->pop(set, 300)) << "replay produced more sets than recorded";
  (*p)->stop();
}

// Catches: loop mode replaying with timestamps going backwards (which the synchronizer would
// treat as unmatched frames).
TEST(Recording, LoopingReplayKeepsTimestampsIncreasing) {
  mvpd_test::TempDir tmp;
  const std::string dir = tmp.file("take");
  record(dir, 2, 5, Codec::kPng);
  auto p = CapturePipeline::create(replay_rig(dir, 2, true));
  ASSERT_TRUE(p.ok());
  ASSERT_TRUE((*p)->start().ok());
  FrameSet set;
  std::int64_t last = -1;
  for (int i = 0; i < 12; ++i) {
    ASSERT_TRUE((*p)->pop(set, 2000));
    EXPECT_GT(set.timestamp_ns, last);
    last = set.timestamp_ns;
  }
  (*p)->stop();
}

// Catches: MJPEG recordings that cannot be read back or are far from the original.
TEST(Recording, MjpegIsReadableAndClose) {
  mvpd_test::TempDir tmp;
  const std::string dir = tmp.file("take");
  auto kept = record(dir, 2, 4, Codec::kMjpeg);
  auto r = Recording::open(dir);
  ASSERT_TRUE(r.ok());
  std::vector<std::uint8_t> buf(96 * 72 * 3);
  ASSERT_TRUE(r->read_frame(1, 3, buf.data(), buf.size()).ok());
  double se = 0;
  for (std::size_t i = 0; i < buf.size(); ++i) {
    const double d = buf[i] - kept[3].pixels[1][i];
    se += d * d;
  }
  const double psnr = 10 * std::log10(255.0 * 255.0 / (se / buf.size() + 1e-9));
  EXPECT_GT(psnr, 28) << "MJPEG too lossy";
  EXPECT_LT(psnr, 99) << "MJPEG unexpectedly lossless (not encoded?)";
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
void spit(const std::string& path, const std::string& s) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << s;
}

// Catches: corrupt recordings crashing the reader or giving an error without file and place.
TEST(Recording, CorruptionGivesClearErrors) {
  mvpd_test::TempDir tmp;
  const std::string dir = tmp.file("take");
  record(dir, 2, 6, Codec::kPng);
  const std::string index = slurp(dir + "/index.jsonl");

  {  // damaged pixels in one frame: the read names the file and frame
    std::string data = slurp(dir + "/cam1.png.bin");
    auto r0 = Recording::open(dir);
    const auto& f = r0->sets()[3].frames[1];
    for (std::uint32_t i = 8; i < f.size; ++i) data[f.offset + i] = static_cast<char>(i * 7);
    spit(dir + "/cam1.png.bin", data);
    auto r = Recording::open(dir);
    ASSERT_TRUE(r.ok());
    std::vector<std::uint8_t> buf(96 * 72 * 3);
    EXPECT_TRUE(r->read_frame(1, 2, buf.data(), buf.size()).ok());
    auto s = r->read_frame(1, 3, buf.data(), buf.size());
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().message.find("cam1.png.bin: frame 3"), std::string::npos)
        << s.error().message;
  }
  {  // a malformed line in the middle of the index: error with file:line
    std::string bad = index;
    const auto second = bad.find('\n') + 1;
    bad[second + 2] = '#';
    spit(dir + "/index.jsonl", bad);
    auto r = Recording::open(dir);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("index.jsonl:2:"), std::string::npos) << r.error().message;
  }
  {  // an integer field given as a huge number (fuzz_recording found "ts": 7.8e39, which
     // nlohmann's get<int64_t>() turned into undefined behaviour): a located error, exit 2
    std::string bad = index;
    const auto ts = bad.find("\"ts\":", bad.find('\n') + 1);
    ASSERT_NE(ts, std::string::npos);
    const auto end = bad.find_first_of(",}", ts);  // keys are sorted: "ts" may come last
    bad.replace(ts, end - ts, "\"ts\":7777777777777777777777777777777777777771");
    spit(dir + "/index.jsonl", bad);
    auto r = Recording::open(dir);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, mvpd::ErrorCode::kInvalidInput);
    EXPECT_NE(r.error().message.find("index.jsonl:2:"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("ts is not an integer"), std::string::npos)
        << r.error().message;
  }
  {  // a partial last line (killed writer): the complete sets are kept
    spit(dir + "/index.jsonl", index.substr(0, index.size() - 40));
    auto r = Recording::open(dir);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->sets().size(), 5u);
    EXPECT_NE(r->truncation_note().find("partial last line"), std::string::npos);
  }
  {  // a data file cut short (power loss): sets up to the cut are kept
    spit(dir + "/index.jsonl", index);
    auto r0 = Recording::open(dir);
    const auto& f = r0->sets()[4].frames[0];
    spit(dir + "/cam0.png.bin", slurp(dir + "/cam0.png.bin").substr(0, f.offset + 10));
    auto r = Recording::open(dir);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->sets().size(), 4u);
    EXPECT_FALSE(r->truncation_note().empty());
  }
  {  // not a recording
    auto r = Recording::open(tmp.file("nothing-here"));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, mvpd::ErrorCode::kNotFound);
    spit(dir + "/recording.json",
         "{\"format\": \"mvpd-recording\", \"version\": 1, \"cameras\": 3}");
    auto m = Recording::open(dir);
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.error().message.find("recording.json"), std::string::npos);
  }
}

// One flipped byte in a frame that still decodes (or a damaged data file) must not
// pass. The recorder writes a CRC-32 per frame; a mismatch is kInvalidInput naming file and
// frame; a missing or non-regular data file is kInvalidInput (exit 2, corruption), not kIo.
TEST(Recording, ChecksumsCatchEveryFlippedByte) {
  mvpd_test::TempDir tmp;
  const std::string dir = tmp.file("take");
  record(dir, 2, 3, Codec::kPng);
  auto r0 = Recording::open(dir);
  ASSERT_TRUE(r0.ok()) << r0.error().message;
  EXPECT_TRUE(r0->has_checksums());
  for (const auto& set : r0->sets())
    for (const auto& f : set.frames) EXPECT_TRUE(f.has_crc);
  const auto f = r0->sets()[1].frames[0];
  const std::string original = slurp(dir + "/cam0.png.bin");
  // The last byte of the frame: the PNG's IEND chunk CRC, which decoders ignore.
  std::string data = original;
  data[f.offset + f.size - 1] ^= 0x01;
  spit(dir + "/cam0.png.bin", data);
  auto r = Recording::open(dir);
  ASSERT_TRUE(r.ok());
  std::vector<std::uint8_t> buf(96 * 72 * 3);
  EXPECT_TRUE(r->read_frame(0, 0, buf.data(), buf.size()).ok());
  auto s = r->read_frame(0, 1, buf.data(), buf.size());
  ASSERT_FALSE(s.ok()) << "a flipped byte passed";
  EXPECT_EQ(s.error().code, mvpd::ErrorCode::kInvalidInput);
  EXPECT_NE(s.error().message.find("cam0.png.bin: frame 1"), std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("checksum mismatch"), std::string::npos) << s.error().message;
  spit(dir + "/cam0.png.bin", original);

  std::filesystem::remove(dir + "/cam1.png.bin");
  auto missing = Recording::open(dir);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, mvpd::ErrorCode::kInvalidInput);
  EXPECT_NE(missing.error().message.find("cam1.png.bin"), std::string::npos)
      << missing.error().message;
  std::filesystem::create_directory(dir + "/cam1.png.bin");
  auto directory = Recording::open(dir);
  ASSERT_FALSE(directory.ok());
  EXPECT_NE(directory.error().message.find("a directory"), std::string::npos)
      << directory.error().message;
}

// Catches: a recorder overwriting an existing recording.
TEST(Recording, RefusesNonEmptyDirectory) {
  mvpd_test::TempDir tmp;
  spit(tmp.file("x"), "x");
  auto rec = Recorder::create(tmp.path().string(), "r", "", {"a"},
                              {FrameGeometry{8, 8, PixelFormat::kGray8, 30}}, {});
  ASSERT_FALSE(rec.ok());
  EXPECT_NE(rec.error().message.find("not empty"), std::string::npos);
}

std::size_t count_lines(const std::string& path) {
  const std::string s = slurp(path);
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
}

// Catches: a recorder killed with SIGKILL leaving an unreadable recording (index written before
// the frames, buffered index lines, a manifest written last): `mvpctl record` is killed mid-run
// and the recording must read up to its last complete set, every frame decoding.
TEST(Recording, SigkilledRecorderLeavesReadableRecording) {
  mvpd_test::TempDir tmp;
  const std::string rig = tmp.write("rig.yaml", capture_test::synthetic_rig_yaml(2, 64, 48));
  const std::string dir = tmp.file("killed");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    execl(MVPCTL_PATH, MVPCTL_PATH, "record", "--config", rig.c_str(), "--out", dir.c_str(),
          "--duration", "60", static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (count_lines(dir + "/index.jsonl") < 15 &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "recorder exited before it was killed";
  auto r = Recording::open(dir);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_GE(r->sets().size(), 15u);
  std::vector<std::uint8_t> buf(64 * 48 * 3);
  for (std::size_t s = 0; s < r->sets().size(); ++s) {
    for (int c = 0; c < 2; ++c) {
      auto st = r->read_frame(c, s, buf.data(), buf.size());
      ASSERT_TRUE(st.ok()) << st.error().message;
    }
  }
  // And the CLI agrees.
  auto info = mvpd_test::run({MVPCTL_PATH, "replay-info", dir, "--verify"});
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("frame sets: " + std::to_string(r->sets().size())), std::string::npos)
      << info.out;
}

// Catches: the recording CLI flow (record N sets, replay-info reports them) and its errors.
TEST(Recording, MvpctlRecordAndReplayInfo) {
  mvpd_test::TempDir tmp;
  const std::string rig = tmp.write("rig.yaml", capture_test::synthetic_rig_yaml(3, 64, 48));
  const std::string dir = tmp.file("take");
  auto rec =
      mvpd_test::run({MVPCTL_PATH, "record", "--config", rig, "--out", dir, "--frames", "12"});
  ASSERT_EQ(rec.exit_code, 0) << rec.err;
  EXPECT_NE(rec.out.find("recorded 12 frame sets from 3 cameras"), std::string::npos) << rec.out;
  auto info = mvpd_test::run({MVPCTL_PATH, "replay-info", dir});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("cameras: 3"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("frame sets: 12"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("ground truth: 3 persons"), std::string::npos) << info.out;
  // rig.yaml is stored and is itself a valid rig.
  auto check = mvpd_test::run({MVPCTL_PATH, "config", "check", dir + "/rig.yaml"});
  EXPECT_EQ(check.exit_code, 0) << check.err;
  // A replay rig pointing at the recording (calibrations from its rig.yaml), recorded again in
  // lossless mode, gives byte-identical camera files and identical stamps: bit-exact replay
  // through the whole CLI path.
  std::string replay_yaml = "rig: {name: replay}\ncameras:\n";
  for (int i = 0; i < 3; ++i) {
    replay_yaml += "  - name: cam" + std::to_string(i) +
                   "\n    source: {type: replay, path: " + dir +
                   ", realtime: false}\n    calibration: {file: " + dir + "/rig.yaml, camera: cam" +
                   std::to_string(i) + "}\n";
  }
  replay_yaml += "sync: {ring_policy: lossless}\n";
  const std::string replay_rig = tmp.write("replay.yaml", replay_yaml);
  auto rcheck = mvpd_test::run({MVPCTL_PATH, "config", "check", replay_rig});
  ASSERT_EQ(rcheck.exit_code, 0) << rcheck.err;
  const std::string dir2 = tmp.file("again");
  auto rerec = mvpd_test::run(
      {MVPCTL_PATH, "record", "--config", replay_rig, "--out", dir2, "--frames", "12"});
  ASSERT_EQ(rerec.exit_code, 0) << rerec.err;
  for (int i = 0; i < 3; ++i) {
    const std::string f = "/cam" + std::to_string(i) + ".png.bin";
    EXPECT_EQ(slurp(dir + f), slurp(dir2 + f)) << f << " differs after replay";
  }
  auto r1 = Recording::open(dir), r2 = Recording::open(dir2);
  ASSERT_TRUE(r1.ok() && r2.ok());
  ASSERT_EQ(r2->sets().size(), 12u);
  for (std::size_t k = 0; k < 12; ++k) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(r1->sets()[k].frames[c].seq, r2->sets()[k].frames[c].seq);
      EXPECT_EQ(r1->sets()[k].frames[c].device_ts_ns, r2->sets()[k].frames[c].device_ts_ns);
      EXPECT_EQ(r1->sets()[k].frames[c].host_ts_ns, r2->sets()[k].frames[c].host_ts_ns);
    }
  }
  // Bad input: exit 2 with the place named.
  auto again =
      mvpd_test::run({MVPCTL_PATH, "record", "--config", rig, "--out", dir, "--frames", "1"});
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("not empty"), std::string::npos) << again.err;
  auto missing = mvpd_test::run({MVPCTL_PATH, "replay-info", tmp.file("none")});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("none"), std::string::npos);
  spit(dir + "/index.jsonl", "{\"set\": 0}\n{}\n");
  auto corrupt = mvpd_test::run({MVPCTL_PATH, "replay-info", dir});
  EXPECT_EQ(corrupt.exit_code, 2);
  EXPECT_NE(corrupt.err.find("index.jsonl:1"), std::string::npos) << corrupt.err;
}

}  // namespace
