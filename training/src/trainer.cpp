// The training loop: parameters are the tensors of the official state dict itself (requires_grad
// on the trainable ones), so the model file is written straight from them under the official
// names. The network runs its literal (authors') operation order with the authors' detached
// reference points; BatchNorm stays in eval mode as the authors' train_3d() keeps the backbone.
#include "mvpd/training/trainer.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include "input_limits.hpp"
#include "mvpd/base/atomic_file.hpp"
#include "mvpd/base/input_file.hpp"
#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd/inference/core/network.hpp"
#include "mvpd/inference/core/preprocess.hpp"
#include "mvpd/inference/core/torch_error.hpp"
#include "mvpd/inference/image.hpp"
#include "mvpd/inference/model/official_config.hpp"
#include "mvpd/training/criterion.hpp"
#include "mvpd/training/train_config.hpp"

namespace fs = std::filesystem;

namespace mvpd::training {
namespace {

using Clock = std::chrono::steady_clock;
namespace inf = mvpd::inference;

constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEps = 1e-8;
const char* const kAliasPrefix = "decoder.pose_embed.";

bool starts_with(const std::string& s, const std::string& p) {
  return s.rfind(p, 0) == 0;
}

struct Param {
  std::string name;
  at::Tensor value, exp_avg, exp_avg_sq;
  double lr_mult = 1.0;
};

// Epoch accumulators (saved in state.json so a resume mid-epoch logs the same averages).
struct EpochSums {
  double loss = 0, ce = 0, perjoint = 0, perprojection = 0, class_error = 0, cardinality = 0,
         mpjpe = 0, seconds = 0;
  std::int64_t count = 0, mpjpe_count = 0;
  HeatmapPeakErrors peaks;              // backbone stage: the 2-D head's peak errors
  TriangulatedPeakErrors triangulated;  // backbone stage: the joints triangulated from them
  static nlohmann::json sums_json(const TriangulatedPeakErrors::Sums& t) {
    return {
        {"error", t.error_sum}, {"count", t.count}, {"views", t.views}, {"histogram", t.histogram}};
  }
  static TriangulatedPeakErrors::Sums sums_from(const nlohmann::json& j) {
    TriangulatedPeakErrors::Sums t;
    t.error_sum = j.value("error", std::vector<double>{});
    t.count = j.value("count", std::vector<std::int64_t>{});
    t.views = j.value("views", std::vector<std::int64_t>{});
    t.histogram = j.value("histogram", std::vector<std::int64_t>{});
    return t;
  }
  nlohmann::json to_json() const {
    return {{"loss", loss},
            {"ce", ce},
            {"perjoint", perjoint},
            {"perprojection", perprojection},
            {"class_error", class_error},
            {"cardinality", cardinality},
            {"mpjpe", mpjpe},
            {"seconds", seconds},
            {"count", count},
            {"mpjpe_count", mpjpe_count},
            {"peak_error", peaks.error_sum},
            {"peak_count", peaks.count},
            {"peak_hits", peaks.hits},
            {"peak_swapped", peaks.swapped},
            {"peak_same_side_error", peaks.same_side_error_sum},
            {"peak_swapped_error", peaks.swapped_error_sum},
            {"peak_histogram", peaks.histogram},
            {"triangulated", sums_json(triangulated.all_views)},
            {"triangulated_consensus", sums_json(triangulated.consensus)}};
  }
  static EpochSums from_json(const nlohmann::json& j) {
    EpochSums s;
    s.loss = j.at("loss");
    s.ce = j.at("ce");
    s.perjoint = j.at("perjoint");
    s.perprojection = j.at("perprojection");
    s.class_error = j.at("class_error");
    s.cardinality = j.at("cardinality");
    s.mpjpe = j.at("mpjpe");
    s.seconds = j.at("seconds");
    s.count = j.at("count");
    s.mpjpe_count = j.at("mpjpe_count");
    // Runs saved before the peak errors existed resume with them starting at zero.
    s.peaks.error_sum = j.value("peak_error", std::vector<double>{});
    s.peaks.count = j.value("peak_count", std::vector<std::int64_t>{});
    s.peaks.hits = j.value("peak_hits", std::vector<std::int64_t>{});
    s.peaks.swapped = j.value("peak_swapped", std::vector<std::int64_t>{});
    s.peaks.same_side_error_sum = j.value("peak_same_side_error", std::vector<double>{});
    s.peaks.swapped_error_sum = j.value("peak_swapped_error", std::vector<double>{});
    s.peaks.histogram = j.value("peak_histogram", std::vector<std::int64_t>{});
    s.triangulated.all_views = sums_from(j.value("triangulated", nlohmann::json::object()));
    s.triangulated.consensus =
        sums_from(j.value("triangulated_consensus", nlohmann::json::object()));
    return s;
  }
};

// Whole-file outputs (state.json, the CSV header) are replaced atomically, so a run killed
// mid-write leaves the previous file for --resume.
Status write_text(const fs::path& path, const std::string& text) {
  return write_file_atomically(path.string(), text);
}

Status append_line(const fs::path& path, const std::string& line) {
  std::ofstream f(path, std::ios::app);
  if (!f) return make_error(ErrorCode::kIo, "cannot write " + path.string());
  f << line << '\n';
  if (!f.flush()) return make_error(ErrorCode::kIo, "cannot write " + path.string());
  return {};
}

// Keeps the first `keep` data rows of a per-iteration CSV (the header stays), so that a resume
// from an older checkpoint does not leave rows of iterations it will redo.
Status truncate_csv(const fs::path& path, std::int64_t keep) {
  auto text = read_input_file(path.string(), kTextStateInput);
  if (!text.ok() && text.error().code == ErrorCode::kNotFound) return {};
  if (!text.ok()) return text.error();
  std::istringstream in(*text);
  std::string line, out;
  std::int64_t rows = -1;
  while (std::getline(in, line)) {
    if (rows >= keep) break;
    out += line + "\n";
    ++rows;
  }
  return write_text(path, out);
}

Status truncate_jsonl(const fs::path& path, std::int64_t keep) {
  auto text = read_input_file(path.string(), kTextStateInput);
  if (!text.ok() && text.error().code == ErrorCode::kNotFound) return {};
  if (!text.ok()) return text.error();
  std::istringstream in(*text);
  std::string line, out;
  std::int64_t rows = 0;
  while (rows < keep && std::getline(in, line)) {
    out += line + "\n";
    ++rows;
  }
  return write_text(path, out);
}

class Run {
 public:
  Run(const TrainOptions& o, const std::vector<inf::ViewCamera>& cams, SampleSource& src)
      : opt_(o), cameras_(cams), source_(src) {}

