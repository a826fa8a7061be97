// Pipeline: LibTorch exceptions become mvpd::Error through classify_torch_exception
// (torch_error.hpp).
#include "mvpd/inference/pipeline.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <ATen/record_function.h>

#include <chrono>

#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/core/cpu_arena.hpp"
#include "mvpd/inference/core/network.hpp"
#include "mvpd/inference/core/preprocess.hpp"
#include "mvpd/inference/core/torch_error.hpp"
#include "mvpd/inference/image.hpp"

namespace mvpd::inference {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Waits for queued device work (CUDA is asynchronous) so stage times are real.
void sync(const at::Tensor& t) {
  if (t.defined() && t.is_cuda()) (void)t.flatten()[0].item<float>();
}

}  // namespace

int suppress_duplicates(PoseBatch& persons, const DuplicateSuppression& options,
                        std::vector<int>& scratch) {
  const int n = persons.size(), J = persons.joints_per_person();
  if (n < 2 || J <= 0) return 0;
  std::vector<int>& order = scratch;
  order.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  // Ties by query order; std::sort, unlike stable_sort, needs no buffer.
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return persons.score(a) > persons.score(b) || (persons.score(a) == persons.score(b) && a < b);
  });
  const double limit2 = options.joint_mm * options.joint_mm;
  const double needed = options.joint_fraction * J;
  // order[0..kept) are the survivors so far, by score.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const float* a = persons.joints_mm(order[i]);
    bool duplicate = false;
    for (std::size_t k = 0; k < kept && !duplicate; ++k) {
      const float* b = persons.joints_mm(order[k]);
      int close = 0;
      for (int j = 0; j < J; ++j) {
        const double dx = a[3 * j] - b[3 * j], dy = a[3 * j + 1] - b[3 * j + 1],
                     dz = a[3 * j + 2] - b[3 * j + 2];
        if (dx * dx + dy * dy + dz * dz <= limit2) ++close;
      }
      duplicate = close >= needed;
    }
    if (!duplicate) order[kept++] = order[i];
  }
  order.resize(kept);
  std::sort(order.begin(), order.end());
  persons.retain(order);
  return n - static_cast<int>(kept);
}

struct Pipeline::Impl {
  ModelConfig config;
  PipelineOptions options;
  std::vector<ViewInput> views;
  std::unique_ptr<MvPNetwork> net;
  std::vector<at::Tensor> rays;  // per-rig cache, computed on the first run
  // The host pixel path's buffers, allocated on the first run and reused (like the rays): one
  // network-size crop per view and the [V, 3, h, w] float input the normalizer writes into.
  std::vector<cv::Mat> crops;
  at::Tensor input;
  std::unique_ptr<InputNormalizer> normalizer;
  std::vector<bool> present;              // per run: which views have an image
  std::vector<const float*> refine_maps;  // per run: each present view's heatmaps
  std::vector<int> kept;                  // per run: the duplicate suppression's survivors
  std::vector<PeakRay> refine_rays;       // per run: the refinement's rays of one joint
};

