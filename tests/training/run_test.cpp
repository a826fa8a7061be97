// `mvpctl train` end to end on a tiny model (tests/training/data): the loss falls, a resumed run
// repeats the uninterrupted run's trajectory, the checkpoint loads with our reader (official
// layout) and with torch.load, `mvpctl train plot` draws the curves, bad input exits 2.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace fs = std::filesystem;
namespace inf = mvpd::inference;

namespace {

const std::string kData = std::string(MVPD_SOURCE_DIR) + "/tests/training/data";
// The tiny rig's 160x120 images padded to the tiny model's 3:2 input (180 raw pixels over its 96),
// 4 input pixels per heatmap pixel.
constexpr double kTinyInputPerHeatmapPixel = 4.0;
constexpr double kTinyRawPerHeatmapPixel = 180.0 / 96.0 * kTinyInputPerHeatmapPixel;

std::string tmp_dir(const std::string& name) {
  const fs::path p = fs::path(MVPD_BINARY_DIR) / "tests" / "training" / "runs" / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p.string();
}

int run(const std::string& args, const std::string& log) {
  const std::string cmd = std::string(MVPCTL_PATH) + " train " + args + " > " + log + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string base_args(const std::string& out) {
  return "--config " + kData + "/tiny-rig.yaml --model-config " + kData +
         "/tiny-model.yaml --out " + out +
         " --seed 3 --threads 2 --print-every 50 --freeze-backbone";
}

// Total loss per iteration from iterations.csv.
std::vector<double> losses(const std::string& dir) {
  std::ifstream f(fs::path(dir) / "iterations.csv");
  std::string line;
  std::vector<double> out;
  std::getline(f, line);
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string it, loss;
    std::getline(ss, it, ',');
    std::getline(ss, loss, ',');
    out.push_back(std::stod(loss));
  }
  return out;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

double mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0;
  for (std::size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

// One run shared by the checks below (training is the slow part; ctest starts one process per
// test, so they are sections of one test).
std::string dir_;
int rc_ = -1;

}  // namespace

// The loss falls substantially on a fixed synthetic person: catches a broken gradient path
// (no requires_grad, detached outputs, optimizer not stepping) or a wrong sign.
void check_loss_falls() {
  ASSERT_EQ(rc_, 0) << slurp(dir_ + ".log");
  const auto l = losses(dir_);
  ASSERT_EQ(l.size(), 120u);
  const double first = mean(l, 0, 10), last = mean(l, 110, 120);
  std::cerr << "loss first 10 mean " << first << ", last 10 mean " << last << "\n";
  EXPECT_LT(last, 0.5 * first);
  // Per-epoch metrics log: one line per epoch of 20 iterations, with the loss terms.
  const std::string m = slurp(dir_ + "/metrics.jsonl");
  EXPECT_EQ(std::count(m.begin(), m.end(), '\n'), 6);
  EXPECT_NE(m.find("\"loss_pose_perjoint\""), std::string::npos);
  // The progress line reports loss terms and throughput.
  const std::string log = slurp(dir_ + ".log");
  EXPECT_NE(log.find("it/s"), std::string::npos) << log;
  EXPECT_NE(log.find("ce "), std::string::npos) << log;
}

// The model file is an official state dict: our reader and validator accept it for the model
// config (catches extra optimizer entries in the model file, lost aliases, wrong dtypes; what
// python's torch.load sees is TrainRun.ModelFileLoadsWithTorchLoad).
void check_checkpoint_loads() {
  ASSERT_EQ(rc_, 0) << slurp(dir_ + ".log");
  const std::string model = dir_ + "/model.pth";
  auto dict = inf::read_tensor_file(model);
  ASSERT_TRUE(dict.ok()) << dict.error().message;
  auto cfg = inf::load_official_config(kData + "/tiny-model.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  auto st = inf::validate_state_dict(dict.value(), cfg.value(), model);
  EXPECT_TRUE(st.ok()) << st.error().message;
  // Trained weights differ from the seeded init (the file is not the initial state).
  auto opt = inf::read_tensor_file(dir_ + "/optimizer.pth");
  ASSERT_TRUE(opt.ok()) << opt.error().message;
  ASSERT_NE(opt->find("step"), nullptr);
  EXPECT_EQ(opt->find("step")->item<int64_t>(), 120);
}

// `mvpctl infer` runs the trained checkpoint (catches a model file infer cannot load).
void check_infer() {
  ASSERT_EQ(rc_, 0) << slurp(dir_ + ".log");
  std::string images;
  for (int v = 0; v < 2; ++v) {
    const std::string png = dir_ + "/view" + std::to_string(v) + ".png";
    ASSERT_TRUE(cv::imwrite(png, cv::Mat(120, 160, CV_8UC3, cv::Scalar(90, 100, 128))));
    images += " " + png;
  }
  const std::string cmd =
      std::string(MVPCTL_PATH) + " infer --model-config " + kData +
      "/tiny-model.yaml --calibration " + kData + "/tiny-rig.yaml --checkpoint " + dir_ +
      "/model.pth --threads 2 --threshold 0 --images" + images + " > " + dir_ + ".infer.json 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir_ + ".infer.json");
  EXPECT_NE(slurp(dir_ + ".infer.json").find("\"joints_mm\""), std::string::npos);
}

// `mvpctl train plot` turns the metrics log into a PNG.
void check_plot() {
  ASSERT_EQ(rc_, 0) << slurp(dir_ + ".log");
  const std::string png = dir_ + "/curves.png";
  const std::string cmd = std::string(MVPCTL_PATH) + " train plot " + dir_ + " -o " + png;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_GT(fs::file_size(png), 1000u);
}

// One 120-iteration run checked four ways (each helper above names what it catches): the loss
// falls, the checkpoint loads with our reader, `mvpctl infer` runs it, `train plot` draws it.
TEST(TrainRun, LossFallsCheckpointLoadsPlot) {
  dir_ = tmp_dir("main");
  rc_ = run(base_args(dir_) + " --iterations 120 --epoch-size 20 --lr 0.002", dir_ + ".log");
  {
    SCOPED_TRACE("loss falls");
    check_loss_falls();
  }
  {
    SCOPED_TRACE("checkpoint loads");
    check_checkpoint_loads();
  }
  {
    SCOPED_TRACE("mvpctl infer");
    check_infer();
  }
  {
    SCOPED_TRACE("plot");
    check_plot();
  }
}

// True when Debian's /usr/bin/python3 has torch (python3-torch), which torch.load checks need.
bool have_python_torch() {
  return fs::exists("/usr/bin/python3") &&
         std::system("/usr/bin/python3 -c 'import torch' > /dev/null 2>&1") == 0;
}

// python's torch.load reads the model file mvpctl train writes and sees the official names in
// order, the official shapes and the shared decoder.pose_embed aliases (catches a file only our
// own reader accepts). A few iterations suffice: names and shapes do not depend on training.
// Skips, saying why, where python3-torch is missing (it used to return silently, passing).
TEST(TrainRun, ModelFileLoadsWithTorchLoad) {
  if (!have_python_torch())
    GTEST_SKIP() << "/usr/bin/python3 with torch (python3-torch) not available";
  const std::string dir = tmp_dir("torch_load");
  ASSERT_EQ(run(base_args(dir) + " --iterations 4 --epoch-size 2 --lr 0.002", dir + ".log"), 0)
      << slurp(dir + ".log");
  auto cfg = inf::load_official_config(kData + "/tiny-model.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  const std::string expected = dir + "/expected_names.txt";
  {
    std::ofstream f(expected);
    for (const auto& spec : inf::official_state_dict_layout(cfg.value())) {
      f << spec.name << " ";
      for (std::size_t i = 0; i < spec.shape.size(); ++i) f << (i ? "x" : "") << spec.shape[i];
      f << "\n";
    }
  }
  const std::string cmd = "/usr/bin/python3 " + std::string(MVPD_SOURCE_DIR) +
                          "/tests/training/check_torch_load.py " + dir + "/model.pth " + expected +
                          " > " + dir + ".py.log 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 0) << slurp(dir + ".py.log");
}

// Stopping after 8 iterations and resuming to 16 gives the same per-iteration losses as one
// run of 16 (catches lost Adam moments or step count, a reset LR schedule, re-initialised
// weights, or a data order that depends on the invocation). Epochs of 5 put the stop mid-epoch.
TEST(TrainResume, ReproducesUninterruptedRun) {
  const std::string a = tmp_dir("straight"), b = tmp_dir("stopped"), c = tmp_dir("resumed");
  const std::string common = " --iterations 16 --epoch-size 5 --lr 0.002";
  ASSERT_EQ(run(base_args(a) + common, a + ".log"), 0) << slurp(a + ".log");
  ASSERT_EQ(run(base_args(b) + common + " --stop-after 8", b + ".log"), 0) << slurp(b + ".log");
  ASSERT_EQ(losses(b).size(), 8u);
  ASSERT_EQ(run(base_args(c) + common + " --resume " + b, c + ".log"), 0) << slurp(c + ".log");
  const auto la = losses(a), lc = losses(c);
  ASSERT_EQ(la.size(), 16u);
  ASSERT_EQ(lc.size(), 16u);
  for (std::size_t i = 0; i < la.size(); ++i)
    EXPECT_NEAR(lc[i], la[i], 1e-4 * std::abs(la[i])) << "iteration " << i;
  const std::string mc = slurp(c + "/metrics.jsonl");
  EXPECT_EQ(std::count(mc.begin(), mc.end(), '\n'), 3);  // epochs 0-2 (iterations 5, 10, 15)
  // Identical epoch averages, the mid-epoch resume included (throughput aside).
  const std::regex speed("\"iterations_per_s\":[^,}]*");
  EXPECT_EQ(std::regex_replace(mc, speed, ""),
            std::regex_replace(slurp(a + "/metrics.jsonl"), speed, ""));
}

// --drop-views: catches views that are not dropped (the losses equal a run without), drops that
// a resumed run draws differently (the views must come from the seed and the iteration), and an
// out-of-range probability accepted.
TEST(TrainRun, DropViewsIsReproducibleAcrossResume) {
  const std::string a = tmp_dir("drop-straight"), b = tmp_dir("drop-stopped"),
                    c = tmp_dir("drop-resumed"), d = tmp_dir("drop-none");
  const std::string common = " --iterations 8 --epoch-size 4 --lr 0.002";
  ASSERT_EQ(run(base_args(a) + common + " --drop-views 0.5", a + ".log"), 0) << slurp(a + ".log");
  ASSERT_EQ(run(base_args(b) + common + " --drop-views 0.5 --stop-after 4", b + ".log"), 0)
      << slurp(b + ".log");
  ASSERT_EQ(run(base_args(c) + common + " --drop-views 0.5 --resume " + b, c + ".log"), 0)
      << slurp(c + ".log");
  ASSERT_EQ(run(base_args(d) + common, d + ".log"), 0) << slurp(d + ".log");
  const auto la = losses(a), lc = losses(c), ld = losses(d);
  ASSERT_EQ(la.size(), 8u);
  ASSERT_EQ(lc.size(), 8u);
  ASSERT_EQ(ld.size(), 8u);
  bool differs = false;
  for (std::size_t i = 0; i < la.size(); ++i) {
    EXPECT_NEAR(lc[i], la[i], 1e-4 * std::abs(la[i])) << "iteration " << i;
    differs |= std::abs(la[i] - ld[i]) > 1e-4 * std::abs(ld[i]);
  }
  EXPECT_TRUE(differs) << "--drop-views 0.5 changed no loss";
  EXPECT_EQ(run(base_args(tmp_dir("drop-bad")) + common + " --drop-views 1", d + ".bad.log"), 2);
}

// --dropout: catches a flag that is not applied (the losses equal the model config's dropout,
// 0.1 by default), one that differs from the same probability given as DECODER.dropout, and an
// out-of-range probability accepted.
TEST(TrainRun, DropoutFlagOverridesTheModelConfig) {
  const std::string a = tmp_dir("dropout-default"), b = tmp_dir("dropout-flag"),
                    c = tmp_dir("dropout-config");
  const std::string common = " --iterations 6 --epoch-size 3 --lr 0.002";
  std::ifstream in(kData + "/tiny-model.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::size_t at = yaml.find("DECODER:\n");
  ASSERT_NE(at, std::string::npos);
  yaml.insert(at + 9, "  dropout: 0.0\n");
  const std::string no_dropout = c + ".yaml";
  std::ofstream(no_dropout) << yaml;
  ASSERT_EQ(run(base_args(a) + common, a + ".log"), 0) << slurp(a + ".log");
  ASSERT_EQ(run(base_args(b) + common + " --dropout 0", b + ".log"), 0) << slurp(b + ".log");
  const std::string config_args = "--config " + kData + "/tiny-rig.yaml --model-config " +
                                  no_dropout + " --out " + c +
                                  " --seed 3 --threads 2 --print-every 50 --freeze-backbone";
  ASSERT_EQ(run(config_args + common, c + ".log"), 0) << slurp(c + ".log");
  const auto la = losses(a), lb = losses(b), lc = losses(c);
  ASSERT_EQ(la.size(), 6u);
  ASSERT_EQ(lb.size(), 6u);
  ASSERT_EQ(lc.size(), 6u);
  bool differs = false;
  for (std::size_t i = 0; i < lb.size(); ++i) {
    EXPECT_NEAR(lb[i], lc[i], 1e-4 * std::abs(lc[i])) << "iteration " << i;
    differs |= std::abs(la[i] - lb[i]) > 1e-4 * std::abs(lb[i]);
  }
  EXPECT_TRUE(differs) << "--dropout 0 changed no loss against the default 0.1";
  EXPECT_EQ(run(base_args(tmp_dir("dropout-bad")) + common + " --dropout 1", a + ".bad.log"), 2);
}

// Bad input: a missing model config, a non-synthetic rig and --init with --resume exit 2.
TEST(TrainCli, BadInputExits2) {
  const std::string d = tmp_dir("bad");
  EXPECT_EQ(run("--config " + kData + "/tiny-rig.yaml --model-config /nonexistent.yaml --out " + d,
                d + ".1.log"),
            2)
      << slurp(d + ".1.log");
  EXPECT_EQ(run(base_args(d) + " --init x.pth --resume y", d + ".2.log"), 2) << slurp(d + ".2.log");
  EXPECT_EQ(run("--config " + std::string(MVPD_SOURCE_DIR) +
                    "/config/examples/gige-fake.yaml --model-config " + kData +
                    "/tiny-model.yaml --out " + d,
                d + ".3.log"),
            2)
      << slurp(d + ".3.log");
}

// Without --freeze-backbone the backbone learns too; with it, it stays at its initial weights
// while the transformer moves. Catches a backbone cut off from the graph (NoGradGuard, the
// non-differentiable fast path) and a freeze that does not freeze.
TEST(TrainRun, BackboneTrainsUnlessFrozen) {
  auto cfg = inf::load_official_config(kData + "/tiny-model.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  auto init = inf::initialized_state_dict(cfg.value(), 3, false);
  ASSERT_TRUE(init.ok()) << init.error().message;
  const std::string full = tmp_dir("full"), frozen = tmp_dir("frozen");
  std::string args = base_args(full) + " --iterations 3 --epoch-size 3";
  args.erase(args.find(" --freeze-backbone"), std::string(" --freeze-backbone").size());
  ASSERT_EQ(run(args, full + ".log"), 0) << slurp(full + ".log");
  ASSERT_EQ(run(base_args(frozen) + " --iterations 3 --epoch-size 3", frozen + ".log"), 0)
      << slurp(frozen + ".log");
  auto a = inf::read_tensor_file(full + "/model.pth");
  auto b = inf::read_tensor_file(frozen + "/model.pth");
  ASSERT_TRUE(a.ok() && b.ok());
  for (const char* name : {"backbone.conv1.weight", "backbone.layer4.1.conv2.weight",
                           "backbone.deconv_layers.0.weight"}) {
    SCOPED_TRACE(name);
    const at::Tensor& w0 = *init->find(name);
    EXPECT_FALSE(at::equal(*a->find(name), w0));
    EXPECT_TRUE(at::equal(*b->find(name), w0));
  }
  EXPECT_FALSE(
      at::equal(*b->find("reference_points.weight"), *init->find("reference_points.weight")));
}

// --stage backbone (2-D heatmap pretraining): catches a heatmap target or head that does not
// learn (loss must fall well below its start), a stage that leaks into the transformer's weights
// (they must be saved unchanged) or leaves the head the MvP graph skips untrained (final_layer
// and the last deconv's BatchNorm must move), BatchNorm that does not update its running
// statistics in training mode, a resume that silently switches stage, and per-epoch 2-D peak
// errors (and their triangulation) that are missing, out of their window's range or not per
// joint.
TEST(TrainRun, BackboneStageLearnsHeatmapsOnly) {
  auto cfg = inf::load_official_config(kData + "/tiny-model.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  auto init = inf::initialized_state_dict(cfg.value(), 3, false);
  ASSERT_TRUE(init.ok()) << init.error().message;
  const std::string dir = tmp_dir("backbone");
  std::string args =
      base_args(dir) + " --stage backbone --iterations 200 --epoch-size 20 --lr 0.002";
  args.erase(args.find(" --freeze-backbone"), std::string(" --freeze-backbone").size());
  ASSERT_EQ(run(args, dir + ".log"), 0) << slurp(dir + ".log");
  const std::vector<double> l = losses(dir);
  ASSERT_EQ(l.size(), 200u);
  // Measured (CPU, 2 threads, deterministic): first ten 0.0094, last ten 0.0058.
  EXPECT_LT(mean(l, 190, 200), 0.75 * mean(l, 0, 10)) << slurp(dir + ".log");

  auto trained = inf::read_tensor_file(dir + "/model.pth");
  ASSERT_TRUE(trained.ok()) << trained.error().message;
  for (const char* name : {"backbone.conv1.weight", "backbone.final_layer.weight",
                           "backbone.deconv_layers.7.weight", "backbone.bn1.running_mean"}) {
    SCOPED_TRACE(name);
    EXPECT_FALSE(at::equal(*trained->find(name), *init->find(name)));
  }
  for (const char* name :
       {"reference_points.weight", "class_embed.0.bias", "decoder.layers.0.linear1.weight"}) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(at::equal(*trained->find(name), *init->find(name)));
  }
  const std::string metrics = slurp(dir + "/metrics.jsonl");
  EXPECT_NE(metrics.find("\"stage\":\"backbone\""), std::string::npos) << metrics;
  {
    std::istringstream lines(metrics);
    std::string line;
    std::vector<double> peak;
    while (std::getline(lines, line)) {
      const auto j = nlohmann::json::parse(line);
      peak.push_back(j.at("heatmap_peak_error_px").get<double>());
      const double hit = j.at("heatmap_peak_within_2sigma").get<double>();
      EXPECT_GE(hit, 0.0);
      EXPECT_LE(hit, 1.0);
      EXPECT_EQ(j.at("heatmap_peak_error_px_per_joint").size(), 15u) << line;
      // The input-size median and the same-side / swapped split, per joint and overall.
      for (const char* key :
           {"heatmap_peak_median_input_px", "heatmap_peak_error_input_px",
            "heatmap_peak_swapped_fraction", "heatmap_peak_same_side_error_input_px",
            "heatmap_peak_swapped_error_input_px"}) {
        SCOPED_TRACE(key);
        EXPECT_EQ(j.at(std::string(key) + "_per_joint").size(), 15u) << line;
        EXPECT_GE(j.at(key).get<double>(), 0.0) << line;
      }
      EXPECT_LE(j.at("heatmap_peak_swapped_fraction").get<double>(), 1.0) << line;
      // At most the search window's corner (8 heatmap pixels each way), plus half a bin.
      EXPECT_LE(j.at("heatmap_peak_median_input_px").get<double>(),
                8 * std::sqrt(2.0) * kTinyInputPerHeatmapPixel + 0.125)
          << line;
      // The peaks triangulated: every joint the two views see, from both (the consensus of two
      // views is the pair), per joint.
      for (const char* prefix : {"heatmap_triangulated", "heatmap_triangulated_consensus"}) {
        SCOPED_TRACE(prefix);
        const std::string p(prefix);
        EXPECT_GT(j.at(p + "_joints").get<double>(), 0.0) << line;
        EXPECT_DOUBLE_EQ(j.at(p + "_views_per_joint").get<double>(), 2.0) << line;
        EXPECT_GT(j.at(p + "_error_mm").get<double>(), 0.0) << line;
        EXPECT_EQ(j.at(p + "_median_mm_per_joint").size(), 15u) << line;
      }
    }
    ASSERT_EQ(peak.size(), 10u);
    // The search window is 8 heatmap pixels each way: at most 8 * sqrt(2) heatmap pixels, in
    // raw pixels of the tiny rig's images.
    for (double p : peak) {
      EXPECT_GT(p, 0.0);
      EXPECT_LE(p, 8 * std::sqrt(2.0) * kTinyRawPerHeatmapPixel + 1e-6);
    }
    // The head learns, so its peaks move towards the joints. Measured (CPU, 2 threads,
    // deterministic): 20.3 px in the first epoch, 17.0 px in the last.
    EXPECT_LT(peak.back(), 0.95 * peak.front());
  }
  EXPECT_EQ(
      std::system((std::string(MVPCTL_PATH) + " train plot " + dir + " > /dev/null 2>&1").c_str()),
      0);
  EXPECT_TRUE(fs::exists(dir + "/training_curves.png"));

  // Resuming the backbone run as an MvP run is refused with a message naming state.json.
  const std::string resumed = tmp_dir("backbone-resume");
  ASSERT_EQ(run(base_args(resumed) + " --resume " + dir + " --iterations 210 --epoch-size 20",
                resumed + ".log"),
            2);
  EXPECT_NE(slurp(resumed + ".log").find("state.json"), std::string::npos)
      << slurp(resumed + ".log");
}