  Result<TrainSummary> go() {
    if (opt_.threads > 0) at::set_num_threads(opt_.threads);
    // The authors' PoseResNet init (normal(0, 0.001) convs, eval-mode BatchNorm) shrinks the
    // activations into float32 denormals within a few layers; on x86 CPUs every denormal
    // operation is ~100x slower, which made the backbone's backward pass dominate a step.
    at::globalContext().setFlushDenormal(true);
    MVPD_ASSIGN_OR_RETURN(model_, inf::load_official_config(opt_.model_config));
    MVPD_ASSIGN_OR_RETURN(train_, load_train_config(opt_.model_config));
    if (static_cast<int>(cameras_.size()) != model_.num_views)
      return make_error(ErrorCode::kInvalidInput, std::to_string(cameras_.size()) +
                                                      " cameras given but " + opt_.model_config +
                                                      " takes " + std::to_string(model_.num_views) +
                                                      " views (DATASET.CAMERA_NUM)");
    if (opt_.iterations <= 0 || opt_.epoch_size <= 0)
      return make_error(ErrorCode::kInvalidInput, "--iterations and --epoch-size must be positive");
    loss_.weight_ce = train_.loss_weight_loss_ce;
    loss_.weight_perjoint = train_.loss_pose_perjoint;
    loss_.use_perprojection = train_.use_loss_pose_perprojection;
    loss_.aux_loss = train_.aux_loss;
    loss_.abs_match = train_.match_coord == "abs";
    if (opt_.projection_weight >= 0) loss_.weight_perprojection = opt_.projection_weight;
    base_lr_ = opt_.lr > 0 ? opt_.lr : train_.lr;
    if (!opt_.lr_milestones.empty()) {
      train_.lr_decay_epoch = opt_.lr_milestones;
      train_.cosine_t_max = 0;
    }
    device_ = at::Device(opt_.device);
    if (device_.is_cuda() && !at::hasCUDA())
      return make_error(ErrorCode::kInvalidInput,
                        "--device " + opt_.device + ": this LibTorch has no CUDA support");
    for (const auto& c : cameras_) {
      inf::ViewInput v;
      v.camera = c;
      v.affine = inf::official_affine(c.width, c.height, model_.image_width, model_.image_height);
      views_.push_back(v);
    }
    std::error_code ec;
    fs::create_directories(opt_.out_dir, ec);
    if (ec)
      return make_error(ErrorCode::kIo, "cannot create " + opt_.out_dir + ": " + ec.message());
    MVPD_TRY(load_weights());
    return loop();
  }

 private:
  // --drop-views: the views present in this iteration's sample (empty: every view), from the seed
  // and the iteration, so a resumed run drops the same ones.
  std::vector<bool> dropped_views() const {
    if (!(opt_.drop_views > 0) || views_.size() < 2) return {};
    std::mt19937_64 rng(opt_.seed * 0xD1B54A32D192ED03ULL + static_cast<std::uint64_t>(iteration_));
    std::bernoulli_distribution drop(opt_.drop_views);
    std::vector<bool> present(views_.size());
    bool any = false;
    for (std::size_t v = 0; v < present.size(); ++v) any |= (present[v] = !drop(rng));
    if (!any)
      present[std::uniform_int_distribution<std::size_t>(0, present.size() - 1)(rng)] = true;
    return present;
  }