Pipeline::Pipeline(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Pipeline::~Pipeline() = default;
const ModelConfig& Pipeline::config() const {
  return impl_->config;
}

Result<std::unique_ptr<Pipeline>> Pipeline::create(const ModelConfig& config,
                                                   const std::string& checkpoint_path,
                                                   std::vector<ViewCamera> cameras,
                                                   const PipelineOptions& options) {
  MVPD_TRY(config.validate());
  if (static_cast<int>(cameras.size()) != config.num_views)
    return make_error(ErrorCode::kInvalidInput,
                      "the model takes " + std::to_string(config.num_views) +
                          " views (DATASET.CAMERA_NUM) but " + std::to_string(cameras.size()) +
                          " cameras were given");
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->options = options;
  for (auto& cam : cameras) {
    if (cam.width <= 0 || cam.height <= 0)
      return make_error(ErrorCode::kInvalidInput, "a camera has no image size");
    ViewInput v;
    v.camera = cam;
    v.affine = official_affine(cam.width, cam.height, config.image_width, config.image_height);
    impl->views.push_back(v);
  }
  // at::Device throws for a malformed device string: that is the user's flag.
  MVPD_ASSIGN_OR_RETURN(
      at::Device device,
      torch_guard("device '" + options.device + "'", TorchOrigin::kInputData,
                  [&]() -> Result<at::Device> { return at::Device(options.device); }));
  MVPD_TRY(torch_guard("loading the model", [&]() -> Status {
    if (options.threads > 0) at::set_num_threads(options.threads);
    if (device.is_cuda() && !at::hasCUDA())
      return make_error(ErrorCode::kInvalidInput,
                        "device " + options.device + ": this LibTorch build has no CUDA support");
    if (!device.is_cpu() && !device.is_cuda())
      return make_error(ErrorCode::kInvalidInput,
                        "device " + options.device + " is not cpu or cuda");
    // Activations come from the caching arena: no fresh mmap (and kernel page zeroing) per
    // large tensor per frame set.
    if (device.is_cpu()) install_cpu_arena();
    if (options.half && options.bf16)
      return make_error(ErrorCode::kInvalidInput, "choose float16 or bfloat16, not both");
    const auto precision = options.half   ? BackbonePrecision::kFloat16
                           : options.bf16 ? BackbonePrecision::kBFloat16
                                          : BackbonePrecision::kFloat32;
    MVPD_ASSIGN_OR_RETURN(TensorDict weights, read_tensor_file(checkpoint_path));
    MVPD_ASSIGN_OR_RETURN(MvPNetwork net,
                          MvPNetwork::create(config, weights, checkpoint_path, device, precision));
    if (options.refine.enabled && !net.has_heatmap_head())
      return make_error(ErrorCode::kInvalidInput,
                        "checkpoint " + checkpoint_path +
                            ": heatmap refinement needs the backbone's 2-D head "
                            "(backbone.final_layer and the last deconv's BatchNorm, one map per "
                            "joint), which it lacks");
    impl->net = std::make_unique<MvPNetwork>(std::move(net));
    return {};
  }));
  return std::unique_ptr<Pipeline>(new Pipeline(std::move(impl)));
}

Result<FrameResult> Pipeline::run(const std::vector<cv::Mat>& frames, double threshold,
                                  bool with_layers) {
  FrameResult result;
  MVPD_TRY(run(frames, threshold, result, with_layers));
  return result;
}

Status Pipeline::run(const std::vector<cv::Mat>& frames, double threshold, FrameResult& result,
                     bool with_layers) {
  Impl& s = *impl_;
  const ModelConfig& c = s.config;
  result.persons.clear(c.output_joints());
  result.layers.clear();
  result.refined_joints = 0;
  result.suppressed = 0;
  result.timing = StageTimes{};
  if (static_cast<int>(frames.size()) != c.num_views)
    return make_error(ErrorCode::kInvalidInput, "the model takes " + std::to_string(c.num_views) +
                                                    " images, got " +
                                                    std::to_string(frames.size()));
  std::vector<bool>& present = s.present;
  present.assign(frames.size(), true);
  bool any = false;
  for (std::size_t v = 0; v < frames.size(); ++v) {
    const auto& f = frames[v];
    const auto& cam = s.views[v].camera;
    if (f.empty()) {
      present[v] = false;  // a lost camera: masked out, not shown black
      continue;
    }
    any = true;
    if (f.type() != CV_8UC3)
      return make_error(ErrorCode::kInvalidInput,
                        "image " + std::to_string(v) + " is not an 8-bit 3-channel image");
    if (f.cols != cam.width || f.rows != cam.height)
      return make_error(ErrorCode::kInvalidInput,
                        "image " + std::to_string(v) + " is " + std::to_string(f.cols) + "x" +
                            std::to_string(f.rows) + " but its camera is calibrated for " +
                            std::to_string(cam.width) + "x" + std::to_string(cam.height));
  }
  if (!any) return make_error(ErrorCode::kInvalidInput, "every view is absent: no image to run on");
  try {
    at::NoGradGuard no_grad;
    const auto device = s.net->device();
    const auto t0 = Clock::now();
    const int V = c.num_views, W = c.image_width, H = c.image_height;
    at::Tensor batch;
    if (!s.options.device_preprocess && s.crops.empty()) s.crops.resize(frames.size());
    if (s.options.device_preprocess) {
      // Upload the raw uint8 frame once; crop, swap and normalise with tensor ops on the device.
      std::vector<at::Tensor> inputs;
      for (std::size_t v = 0; v < frames.size(); ++v) {
        if (!present[v]) {
          inputs.push_back(at::zeros({3, H, W}, at::TensorOptions().device(device)));
          continue;
        }
        cv::Mat f = frames[v].isContinuous() ? frames[v] : frames[v].clone();
        auto raw = at::from_blob(f.data, {f.rows, f.cols, 3}, at::kByte).to(device);
        auto crop = warp_affine_linear_u8(raw, s.views[v].affine, W, H);
        inputs.push_back(normalize_image(crop, c.color_rgb));
      }
      batch = at::stack(inputs);
    } else if (device.is_cpu()) {
      // One conversion per view: the camera's BGR frame is warped straight into the reused crop
      // (no full-frame colour conversion), and one pass swaps the channels and normalises it
      // into the reused network input (bit-exact with crop_exact + normalize_image).
      if (!s.normalizer) s.normalizer = std::make_unique<InputNormalizer>();
      if (!s.input.defined()) s.input = at::empty({V, 3, H, W}, at::kFloat);
      float* planes = s.input.data_ptr<float>();
      for (std::size_t v = 0; v < frames.size(); ++v) {
        if (!present[v]) {
          std::fill_n(planes + v * std::size_t(3) * H * W, std::size_t(3) * H * W, 0.0f);
          continue;
        }
        cv::Mat& crop = s.crops[v];
        warp_crop(frames[v], s.views[v].affine, W, H, crop);
        (*s.normalizer)(crop.data, W, H, crop.step[0], c.color_rgb,
                        planes + v * std::size_t(3) * H * W);
      }
      batch = s.input;
    } else {
      // CUDA with host cropping: warp into the reused crop, upload its bytes, and swap and
      // normalise at network size on the device.
      std::vector<at::Tensor> inputs;
      for (std::size_t v = 0; v < frames.size(); ++v) {
        if (!present[v]) {
          inputs.push_back(at::zeros({3, H, W}, at::TensorOptions().device(device)));
          continue;
        }
        cv::Mat& crop = s.crops[v];
        warp_crop(frames[v], s.views[v].affine, W, H, crop);
        auto t = at::from_blob(crop.data, {H, W, 3}, {static_cast<int64_t>(crop.step[0]), 3, 1},
                               at::kByte)
                     .to(device);
        inputs.push_back(normalize_image(t, c.color_rgb));
      }
      batch = at::stack(inputs);
    }
    sync(batch);
    const auto t1 = Clock::now();
    auto cancelled = [&] { return s.options.cancel != nullptr && s.options.cancel->load(); };
    if (cancelled()) return make_error(ErrorCode::kCancelled, "inference cancelled");
    std::vector<at::Tensor> features;
    at::Tensor heatmaps;
    {
      // Named scopes let `mvpctl bench --profile` attribute operators to stages; free when no
      // profiler is active.
      RECORD_USER_SCOPE("mvpd::backbone");
      features =
          s.options.refine.enabled ? s.net->backbone(batch, heatmaps) : s.net->backbone(batch);
      sync(features.back());
    }
    const auto t2 = Clock::now();
    if (cancelled()) return make_error(ErrorCode::kCancelled, "inference cancelled");
    NetworkOutput out;
    {
      RECORD_USER_SCOPE("mvpd::decoder");
      if (s.rays.empty()) s.rays = s.net->camera_embeddings(features, s.views);
      out = s.net->decode(features, s.views, s.rays, false, present);
      sync(out.poses.back());
    }
    const auto t3 = Clock::now();

    const int N = c.num_instance, J = c.output_joints();
    auto to_host = [](const at::Tensor& t) {
      return t.detach().to(at::kCPU, at::kFloat).contiguous();
    };
    auto scores = to_host(out.logits.back().select(2, 1).sigmoid().view({N}));
    auto poses = to_host(s.net->to_mm(out.poses.back()).view({N, J, 3}));
    auto joint_scores = to_host(out.joint_logits.back().select(3, 1).sigmoid().view({N, J}));
    // Contiguous host tensors: query n's joints are J x 3 floats at n * J * 3.
    const float* sa = scores.data_ptr<float>();
    const float* pa = poses.data_ptr<float>();
    const float* ja = joint_scores.data_ptr<float>();
    for (int n = 0; n < N; ++n) {
      if (!(sa[n] > threshold)) continue;
      result.persons.add(n, sa[n], pa + std::size_t(n) * J * 3, ja + std::size_t(n) * J);
    }
    if (s.options.refine.enabled && !result.persons.empty()) {
      const auto maps = to_host(heatmaps);  // [V, J, h, w]
      const int h = static_cast<int>(maps.size(2)), w = static_cast<int>(maps.size(3));
      std::vector<const float*>& views = s.refine_maps;
      views.assign(frames.size(), nullptr);
      for (std::size_t v = 0; v < frames.size(); ++v)
        if (present[v]) views[v] = maps.data_ptr<float>() + v * std::size_t(J) * h * w;
      const double heat_per_input = static_cast<double>(w) / c.image_width;
      for (int p = 0; p < result.persons.size(); ++p)
        result.refined_joints +=
            refine_joints(result.persons.mutable_joints_mm(p), J, views, h, w, s.views,
                          heat_per_input, s.options.refine, s.refine_rays);
    }
    if (s.options.duplicates.enabled)
      result.suppressed = suppress_duplicates(result.persons, s.options.duplicates, s.kept);
    if (with_layers) {
      for (std::size_t l = 0; l < out.logits.size(); ++l) {
        auto logits = to_host(out.logits[l].select(2, 1).view({N}));
        auto lp = to_host(s.net->to_mm(out.poses[l]).view({N, J, 3}));
        auto la = logits.accessor<float, 1>();
        auto lpa = lp.accessor<float, 3>();
        LayerCandidates layer;
        for (int n = 0; n < N; ++n) {
          layer.logits.push_back(la[n]);
          std::vector<std::array<float, 3>> pose;
          for (int j = 0; j < J; ++j) pose.push_back({lpa[n][j][0], lpa[n][j][1], lpa[n][j][2]});
          layer.poses_mm.push_back(std::move(pose));
        }
        result.layers.push_back(std::move(layer));
      }
    }
    const auto t4 = Clock::now();
    result.timing.preprocess_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    result.timing.backbone_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
    result.timing.decoder_ms = std::chrono::duration<double, std::milli>(t3 - t2).count();
    result.timing.postprocess_ms = std::chrono::duration<double, std::milli>(t4 - t3).count();
    result.timing.total_ms = ms_since(t0);
  } catch (const std::exception& e) {
    // Out of memory (host or device) becomes kResourceExhausted here; the daemon decides by code.
    result.persons.clear(c.output_joints());
    result.layers.clear();
    return classify_torch_exception(e, "inference failed");
  }
  return {};
}

}  // namespace mvpd::inference
