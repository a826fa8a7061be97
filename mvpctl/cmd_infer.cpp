// mvpctl infer: one synchronized frame set through MvP, poses as JSON (schema in
// docs/inference.md).
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "mvpd/base/exit_code.hpp"
#include "mvpd/calibration/import.hpp"
#include "mvpd/cli/output.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/inference/cameras.hpp"
#include "mvpd/inference/image.hpp"
#include "mvpd/inference/model/official_config.hpp"
#include "mvpd/inference/pipeline.hpp"

namespace mvpd::cli {
namespace {

namespace inf = mvpd::inference;

struct InferArgs {
  std::string model_config, checkpoint, calibration, output, device = "cpu";
  std::vector<std::string> images, cameras;
  double threshold = -1;
  bool threshold_given = false;
  bool raw = false, half = false, bf16 = false, device_preprocess = false;
  int threads = 0;
};

// Panoptic JSON (as MvP's panoptic.py converts it) or an mvpd rig YAML, in view order.
std::vector<calib::Camera> load_cameras(const std::string& path,
                                        const std::vector<std::string>& names) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".json") {
    auto cams = calib::import_panoptic(path, names);
    if (!cams.ok()) fail(kExitBadInput, cams.error().message);
    return std::move(cams).value();
  }
  if (ext != ".yaml" && ext != ".yml")
    fail(kExitBadInput,
         "--calibration " + path + ": expected a Panoptic calibration .json or an mvpd rig .yaml");
  const config::RigConfig rig = load_rig_or_fail(path, "--calibration");
  std::vector<calib::Camera> all;
  for (const auto& cam : rig.cameras) {
    calib::Camera c = cam.calibration;
    if (c.name.empty()) c.name = cam.name;
    all.push_back(std::move(c));
  }
  if (names.empty()) return all;
  std::vector<calib::Camera> chosen;
  for (const auto& name : names) {
    auto it = std::find_if(all.begin(), all.end(),
                           [&](const calib::Camera& c) { return c.name == name; });
    if (it == all.end())
      fail(kExitBadInput, "--cameras: " + path + " has no camera named '" + name + "'");
    chosen.push_back(*it);
  }
  return chosen;
}

nlohmann::json point(const std::array<float, 3>& p) {
  return {p[0], p[1], p[2]};
}

void run_infer(const InferArgs& a) {
  auto cfg = inf::load_official_config(a.model_config);
  if (!cfg.ok()) fail(cfg.error());
  const auto cams = load_cameras(a.calibration, a.cameras);
  if (static_cast<int>(cams.size()) != cfg->num_views)
    fail(kExitBadInput, a.calibration + " gives " + std::to_string(cams.size()) +
                            " cameras but the model " + a.model_config + " takes " +
                            std::to_string(cfg->num_views) + " views (use --cameras to choose)");
  if (static_cast<int>(a.images.size()) != cfg->num_views)
    fail(kExitBadInput, std::to_string(a.images.size()) + " images given but the model " +
                            a.model_config + " takes " + std::to_string(cfg->num_views) + " views");
  std::vector<cv::Mat> frames;
  for (std::size_t v = 0; v < a.images.size(); ++v) {
    auto img = inf::load_image(a.images[v]);
    if (!img.ok()) fail(kExitBadInput, img.error().message);
    if (img->cols != cams[v].width || img->rows != cams[v].height)
      fail(kExitBadInput, "image " + a.images[v] + " is " + std::to_string(img->cols) + "x" +
                              std::to_string(img->rows) + " but camera '" + cams[v].name + "' of " +
                              a.calibration + " is " + std::to_string(cams[v].width) + "x" +
                              std::to_string(cams[v].height));
    frames.push_back(std::move(img).value());
  }
  std::vector<inf::ViewCamera> views;
  for (const auto& c : cams) views.push_back(inf::to_view_camera(c));
  inf::PipelineOptions options;
  options.device = a.device;
  options.threads = a.threads > 0
                        ? a.threads
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  options.half = a.half;
  options.bf16 = a.bf16;
  options.device_preprocess = a.device_preprocess;
  auto pipeline = inf::Pipeline::create(cfg.value(), a.checkpoint, std::move(views), options);
  if (!pipeline.ok()) fail(pipeline.error());
  const double threshold = a.threshold_given ? a.threshold : cfg->default_threshold();
  auto result = pipeline.value()->run(frames, threshold, a.raw);
  if (!result.ok()) fail(result.error());

  nlohmann::json out;
  out["persons"] = nlohmann::json::array();
  const inf::PoseBatch& persons = result->persons;
  const int J = persons.joints_per_person();
  for (int p = 0; p < persons.size(); ++p) {
    nlohmann::json joints = nlohmann::json::array();
    const float* xyz = persons.joints_mm(p);
    for (int j = 0; j < J; ++j)
      joints.push_back(point({xyz[3 * j], xyz[3 * j + 1], xyz[3 * j + 2]}));
    const float* js = persons.joint_scores(p);
    out["persons"].push_back({{"score", persons.score(p)},
                              {"joints_mm", joints},
                              {"joint_scores", std::vector<float>(js, js + J)}});
  }
  const auto& t = result->timing;
  out["timing_ms"] = {{"preprocess", t.preprocess_ms},
                      {"backbone", t.backbone_ms},
                      {"decoder", t.decoder_ms},
                      {"total", t.total_ms}};
  if (a.raw) {
    out["layers"] = nlohmann::json::array();
    for (const auto& layer : result->layers) {
      nlohmann::json poses = nlohmann::json::array();
      for (const auto& pose : layer.poses_mm) {
        nlohmann::json joints = nlohmann::json::array();
        for (const auto& j : pose) joints.push_back(point(j));
        poses.push_back(joints);
      }
      out["layers"].push_back({{"logits", layer.logits}, {"poses_mm", poses}});
    }
  }
  write_output(a.output.empty() ? "-" : a.output, out.dump(2) + "\n", "-o");
}

}  // namespace

void add_inference_commands(CLI::App& app) {
  auto args = std::make_shared<InferArgs>();
  auto* cmd = app.add_subcommand("infer", describe("infer"));
  cmd->add_option("--model-config", args->model_config, "official MvP config YAML")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--checkpoint", args->checkpoint, "official checkpoint (torch.save state dict)")
      ->required();
  cmd->add_option("--calibration", args->calibration, "Panoptic calibration JSON or mvpd rig YAML")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--cameras", args->cameras,
                  "camera names choosing and ordering the views (NAME,...)")
      ->delimiter(',');
  cmd->add_option("--images", args->images, "one image per view, in view order")->required();
  cmd->add_option("--device", args->device, "cpu, cuda or cuda:N")->capture_default_str();
  cmd->add_option("--threads", args->threads, "CPU threads (default: all cores)");
  auto* thr = cmd->add_option("--threshold", args->threshold,
                              "person score threshold (default: DECODER.inference_conf_thr[0])");
  cmd->add_flag("--raw", args->raw,
                "also print every decoder layer's logits and poses of all queries");
  cmd->add_flag("--half", args->half, "CUDA: run the backbone in float16");
  cmd->add_flag("--bf16", args->bf16,
                "run the backbone in bfloat16 (CUDA, or a CPU with AVX512_BF16)");
  cmd->add_flag("--device-preprocess", args->device_preprocess,
                "crop with tensor ops on the device instead of cv::warpAffine (bit-identical)");
  cmd->add_option("-o,--output", args->output, "write the JSON here instead of stdout");
  cmd->callback([args, thr] {
    args->threshold_given = thr->count() > 0;
    run_infer(*args);
  });
}

}  // namespace mvpd::cli