  Status load_weights() {
    inf::TensorDict dict;
    std::string from;
    if (!opt_.resume_dir.empty()) {
      from = (fs::path(opt_.resume_dir) / "model.pth").string();
    } else if (!opt_.init_checkpoint.empty()) {
      from = opt_.init_checkpoint;
    }
    if (!from.empty()) {
      MVPD_ASSIGN_OR_RETURN(dict, inf::read_tensor_file(from));
      MVPD_TRY(inf::validate_state_dict(dict, model_, from));
    } else {
      MVPD_ASSIGN_OR_RETURN(dict, inf::initialized_state_dict(model_, opt_.seed, false));
    }
    // float32 on the device, one tensor per official name; aliases share their original.
    std::map<std::string, at::Tensor> by_name;
    for (auto& [name, t] : dict.entries) by_name[name] = t;
    const auto layout = inf::official_state_dict_layout(model_);
    for (const auto& spec : layout) {
      if (starts_with(spec.name, kAliasPrefix)) continue;
      at::Tensor t = by_name.at(spec.name);
      t = spec.integer ? t.to(device_).clone() : t.to(device_, at::kFloat).clone().contiguous();
      state_.entries.emplace_back(spec.name, t);
    }
    std::map<std::string, at::Tensor> own;
    for (auto& [n, t] : state_.entries) own[n] = t;
    inf::TensorDict ordered;
    for (const auto& spec : layout) {
      const std::string src = starts_with(spec.name, kAliasPrefix)
                                  ? spec.name.substr(std::string("decoder.").size())
                                  : spec.name;
      ordered.entries.emplace_back(spec.name, own.at(src));
    }
    state_ = std::move(ordered);

    auto net =
        inf::MvPNetwork::create(model_, state_, from.empty() ? "(initialised)" : from, device_);
    if (!net.ok()) return net.error();
    net_ = std::make_unique<inf::MvPNetwork>(std::move(net).value());
    net_->set_literal_order(true);
    net_->set_detach_references(true);
    net_->set_batchnorm_training(backbone_stage());
    // The authors train the decoder with DECODER.dropout (0.1 unless the config says otherwise).
    if (!backbone_stage()) net_->set_dropout(opt_.dropout >= 0 ? opt_.dropout : model_.dropout);
    for (auto& [n, t] : state_.entries) by_name_[n] = t;

    for (const auto& spec : layout) {
      if (spec.integer || starts_with(spec.name, kAliasPrefix)) continue;
      if (spec.name.find("running_") != std::string::npos) continue;
      const bool backbone = starts_with(spec.name, "backbone.");
      // The backbone stage also trains the head the MvP graph leaves out (final_layer and the
      // last deconv's BatchNorm): the heatmaps come out of it.
      if (backbone_stage() ? !backbone : (!spec.used || (opt_.freeze_backbone && backbone)))
        continue;
      Param p;
      p.name = spec.name;
      p.value = own.at(spec.name);
      p.value.set_requires_grad(true);
      p.exp_avg = at::zeros_like(p.value);
      p.exp_avg_sq = at::zeros_like(p.value);
      if (spec.name.find("reference_points") != std::string::npos ||
          spec.name.find("sampling_offsets") != std::string::npos)
        p.lr_mult = train_.lr_linear_proj_mult;
      params_.push_back(std::move(p));
    }

    if (!opt_.resume_dir.empty()) {
      const fs::path rd(opt_.resume_dir);
      const std::string spath = (rd / "state.json").string();
      MVPD_ASSIGN_OR_RETURN(const std::string state, read_input_file(spath, kTextStateInput));
      try {
        auto j = nlohmann::json::parse(state);
        iteration_ = j.at("iteration").get<std::int64_t>();
        adam_step_ = j.at("adam_step").get<std::int64_t>();
        sums_ = EpochSums::from_json(j.at("epoch_sums"));
        const std::string stage = j.value("stage", std::string("mvp"));
        if (stage != (backbone_stage() ? "backbone" : "mvp"))
          return make_error(ErrorCode::kInvalidInput, spath + ": the run trained --stage " + stage +
                                                          "; resume it with the same stage");
        if (j.at("epoch_size").get<int>() != opt_.epoch_size)
          return make_error(ErrorCode::kInvalidInput,
                            spath + ": the run used --epoch-size " +
                                std::to_string(j.at("epoch_size").get<int>()) + ", not " +
                                std::to_string(opt_.epoch_size));
      } catch (const nlohmann::json::exception& e) {
        return make_error(ErrorCode::kInvalidInput, spath + ": " + e.what());
      }
      const std::string opath = (rd / "optimizer.pth").string();
      MVPD_ASSIGN_OR_RETURN(auto ostate, inf::read_tensor_file(opath));
      for (auto& p : params_) {
        const at::Tensor* m = ostate.find("exp_avg/" + p.name);
        const at::Tensor* v = ostate.find("exp_avg_sq/" + p.name);
        if (!m || !v || m->sizes() != p.value.sizes() || v->sizes() != p.value.sizes())
          return make_error(ErrorCode::kInvalidInput,
                            opath + ": no Adam state of the right shape for " + p.name +
                                " (was the run made with the same model config and "
                                "--freeze-backbone setting?)");
        p.exp_avg = m->to(device_, at::kFloat).clone();
        p.exp_avg_sq = v->to(device_, at::kFloat).clone();
      }
      const fs::path od(opt_.out_dir);
      std::error_code ec;
      if (!fs::equivalent(rd, od, ec)) {
        for (const char* name : {"iterations.csv", "metrics.jsonl"})
          if (fs::exists(rd / name))
            fs::copy_file(rd / name, od / name, fs::copy_options::overwrite_existing, ec);
      }
      MVPD_TRY(truncate_csv(od / "iterations.csv", iteration_));
      MVPD_TRY(truncate_jsonl(od / "metrics.jsonl", iteration_ / opt_.epoch_size));
    } else {
      const fs::path od(opt_.out_dir);
      MVPD_TRY(write_text(od / "iterations.csv", backbone_stage()
                                                     ? "iteration,loss,loss_heatmap,grad_norm,lr\n"
                                                     : "iteration,loss,loss_ce,loss_pose_perjoint,"
                                                       "loss_pose_perprojection,grad_norm,lr\n"));
      MVPD_TRY(write_text(od / "metrics.jsonl", ""));
    }
    return {};
  }

