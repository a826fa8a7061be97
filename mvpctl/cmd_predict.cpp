// mvpctl predict: run a model over a sequence with ground truth (the rig's synthetic scene, or a
// recording of a synthetic rig) and write the frames file `mvpctl eval` reads
// (docs/evaluation.md). Each sample goes through the daemon's frame stage (mvpd::stage: the
// pipeline built by stage::make_inference_pipeline, called with the same BGR views, the
// describer, the tracker). The predictions are tracked by default, by the tracker the daemon
// publishes through (fed with each frame set's capture time), so that `mvpctl eval --tracking`
// scores what a subscriber receives; --no-tracking writes the network's raw output.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "frames_file.hpp"
#include "mvpd/appearance/describer.hpp"
#include "mvpd/cli/output.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/inference/model/official_config.hpp"
#include "mvpd/stage/frame_stage.hpp"
#include "mvpd/stage/setup.hpp"
#include "mvpd/tracking/tracker.hpp"
#include "samples.hpp"

namespace mvpd::cli {
namespace {

namespace fs = std::filesystem;
namespace inf = mvpd::inference;

struct PredictArgs {
  std::string model_config, checkpoint, rig, recording, output, device = "cpu";
  std::int64_t frames = -1;  // synthetic: 100; recording: every set (after the stride)
  std::int64_t stride = -1;  // synthetic: 7 (as mvpctl train); recording: 1
  std::int64_t scene_seed = -1;
  std::int64_t first_frame = 0;  // synthetic: scene frame of the first sample
  int persons = 0, random_scenes = 0, threads = 0;
  double threshold = 0;
  bool threshold_given = false;
  bool no_tracking = false;
  std::string raw_output;  // also write the untracked predictions of the same forward passes
  std::vector<std::string> blank_views;  // these cameras are lost (absent views)
  std::string post = "rig";              // "rig", "none" or "all": the steps after the network
};

config::RigConfig load_rig(const std::string& path, const std::string& flag) {
  config::RigConfig rig = load_rig_or_fail(path, flag);
  if (rig.cameras.empty()) fail(kExitBadInput, flag + " " + path + ": the rig has no cameras");
  return rig;
}

// A synthetic person: its ground truth knows every joint, occluded or not (as Panoptic's vis = 1
// for joints the dome's cameras triangulated).
nlohmann::json gt_entry(const capture::PersonPose& p) {
  return gt_row(p.joints.data(), p.joints.size(), p.id,
                std::vector<std::uint8_t>(p.joints.size(), 1));
}

nlohmann::json pred_entry(const inf::PoseBatch& batch, int p, const float* appearance, int dims) {
  nlohmann::json joints = nlohmann::json::array();
  const float* xyz = batch.joints_mm(p);
  for (int j = 0; j < batch.joints_per_person(); ++j)
    joints.push_back({xyz[3 * j], xyz[3 * j + 1], xyz[3 * j + 2]});
  // valid 0: above the threshold the pipeline kept it with (`mvpctl eval` keeps it as is);
  // score: so that `mvpctl eval --sweep` / `--threshold T --threshold-all-rows` can re-threshold;
  // joint_scores: what the tracker weighs each joint by, so that `mvpctl track` can replay it.
  const float* conf = batch.joint_scores(p);
  nlohmann::json row = {
      {"query", batch.query(p)},
      {"joints_mm", std::move(joints)},
      {"score", batch.score(p)},
      {"joint_scores", std::vector<float>(conf, conf + batch.joints_per_person())},
      {"valid", 0}};
  // appearance: the tracker's colour descriptor of this person (NaN, unseen bones: null).
  if (appearance) {
    nlohmann::json a = nlohmann::json::array();
    for (int i = 0; i < dims; ++i) {
      // Exact (the shortest text that reads back to the same float): `mvpctl track` must feed
      // the tracker what predict fed it.
      if (std::isfinite(appearance[i]))
        a.push_back(appearance[i]);
      else
        a.push_back(nullptr);
    }
    row["appearance"] = std::move(a);
  }
  return row;
}

// The flags, before anything is read.
void check_args(const PredictArgs& a, bool synthetic_flags_given) {
  if (a.rig.empty() && a.recording.empty())
    fail(kExitBadInput, "predict needs --config RIG.yaml (its synthetic scene) or --recording DIR");
  if (!a.recording.empty() && synthetic_flags_given)
    fail(kExitBadInput,
         "--persons, --scene-seed, --first-frame and --random-scenes choose a synthetic scene; a "
         "--recording has its own");
  if (a.frames == 0 || a.frames < -1) fail(kExitBadInput, "--frames must be positive");
  if (a.stride == 0 || a.stride < -1) fail(kExitBadInput, "--frame-stride must be positive");
  if (a.first_frame < 0) fail(kExitBadInput, "--first-frame must be 0 or positive");
  if (a.first_frame > 0 && a.random_scenes > 0)
    fail(kExitBadInput, "--first-frame: --random-scenes draws a scene frame per sample");
  if (a.random_scenes < 0 || a.random_scenes > 64)
    fail(kExitBadInput, "--random-scenes: the most people per scene must be 1..64");
  if (a.threads < 0) fail(kExitBadInput, "--threads must be 0 (all cores) or positive");
  // Random scenes are a new scene per sample: there is no sequence to track.
  if (!a.raw_output.empty() && (a.no_tracking || a.random_scenes > 0))
    fail(kExitBadInput, a.no_tracking ? "--raw-output: with --no-tracking -o is the raw output"
                                      : "--raw-output: --random-scenes samples are not a "
                                        "sequence, so -o holds the raw output already");
  std::error_code ec;
  if (!fs::is_regular_file(a.checkpoint, ec))
    fail(kExitBadInput, "--checkpoint " + a.checkpoint + ": no such file");
  for (const auto& [flag, path] :
       {std::pair<std::string, std::string>{"-o", a.output}, {"--raw-output", a.raw_output}}) {
    if (path.empty()) continue;
    const fs::path parent = fs::absolute(path, ec).parent_path();
    if (!fs::is_directory(parent, ec))
      fail(kExitBadInput, flag + " " + path + ": directory " + parent.string() + " does not exist");
  }
}

inf::ModelConfig load_model(const PredictArgs& a) {
  auto model = inf::load_official_config(a.model_config);
  if (!model.ok()) fail(model.error());
  if (model->output_joints() != capture::kNumJoints)
    fail(kExitBadInput, "--model-config " + a.model_config + ": the model outputs " +
                            std::to_string(model->output_joints()) +
                            " joints, but the ground truth of synthetic scenes and their "
                            "recordings has the 15 Panoptic joints");
  return std::move(model).value();
}

// The sample source and the rig whose cameras (calibration, view order) the model sees.
struct Sequence {
  config::RigConfig rig;
  std::unique_ptr<SyntheticSamples> synthetic;  // one of these two
  std::unique_ptr<RecordingSamples> recorded;
  std::vector<std::int64_t> indices;  // synthetic sample or recorded set of each output frame
  std::vector<std::int64_t> stamps;   // capture time (ns) of each output frame, for the tracker
  std::string name;                   // for messages
};

Sequence open_synthetic(const PredictArgs& a) {
  Sequence q;
  q.rig = load_rig(a.rig, "--config");
  for (const auto& c : q.rig.cameras)
    if (c.source.type() != config::SourceType::kSynthetic)
      fail(kExitBadInput, "--config " + a.rig + ": camera '" + c.name +
                              "' is not synthetic; predict renders the rig's synthetic scene "
                              "(give --recording DIR for a recording of this rig)");
  const auto& s0 = q.rig.cameras.front().source;
  const int persons = a.persons > 0 ? a.persons : s0.synthetic()->persons;
  const std::uint64_t seed =
      a.scene_seed >= 0 ? static_cast<std::uint64_t>(a.scene_seed) : s0.synthetic()->seed;
  const std::int64_t stride = a.stride < 0 ? 7 : a.stride;
  auto source = SyntheticSamples::create(q.rig, persons, seed, stride, a.random_scenes);
  if (!source.ok()) fail(source.error());
  q.synthetic = std::move(source).value();
  q.synthetic->set_first_frame(a.first_frame);
  const std::int64_t n = a.frames > 0 ? a.frames : 100;
  // Sample i is scene frame first + i * stride, shown at the rig's frame rate (the scene's
  // clock; stamps count from the first sample).
  const double fps = s0.fps > 0 ? s0.fps : 30.0;
  for (std::int64_t i = 0; i < n; ++i) {
    q.indices.push_back(i);
    q.stamps.push_back(std::llround(static_cast<double>(i * stride) * 1e9 / fps));
  }
  q.name = "--config " + a.rig;
  return q;
}

Sequence open_recording(const PredictArgs& a) {
  Sequence q;
  std::string calibration = a.rig;
  if (calibration.empty()) {
    calibration = (fs::path(a.recording) / "rig.yaml").string();
    std::error_code ec;
    if (!fs::is_directory(a.recording, ec))
      fail(kExitBadInput, "--recording " + a.recording + ": no such recording directory");
    if (!fs::is_regular_file(calibration, ec))
      fail(kExitBadInput, "--recording " + a.recording +
                              ": the recording has no rig.yaml with its calibration; give "
                              "--config RIG.yaml");
  }
  q.rig = load_rig(calibration, a.rig.empty() ? "--recording" : "--config");
  auto source = RecordingSamples::create(a.recording, q.rig);
  if (!source.ok()) fail(source.error());
  q.recorded = std::move(source).value();
  const std::int64_t stride = a.stride < 0 ? 1 : a.stride;
  for (std::int64_t s = 0; s < q.recorded->sets(); s += stride) {
    q.indices.push_back(s);
    q.stamps.push_back(q.recorded->recording().sets()[static_cast<std::size_t>(s)].timestamp_ns);
  }
  if (a.frames > 0) {
    if (a.frames > static_cast<std::int64_t>(q.indices.size()))
      fail(kExitBadInput, "--frames " + std::to_string(a.frames) + ": the recording " +
                              a.recording + " has only " + std::to_string(q.indices.size()) +
                              " frame sets at stride " + std::to_string(stride));
    q.indices.resize(static_cast<std::size_t>(a.frames));
    q.stamps.resize(q.indices.size());
  }
  q.name = "--recording " + a.recording;
  return q;
}

// Whether the predictions are tracked: by the daemon's tracker, with the rig's `tracking:`
// section (the recording's rig.yaml or --config), so that what is evaluated is what mvpd would
// publish. Checks the rig against the model.
bool check_rig_against_model(const PredictArgs& a, const config::RigConfig& rig,
                             const inf::ModelConfig& model) {
  const bool tracked = !a.no_tracking && a.random_scenes == 0 && rig.tracking.enabled;
  if (!a.raw_output.empty() && !tracked)
    fail(kExitBadInput, "--raw-output: " + rig.source_file +
                            " disables tracking (tracking.enabled: false), so -o holds the raw "
                            "output already");
  if (tracked && rig.tracking.options.num_joints != model.output_joints())
    fail(kExitBadInput, rig.source_file + ": tracking.num_joints is " +
                            std::to_string(rig.tracking.options.num_joints) + " but the model " +
                            a.model_config + " outputs " + std::to_string(model.output_joints()) +
                            " joints");
  if (static_cast<int>(rig.cameras.size()) != model.num_views)
    fail(kExitBadInput, rig.source_file + " has " + std::to_string(rig.cameras.size()) +
                            " cameras but the model " + a.model_config + " takes " +
                            std::to_string(model.num_views) + " views");
  return tracked;
}

// --blank-views: those cameras are lost, as the daemon sees a camera that stopped delivering:
// their views are absent (masked out of the network, inference::Pipeline::run).
std::vector<bool> lost_views(const PredictArgs& a, const config::RigConfig& rig) {
  std::vector<bool> lost(rig.cameras.size(), false);
  for (const auto& name : a.blank_views) {
    auto it = std::find_if(rig.cameras.begin(), rig.cameras.end(),
                           [&](const config::CameraConfig& c) { return c.name == name; });
    if (it == rig.cameras.end())
      fail(kExitBadInput, "--blank-views: " + a.rig + " has no camera '" + name + "'");
    lost[static_cast<std::size_t>(it - rig.cameras.begin())] = true;
  }
  if (!lost.empty() && std::all_of(lost.begin(), lost.end(), [](bool l) { return l; }))
    fail(kExitBadInput,
         "--blank-views names every camera of " + a.rig + ": at least one view must remain");
  return lost;
}

// The daemon's pipeline set-up, with this command's model, device and threads.
std::unique_ptr<inf::Pipeline> make_pipeline(const PredictArgs& a, config::RigConfig rig) {
  rig.inference.model_config = a.model_config;
  rig.inference.checkpoint = a.checkpoint;
  rig.inference.device = a.device;
  rig.inference.threads = a.threads;
  rig.inference.precision = "fp32";
  if (a.post != "rig") {
    rig.inference.refine.enabled = a.post == "all";
    rig.inference.duplicates.enabled = a.post == "all";
  }
  auto pipeline = stage::make_inference_pipeline(rig, nullptr);
  if (!pipeline.ok()) fail(pipeline.error());
  return std::move(pipeline).value();
}

// The daemon's frame stage over `pipeline`: its tracker when tracked; its describer whenever the
// rig's tracking has bones, so that the raw rows can be replayed with the cue on or off
// (`mvpctl track`; the tracker reads them only with tracking.appearance.enabled).
stage::FrameStage make_stage(inf::Pipeline& pipeline, const config::RigConfig& rig, bool tracked) {
  std::optional<tracking::Tracker> tracker;
  if (tracked) {
    auto t = tracking::Tracker::create(rig.tracking.options);
    if (!t.ok()) fail(t.error(), "tracking");
    tracker.emplace(std::move(t).value());
  }
  std::optional<appearance::Describer> describer;
  if (!rig.tracking.options.bones.empty()) {
    auto d = stage::make_describer(rig);
    if (!d.ok()) fail(d.error(), "appearance");
    describer.emplace(std::move(d).value());
  }
  return stage::FrameStage(pipeline, std::move(tracker), std::move(describer));
}

// Output frame k's views (lost cameras blanked) and ground truth.
std::vector<cv::Mat> load_sample(const Sequence& q, std::size_t k, const std::vector<bool>& lost,
                                 std::vector<capture::PersonPose>& gt) {
  const std::int64_t i = q.indices[k];
  std::vector<cv::Mat> images;
  if (q.synthetic) {
    auto s = q.synthetic->sample(i);
    if (!s.ok()) fail(s.error());
    images = std::move(s->images);
    gt = q.synthetic->poses(i);
  } else {
    auto imgs = q.recorded->images(i);
    if (!imgs.ok()) fail(imgs.error());
    images = std::move(imgs).value();
    gt = q.recorded->poses(i);
  }
  for (std::size_t v = 0; v < lost.size() && v < images.size(); ++v)
    if (lost[v]) images[v] = cv::Mat();
  return images;
}

// The frames file(s) being written, frame by frame.
struct Output {
  std::string text = "{\"format\": \"panoptic\", \"frames\": [\n";
  std::string raw_text = text;  // --raw-output
  std::size_t gt_total = 0, pred_total = 0, raw_total = 0;
};

// The stage's result for output frame k: its row in -o (the tracks, or the raw predictions when
// untracked) and, with --raw-output, in that file.
void write_frame(const PredictArgs& a, const Sequence& q, std::size_t k,
                 const std::vector<capture::PersonPose>& gt, stage::FrameStage& stage,
                 Output& out) {
  const std::int64_t i = q.indices[k];
  const inf::PoseBatch& batch = stage.persons();
  const bool last = k + 1 == q.indices.size();
  nlohmann::json frame = {
      {"frame", i}, {"gt", nlohmann::json::array()}, {"pred", nlohmann::json::array()}};
  // The capture time the tracker is fed (`mvpctl track` replays it); random scenes are no
  // sequence and have none.
  if (a.random_scenes == 0) frame["stamp_ns"] = q.stamps[k];
  for (const auto& p : gt) frame["gt"].push_back(gt_entry(p));
  nlohmann::json raw = nlohmann::json::array();
  if (!stage.has_tracker() || !a.raw_output.empty()) {
    for (int p = 0; p < batch.size(); ++p)
      raw.push_back(pred_entry(batch, p, stage.descriptor(p), stage.descriptor_dims()));
    out.raw_total += static_cast<std::size_t>(batch.size());
  }
  if (stage.has_tracker()) {
    if (const auto* tracks = stage.track(q.stamps[k]))
      for (const auto& t : *tracks)
        frame["pred"].push_back(
            track_row(t, "query", t.detection >= 0 ? batch.query(t.detection) : -1));
    if (!a.raw_output.empty()) {
      nlohmann::json raw_frame = {{"frame", i},
                                  {"stamp_ns", q.stamps[k]},
                                  {"gt", frame["gt"]},
                                  {"pred", std::move(raw)}};  // tracked: never random scenes
      out.raw_text += raw_frame.dump();
      out.raw_text += last ? "\n" : ",\n";
    }
  } else {
    frame["pred"] = std::move(raw);
  }
  out.gt_total += gt.size();
  out.pred_total += frame["pred"].size();
  out.text += frame.dump();
  out.text += last ? "\n" : ",\n";
}

void write_files(const PredictArgs& a, const Sequence& q, const stage::FrameStage& stage,
                 double threshold, Output& out, double seconds) {
  out.text += "]}\n";
  write_output(a.output, out.text, "-o");
  const std::size_t frames = q.indices.size();
  if (stage.has_tracker()) {
    const tracking::TrackerStats& st = stage.tracker().stats();
    std::printf(
        "wrote %zu frames (%zu ground-truth persons, %zu tracked persons from %llu detections "
        "with score > %g; %llu tracks confirmed, %llu duplicates suppressed, %llu rescued) to %s "
        "in %.1f s\n",
        frames, out.gt_total, out.pred_total, static_cast<unsigned long long>(st.detections),
        threshold, static_cast<unsigned long long>(st.tracks_confirmed),
        static_cast<unsigned long long>(st.duplicates_suppressed),
        static_cast<unsigned long long>(st.duplicates_rescued), a.output.c_str(), seconds);
    if (!a.raw_output.empty()) {
      out.raw_text += "]}\n";
      write_output(a.raw_output, out.raw_text, "--raw-output");
      std::printf("wrote the same %zu frames untracked (%zu predictions) to %s\n", frames,
                  out.raw_total, a.raw_output.c_str());
    }
  } else {
    std::printf(
        "wrote %zu frames (%zu ground-truth persons, %zu predictions with score > %g%s) to "
        "%s in %.1f s\n",
        frames, out.gt_total, out.pred_total, threshold,
        a.no_tracking         ? ""
        : a.random_scenes > 0 ? "; untracked: random scenes are no sequence"
                              : "; untracked: the rig disables tracking",
        a.output.c_str(), seconds);
  }
}

void run_predict(const PredictArgs& a, bool synthetic_flags_given) {
  check_args(a, synthetic_flags_given);
  const inf::ModelConfig model = load_model(a);
  const double threshold = a.threshold_given ? a.threshold : model.default_threshold();
  const Sequence q = a.recording.empty() ? open_synthetic(a) : open_recording(a);
  const bool tracked = check_rig_against_model(a, q.rig, model);
  const std::vector<bool> lost = lost_views(a, q.rig);
  const std::unique_ptr<inf::Pipeline> pipeline = make_pipeline(a, q.rig);
  stage::FrameStage stage = make_stage(*pipeline, q.rig, tracked);

  Output out;
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto last_report = start;
  auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  std::vector<capture::PersonPose> gt;
  for (std::size_t k = 0; k < q.indices.size(); ++k) {
    const std::vector<cv::Mat> images = load_sample(q, k, lost, gt);
    if (Status s = stage.infer(images, threshold); !s.ok())
      fail(s.error(), q.name + ": sample " + std::to_string(q.indices[k]));
    write_frame(a, q, k, gt, stage, out);
    if (seconds_since(last_report) >= 2.0 || k + 1 == q.indices.size()) {
      const double elapsed = seconds_since(start);
      std::fprintf(stderr, "predict: %zu/%zu samples, %.2f samples/s\n", k + 1, q.indices.size(),
                   static_cast<double>(k + 1) / std::max(elapsed, 1e-9));
      last_report = Clock::now();
    }
  }
  write_files(a, q, stage, threshold, out, seconds_since(start));
}

}  // namespace

void add_predict_commands(CLI::App& app) {
  auto args = std::make_shared<PredictArgs>();
  auto* cmd = app.add_subcommand("predict", describe("predict"));
  cmd->add_option("--model-config", args->model_config, "official MvP config YAML")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--checkpoint", args->checkpoint, "official checkpoint (torch.save state dict)")
      ->required();
  cmd->add_option("--config", args->rig,
                  "rig YAML: its synthetic scene, or the calibration of a --recording");
  cmd->add_option("--recording", args->recording,
                  "a directory written by mvpctl record (of a synthetic rig: with ground truth)");
  cmd->add_option("--frames", args->frames,
                  "samples to predict (synthetic: default 100; recording: default every set)");
  cmd->add_option(
      "--frame-stride", args->stride,
      "scene frames (synthetic, default 7) or recorded sets (default 1) between samples");
  auto* seed = cmd->add_option("--scene-seed", args->scene_seed,
                               "synthetic scene seed (default: the rig's); another seed = a "
                               "held-out sequence");
  auto* first = cmd->add_option(
      "--first-frame", args->first_frame,
      "synthetic: scene frame of the first sample (default 0); a daemon shows frame "
      "(unix time / frame period) mod 2^20");
  auto* persons =
      cmd->add_option("--persons", args->persons, "people in the scene (default: the rig's)");
  auto* random =
      cmd->add_option("--random-scenes", args->random_scenes,
                      "a new random scene of 1..P people per sample (0: the rig's scene)");
  auto* thr = cmd->add_option("--threshold", args->threshold,
                              "write the persons with score > T (default: "
                              "DECODER.inference_conf_thr[0])");
  cmd->add_option("--blank-views", args->blank_views,
                  "these cameras (NAME,...) are lost: their views are absent, as in the daemon "
                  "when a camera stops delivering")
      ->delimiter(',');
  cmd->add_option("--post", args->post,
                  "the steps after the network: rig (its inference.heatmap_refinement and "
                  "inference.duplicates), none (the network's poses) or all (both on, with the "
                  "rig's settings)")
      ->check(CLI::IsMember({"rig", "none", "all"}))
      ->default_val("rig");
  cmd->add_option("--threads", args->threads, "CPU threads (default: all cores)");
  cmd->add_option("--device", args->device, "cpu, cuda or cuda:N")->capture_default_str();
  cmd->add_option("-o,--output", args->output, "frames JSON to write (mvpctl eval FILE)")
      ->required();
  cmd->add_flag("--no-tracking", args->no_tracking,
                "write the network's raw output (no ids) instead of the persons tracked with the "
                "rig's tracking section (untracked too: --random-scenes, each sample a scene of "
                "its own, and a rig with tracking.enabled: false)");
  cmd->add_option("--raw-output", args->raw_output,
                  "also write the raw output of the same forward passes to this file (for "
                  "mvpctl eval --tracking --raw-predictions)");
  cmd->callback([args, thr, seed, first, persons, random] {
    args->threshold_given = thr->count() > 0;
    run_predict(*args, seed->count() + first->count() + persons->count() + random->count() > 0);
  });
}

}  // namespace mvpd::cli