  Result<at::Tensor> input_batch(const TrainSample& s) {
    if (static_cast<int>(s.images.size()) != model_.num_views)
      return make_error(ErrorCode::kInvalidInput, "sample has " + std::to_string(s.images.size()) +
                                                      " images, the model takes " +
                                                      std::to_string(model_.num_views));
    std::vector<at::Tensor> inputs;
    for (std::size_t v = 0; v < s.images.size(); ++v) {
      const cv::Mat& img = s.images[v];
      const auto& cam = views_[v].camera;
      if (img.type() != CV_8UC3 || img.cols != cam.width || img.rows != cam.height)
        return make_error(ErrorCode::kInvalidInput,
                          "sample view " + std::to_string(v) + " is not an 8-bit BGR image of " +
                              std::to_string(cam.width) + "x" + std::to_string(cam.height));
      cv::Mat crop = inf::crop_exact(img, views_[v].affine, model_.image_width, model_.image_height,
                                     model_.color_rgb);
      auto t = at::from_blob(crop.data, {crop.rows, crop.cols, 3}, at::kByte).clone().to(device_);
      inputs.push_back(inf::normalize_image(t, false));
    }
    return at::stack(inputs);
  }

  Result<Target> target(const TrainSample& s) {
    const int J = model_.output_joints();
    const int64_t G = static_cast<int64_t>(s.persons_mm.size());
    std::vector<float> v;
    for (const auto& p : s.persons_mm) {
      if (static_cast<int>(p.size()) != J)
        return make_error(ErrorCode::kInvalidInput,
                          "sample person has " + std::to_string(p.size()) +
                              " joints, the model predicts " + std::to_string(J));
      for (const auto& j : p) v.insert(v.end(), j.begin(), j.end());
    }
    Target t;
    t.joints_mm = G == 0 ? at::zeros({0, J, 3}) : at::tensor(v).view({G, J, 3});
    t.vis = at::ones({G, J});
    if (!s.vis.empty()) {
      if (static_cast<int64_t>(s.vis.size()) != G)
        return make_error(ErrorCode::kInvalidInput, "sample has visibility for " +
                                                        std::to_string(s.vis.size()) + " of " +
                                                        std::to_string(G) + " persons");
      for (int64_t g = 0; g < G; ++g) {
        if (static_cast<int>(s.vis[g].size()) != J)
          return make_error(ErrorCode::kInvalidInput, "sample person has visibility for " +
                                                          std::to_string(s.vis[g].size()) +
                                                          " joints, not " + std::to_string(J));
        t.vis[g].copy_(at::tensor(s.vis[g]));
      }
    }
    return t;
  }

  bool backbone_stage() const { return opt_.stage == TrainStage::kBackbone; }

  // Every person's joints projected into view v, in heatmap pixels: {x, y}, each [G * J] float32.
  std::pair<at::Tensor, at::Tensor> heatmap_coords(const Target& tgt, std::size_t v, int64_t h,
                                                   int64_t w) const {
    const int64_t G = tgt.joints_mm.size(0), J = tgt.joints_mm.size(1);
    const double sx = static_cast<double>(w) / model_.image_width;
    const double sy = static_cast<double>(h) / model_.image_height;
    auto uv = project_pose(tgt.joints_mm.reshape({G * J, 3}).to(at::kDouble),
                           views_[v].camera);  // [P, 2] raw pixels
    const auto& A = views_[v].affine;
    auto u = uv.select(1, 0), q = uv.select(1, 1);
    return {((A[0] * u + A[1] * q + A[2]) * sx).to(at::kFloat),
            ((A[3] * u + A[4] * q + A[5]) * sy).to(at::kFloat)};
  }

  // Ground-truth heatmaps [V, J, h, w] at the network's heatmap resolution: per view, a Gaussian
  // (sigma in heatmap pixels) at every person's projected joint, persons max-combined as in
  // VoxelPose's generate_target, but centred at the exact sub-pixel position instead of the
  // rounded one (the rounding costs up to half a heatmap pixel of localisation).
  at::Tensor heatmap_target(const Target& tgt, int64_t h, int64_t w) const {
    const int64_t V = static_cast<int64_t>(views_.size());
    const int64_t G = tgt.joints_mm.size(0), J = tgt.joints_mm.size(1);
    if (G == 0) return at::zeros({V, J, h, w}, at::TensorOptions().device(device_));
    auto xs = at::arange(w, at::kFloat).view({1, 1, w});
    auto ys = at::arange(h, at::kFloat).view({1, h, 1});
    const double denom = 2 * opt_.heatmap_sigma * opt_.heatmap_sigma;
    std::vector<at::Tensor> maps;
    for (int64_t v = 0; v < V; ++v) {
      auto [hx, hy] = heatmap_coords(tgt, static_cast<std::size_t>(v), h, w);
      auto g =
          at::exp(-((xs - hx.view({G * J, 1, 1})).pow(2) + (ys - hy.view({G * J, 1, 1})).pow(2)) /
                  denom);  // [P, h, w]
      g = at::nan_to_num(g, 0.0, 0.0, 0.0);
      maps.push_back(std::get<0>(g.view({G, J, h, w}).max(0)));
    }
    return at::stack(maps).to(device_);
  }

  // How well the 2-D head localises joints, for the backbone stage's curves: MvP's decoder sees
  // the world only through these features, so a joint the head cannot find is one the decoder
  // cannot place. Errors in raw-image pixels, so that rigs of other resolutions compare, and at
  // the model's input size (what the network sees), split by whether the peak took the
  // same person's mirror joint.
  static constexpr int kPeakSearch = 8;  // heatmap pixels
  void add_peak_errors(const at::Tensor& heat, const Target& tgt) {
    at::NoGradGuard no_grad;
    const int64_t G = tgt.joints_mm.size(0), J = tgt.joints_mm.size(1);
    if (G == 0) return;
    const int64_t h = heat.size(2), w = heat.size(3);
    const double heat_per_input = static_cast<double>(w) / model_.image_width;
    const auto mirror = joint_mirror(static_cast<int>(J));
    std::vector<at::Tensor> maps, xs, ys;
    for (std::size_t v = 0; v < views_.size(); ++v) {
      auto [hx, hy] = heatmap_coords(tgt, v, h, w);
      maps.push_back(heat[static_cast<int64_t>(v)]);
      xs.push_back(hx.view({G, J}));
      ys.push_back(hy.view({G, J}));
      // Raw-image pixels per heatmap pixel: the crop's scale (the affine has no shear).
      const auto& A = views_[v].affine;
      const double raw_per_heat =
          1.0 / (heat_per_input * std::sqrt(std::abs(A[0] * A[4] - A[1] * A[3])));
      add_heatmap_peak_errors(heat[static_cast<int64_t>(v)], hx.view({G, J}), hy.view({G, J}),
                              kPeakSearch, 2 * opt_.heatmap_sigma, raw_per_heat,
                              1.0 / heat_per_input, mirror, sums_.peaks);
    }
    add_triangulated_peak_errors(maps, xs, ys, views_, 1.0 / heat_per_input, tgt.joints_mm,
                                 kPeakSearch, 2 * opt_.heatmap_sigma, sums_.triangulated);
  }

  // PoseResNet's 2-D head on the last deconv (BatchNorm + ReLU + final_layer) and
  // JointsMSELoss: 0.5 * mean squared error over views, joints and pixels.
  std::pair<at::Tensor, at::Tensor> heatmap_loss(const at::Tensor& images, const Target& tgt) {
    auto raw = net_->backbone_deconvs(images);
    const int n = static_cast<int>(raw.size());
    const std::string bn = "backbone.deconv_layers." + std::to_string(3 * (n - 1) + 1);
    auto x =
        at::relu(at::batch_norm(raw.back(), by_name_.at(bn + ".weight"), by_name_.at(bn + ".bias"),
                                by_name_.at(bn + ".running_mean"), by_name_.at(bn + ".running_var"),
                                /*training=*/true, 0.1, 1e-5, /*cudnn_enabled=*/true));
    const at::Tensor& fw = by_name_.at("backbone.final_layer.weight");
    auto heat = at::conv2d(x, fw, by_name_.at("backbone.final_layer.bias"), 1, fw.size(2) / 2);
    auto target = heatmap_target(tgt, heat.size(2), heat.size(3));
    return {0.5 * (heat - target).pow(2).mean(), heat};
  }

  double clip_and_norm() {
    std::vector<at::Tensor> norms;
    for (auto& p : params_)
      if (p.value.grad().defined()) norms.push_back(p.value.grad().norm(2));
    if (norms.empty()) return 0;
    const double total = at::stack(norms).norm(2).item<double>();
    if (train_.clip_max_norm > 0) {
      const double coef = train_.clip_max_norm / (total + 1e-6);
      if (coef < 1)
        for (auto& p : params_)
          if (p.value.grad().defined()) p.value.grad().mul_(coef);
    }
    return total;
  }

  // torch.optim.Adam (AdamW: decoupled weight decay 1e-4), one step for all groups.
  void adam_step(double lr) {
    at::NoGradGuard no_grad;
    ++adam_step_;
    const double bc1 = 1 - std::pow(kBeta1, static_cast<double>(adam_step_));
    const double bc2 = 1 - std::pow(kBeta2, static_cast<double>(adam_step_));
    for (auto& p : params_) {
      const at::Tensor& g = p.value.grad();
      if (!g.defined()) continue;
      const double plr = lr * p.lr_mult;
      if (train_.optimizer == "adamw") p.value.mul_(1 - plr * 1e-4);
      p.exp_avg.mul_(kBeta1).add_(g, 1 - kBeta1);
      p.exp_avg_sq.mul_(kBeta2).addcmul_(g, g, 1 - kBeta2);
      auto denom = (p.exp_avg_sq.sqrt() / std::sqrt(bc2)).add_(kEps);
      p.value.addcdiv_(p.exp_avg, denom, -plr / bc1);
    }
  }

  Status save() {
    const fs::path od(opt_.out_dir);
    inf::TensorDict model_file;
    for (auto& [n, t] : state_.entries) model_file.entries.emplace_back(n, t.detach());
    MVPD_TRY(inf::write_tensor_file((od / "model.pth").string(), model_file));
    inf::TensorDict ostate;
    for (auto& p : params_) {
      ostate.entries.emplace_back("exp_avg/" + p.name, p.exp_avg);
      ostate.entries.emplace_back("exp_avg_sq/" + p.name, p.exp_avg_sq);
    }
    ostate.entries.emplace_back("step", at::tensor(std::vector<int64_t>{adam_step_}));
    MVPD_TRY(inf::write_tensor_file((od / "optimizer.pth").string(), ostate));
    nlohmann::json j = {{"iteration", iteration_},
                        {"adam_step", adam_step_},
                        {"epoch_size", opt_.epoch_size},
                        {"seed", opt_.seed},
                        {"model_config", opt_.model_config},
                        {"base_lr", base_lr_},
                        {"freeze_backbone", opt_.freeze_backbone},
                        {"drop_views", opt_.drop_views},
                        {"dropout", opt_.dropout >= 0 ? opt_.dropout : model_.dropout},
                        {"stage", backbone_stage() ? "backbone" : "mvp"},
                        {"projection_weight", loss_.weight_perprojection},
                        {"epoch_sums", sums_.to_json()}};
    return write_text(od / "state.json", j.dump(2) + "\n");
  }

  // Per joint and over all joints: mean peak error (raw-image pixels), fraction of hits, and at
  // the model's input size the median, the mean, the fraction of swapped peaks and the mean of
  // the same-side and of the swapped peaks. Fields a resumed old state lacks read as zero.
  nlohmann::json peak_metrics() const {
    const auto& p = sums_.peaks;
    const auto get = [](const auto& v, std::size_t j) {
      return j < v.size() ? static_cast<double>(v[j]) : 0.0;
    };
    const auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
    std::vector<double> per_joint, median, input, swapped, same_side, swapped_error;
    double error = 0, count = 0, hits = 0, n_swapped = 0, same_sum = 0, swapped_sum = 0;
    for (std::size_t j = 0; j < p.error_sum.size(); ++j) {
      const double c = get(p.count, j), s = get(p.swapped, j);
      const double e_same = get(p.same_side_error_sum, j), e_swapped = get(p.swapped_error_sum, j);
      per_joint.push_back(ratio(p.error_sum[j], c));
      median.push_back(heatmap_peak_median_px(p, static_cast<int>(j)));
      input.push_back(ratio(e_same + e_swapped, c));
      swapped.push_back(ratio(s, c));
      same_side.push_back(ratio(e_same, c - s));
      swapped_error.push_back(ratio(e_swapped, s));
      error += p.error_sum[j];
      count += c;
      hits += get(p.hits, j);
      n_swapped += s;
      same_sum += e_same;
      swapped_sum += e_swapped;
    }
    return {{"heatmap_peak_error_px", ratio(error, count)},
            {"heatmap_peak_within_2sigma", ratio(hits, count)},
            {"heatmap_peak_error_px_per_joint", per_joint},
            {"heatmap_peak_median_input_px", heatmap_peak_median_px(p, -1)},
            {"heatmap_peak_median_input_px_per_joint", median},
            {"heatmap_peak_error_input_px", ratio(same_sum + swapped_sum, count)},
            {"heatmap_peak_error_input_px_per_joint", input},
            {"heatmap_peak_swapped_fraction", ratio(n_swapped, count)},
            {"heatmap_peak_swapped_fraction_per_joint", swapped},
            {"heatmap_peak_same_side_error_input_px", ratio(same_sum, count - n_swapped)},
            {"heatmap_peak_same_side_error_input_px_per_joint", same_side},
            {"heatmap_peak_swapped_error_input_px", ratio(swapped_sum, n_swapped)},
            {"heatmap_peak_swapped_error_input_px_per_joint", swapped_error}};
  }

  // The joints triangulated from the peaks, from all views and from the consensus: mean and
  // median error (mm) overall and per joint, how many and from how many views on average.
  nlohmann::json triangulated_metrics() const {
    nlohmann::json out;
    const auto add = [&](const std::string& prefix, const TriangulatedPeakErrors::Sums& t) {
      std::vector<double> mean, median;
      double error = 0, count = 0, views = 0;
      for (std::size_t j = 0; j < t.error_sum.size(); ++j) {
        const double c = j < t.count.size() ? static_cast<double>(t.count[j]) : 0.0;
        mean.push_back(c > 0 ? t.error_sum[j] / c : 0.0);
        median.push_back(triangulated_median_mm(t, static_cast<int>(j)));
        error += t.error_sum[j];
        count += c;
        views += j < t.views.size() ? static_cast<double>(t.views[j]) : 0.0;
      }
      out[prefix + "_error_mm"] = count > 0 ? error / count : 0.0;
      out[prefix + "_median_mm"] = triangulated_median_mm(t, -1);
      out[prefix + "_error_mm_per_joint"] = mean;
      out[prefix + "_median_mm_per_joint"] = median;
      out[prefix + "_joints"] = count;
      out[prefix + "_views_per_joint"] = count > 0 ? views / count : 0.0;
    };
    add("heatmap_triangulated", sums_.triangulated.all_views);
    add("heatmap_triangulated_consensus", sums_.triangulated.consensus);
    return out;
  }

  Status end_epoch(int epoch, double lr) {
    const double n = std::max<std::int64_t>(1, sums_.count);
    if (backbone_stage()) {
      nlohmann::json j = {
          {"epoch", epoch},
          {"iteration", iteration_},
          {"stage", "backbone"},
          {"loss", sums_.loss / n},
          {"loss_heatmap", sums_.loss / n},
          {"lr", lr},
          {"iterations_per_s", sums_.seconds > 0 ? sums_.count / sums_.seconds : 0}};
      j.update(peak_metrics());
      j.update(triangulated_metrics());
      sums_ = EpochSums{};
      return append_line(fs::path(opt_.out_dir) / "metrics.jsonl", j.dump());
    }
    nlohmann::json j = {{"epoch", epoch},
                        {"iteration", iteration_},
                        {"loss", sums_.loss / n},
                        {"loss_ce", sums_.ce / n},
                        {"loss_pose_perjoint", sums_.perjoint / n},
                        {"loss_pose_perprojection", sums_.perprojection / n},
                        {"class_error", sums_.class_error / n},
                        {"cardinality_error", sums_.cardinality / n},
                        {"mpjpe_mm", sums_.mpjpe_count ? sums_.mpjpe / sums_.mpjpe_count : 0.0},
                        {"lr", lr},
                        {"iterations_per_s", sums_.seconds > 0 ? sums_.count / sums_.seconds : 0}};
    sums_ = EpochSums{};
    return append_line(fs::path(opt_.out_dir) / "metrics.jsonl", j.dump());
  }

  // Progress line, epoch metrics and checkpoint after iteration_ was counted.
  Status after_step(int epoch, double lr, int save_every, Clock::time_point& t_window,
                    std::int64_t& window_start) {
    if (opt_.print_every > 0 &&
        (iteration_ % opt_.print_every == 0 || iteration_ == opt_.iterations)) {
      const auto now = Clock::now();
      const double w = std::chrono::duration<double>(now - t_window).count();
      const double ips = w > 0 ? (iteration_ - window_start) / w : 0;
      const double eta = ips > 0 ? (opt_.iterations - iteration_) / ips : 0;
      const std::string msg = fmt::format(
          "train {:>7}/{} [{:3.0f}%] {} | lr {:.2g} | {:.2f} it/s, {:.1f} views/s | eta {:.0f} s",
          iteration_, opt_.iterations, 100.0 * iteration_ / opt_.iterations, detail_, lr, ips,
          ips * model_.num_views, eta);
      if (opt_.on_progress) {
        opt_.on_progress(msg);
      } else {
        spdlog::info("{}", msg);
      }
      t_window = now;
      window_start = iteration_;
    }
    if (iteration_ % opt_.epoch_size == 0) MVPD_TRY(end_epoch(epoch, lr));
    if (iteration_ % save_every == 0 || iteration_ == opt_.iterations) MVPD_TRY(save());
    return {};
  }

  Status backbone_step(const at::Tensor& images, const Target& tgt, double lr, bool first,
                       TrainSummary& summary) {
    const auto t0 = Clock::now();
    auto [loss, heat] = heatmap_loss(images, tgt);
    const double total = loss.item<double>();
    if (!std::isfinite(total))
      return make_error(ErrorCode::kInternal, "heatmap loss became " + std::to_string(total) +
                                                  " at iteration " + std::to_string(iteration_) +
                                                  " (try a lower --lr)");
    add_peak_errors(heat, tgt);
    loss.backward();
    const double grad_norm = clip_and_norm();
    adam_step(lr);
    sums_.loss += total;
    sums_.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    ++sums_.count;
    if (first) summary.first_loss = total;
    summary.last_loss = total;
    char row[160];
    std::snprintf(row, sizeof row, "%lld,%.9g,%.9g,%.9g,%.9g", static_cast<long long>(iteration_),
                  total, total, grad_norm, lr);
    MVPD_TRY(append_line(fs::path(opt_.out_dir) / "iterations.csv", row));
    detail_ = fmt::format("heatmap loss {:.4e} | grad {:.3g}", total, grad_norm);
    return {};
  }

  Result<TrainSummary> loop() {
    TrainSummary summary;
    summary.start_iteration = iteration_;
    const fs::path od(opt_.out_dir);
    const int save_every = opt_.save_every > 0 ? opt_.save_every : opt_.epoch_size;
    const auto t_start = Clock::now();
    auto t_window = t_start;
    std::int64_t window_start = iteration_;
    std::int64_t done = 0;
    try {
      while (iteration_ < opt_.iterations) {
        if (opt_.stop_after >= 0 && done >= opt_.stop_after) break;
        const auto t0 = Clock::now();
        const int epoch = static_cast<int>(iteration_ / opt_.epoch_size);
        const double lr = train_.lr_at(epoch, base_lr_);
        MVPD_ASSIGN_OR_RETURN(TrainSample s, source_.sample(iteration_));
        MVPD_ASSIGN_OR_RETURN(at::Tensor images, input_batch(s));
        MVPD_ASSIGN_OR_RETURN(Target tgt, target(s));

        for (auto& p : params_) p.value.mutable_grad() = at::Tensor();
        if (backbone_stage()) {
          MVPD_TRY(backbone_step(images, tgt, lr, done == 0, summary));
          ++iteration_;
          ++done;
          MVPD_TRY(after_step(epoch, lr, save_every, t_window, window_start));
          continue;
        }
        at::Tensor features_in = images;
        std::vector<at::Tensor> features;
        if (opt_.freeze_backbone) {
          at::NoGradGuard ng;
          features = net_->backbone(features_in);
        } else {
          features = net_->backbone(features_in);
        }
        // Masks from the run's seed and the iteration: a resumed run draws the same ones.
        net_->seed_dropout(opt_.seed * 0x9E3779B97F4A7C15ULL +
                           static_cast<std::uint64_t>(iteration_));
        auto out = net_->decode(features, views_, {}, false, dropped_views());
        Losses losses = compute_losses(out, tgt, views_, model_, loss_);
        const double total = losses.total.item<double>();
        if (!std::isfinite(total))
          return make_error(ErrorCode::kInternal,
                            "loss became " + std::to_string(total) + " at iteration " +
                                std::to_string(iteration_) + " (try a lower --lr)");
        double grad_norm = 0;
        if (total > 0) {
          losses.total.backward();
          grad_norm = clip_and_norm();
          adam_step(lr);
        }
        const auto& last = losses.layers.back();
        const double ce = last.ce.item<double>(), pj = last.perjoint.item<double>(),
                     pp = last.perprojection.item<double>();
        // MPJPE of the final layer's matched predictions (mm), for the curves.
        if (tgt.joints_mm.size(0) > 0) {
          at::NoGradGuard ng;
          const int64_t N = model_.num_instance, J = model_.output_joints();
          auto poses = out.poses.back().squeeze(0).view({N, J, 3}).detach();
          auto gt = tgt.joints_mm.to(device_);
          for (auto [src, t] : match(out.logits.back().squeeze(0), poses, gt, model_, loss_)) {
            auto e = (norm_to_mm(poses[src], model_) - gt[t]).norm(2, -1).mean();
            sums_.mpjpe += e.item<double>();
            ++sums_.mpjpe_count;
          }
        }
        const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
        sums_.loss += total;
        sums_.ce += ce;
        sums_.perjoint += pj;
        sums_.perprojection += pp;
        sums_.class_error += last.class_error;
        sums_.cardinality += last.cardinality_error;
        sums_.seconds += secs;
        ++sums_.count;
        if (done == 0) summary.first_loss = total;
        summary.last_loss = total;

        char row[256];
        std::snprintf(row, sizeof row, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g",
                      static_cast<long long>(iteration_), total, ce, pj, pp, grad_norm, lr);
        MVPD_TRY(append_line(od / "iterations.csv", row));
        ++iteration_;
        ++done;

        detail_ = fmt::format(
            "loss {:.4f} | ce {:.4f} joint {:.2f} mm proj {:.2f} px (final layer) | grad {:.3g}",
            total, ce, pj, pp, grad_norm);
        MVPD_TRY(after_step(epoch, lr, save_every, t_window, window_start));
      }
      if (done > 0 && iteration_ % save_every != 0 && iteration_ != opt_.iterations)
        MVPD_TRY(save());
    } catch (const std::exception& e) {
      return inf::classify_torch_exception(e, "LibTorch failed during training");
    }
    const double secs = std::chrono::duration<double>(Clock::now() - t_start).count();
    summary.end_iteration = iteration_;
    summary.iterations_per_s = secs > 0 ? done / secs : 0;
    summary.checkpoint = (od / "model.pth").string();
    return summary;
  }

  TrainOptions opt_;
  std::vector<inf::ViewCamera> cameras_;
  SampleSource& source_;
  inf::ModelConfig model_;
  TrainConfig train_;
  LossConfig loss_;
  double base_lr_ = 0;
  at::Device device_{at::kCPU};
  std::vector<inf::ViewInput> views_;
  inf::TensorDict state_;
  std::unique_ptr<inf::MvPNetwork> net_;
  std::vector<Param> params_;
  std::int64_t iteration_ = 0, adam_step_ = 0;
  EpochSums sums_;
  std::map<std::string, at::Tensor> by_name_;  // state dict tensors by official name
  std::string detail_;                         // loss part of the next progress line
};

}  // namespace

Result<TrainSummary> train(const TrainOptions& options,
                           const std::vector<inference::ViewCamera>& cameras,
                           SampleSource& source) {
  try {
    Run run(options, cameras, source);
    return run.go();
  } catch (const std::exception& e) {
    // Setting up the run (weights, optimizer state, device): out of memory is kResourceExhausted.
    return inference::classify_torch_exception(e, "LibTorch failed");
  }
}

}  // namespace mvpd::training
