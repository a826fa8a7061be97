// mvpd-infer-check bench: per-stage time of one frame set through the network on a synthetic
// ring rig with random frames and (unless --weights is given) seeded random weights in the
// official layout, the way the daemon runs it on a GPU: raw uint8 frames in pinned host memory,
// one asynchronous upload, preprocessing (the exact warpAffine crop and normalisation) on the
// device, backbone, decoder with rays cached for the fixed rig, scores and poses back to pinned
// host memory. With --graphs the backbone and the decoder are each replayed from a CUDA graph
// when they can be captured (the JSON says why not otherwise). Stages are separated by a
// device synchronisation so each is timed alone; sets/s is 1000 / median total.
#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "args.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "device.hpp"
#include "json.hpp"
#include "mvpd/base/exit_code.hpp"
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd/inference/core/network.hpp"
#include "mvpd/inference/core/preprocess.hpp"
#include "mvpd/inference/core/torch_error.hpp"
#include "mvpd/inference/model/model_text.hpp"

namespace mvpd::infer_check {
namespace {

using Clock = std::chrono::steady_clock;
using inference::ViewCamera;

// Cameras on a 3.5 m ring around the capture volume's centre at 1.5 m height, looking at its
// centre at 0.9 m (a Panoptic-like HD rig; the same geometry as `mvpctl bench`).
std::vector<ViewCamera> ring_rig(const inference::ModelConfig& c, int views, int width,
                                 int height) {
  std::vector<ViewCamera> cams;
  for (int v = 0; v < views; ++v) {
    const double a = 2 * M_PI * v / views;
    const double eye[3] = {c.space_center[0] + 3500 * std::cos(a),
                           c.space_center[1] + 3500 * std::sin(a), 1500};
    const double target[3] = {c.space_center[0], c.space_center[1], 900};
    double z[3], x[3], y[3], n = 0;
    for (int k = 0; k < 3; ++k) z[k] = target[k] - eye[k], n += z[k] * z[k];
    for (double& e : z) e /= std::sqrt(n);
    // x = z cross up (up = +z world), y = z cross x (image y points down).
    x[0] = z[1], x[1] = -z[0], x[2] = 0;
    n = std::sqrt(x[0] * x[0] + x[1] * x[1]);
    for (double& e : x) e /= n;
    y[0] = z[1] * x[2] - z[2] * x[1];
    y[1] = z[2] * x[0] - z[0] * x[2];
    y[2] = z[0] * x[1] - z[1] * x[0];
    ViewCamera cam;
    for (int k = 0; k < 3; ++k) cam.R[0][k] = x[k], cam.R[1][k] = y[k], cam.R[2][k] = z[k];
    cam.T = {eye[0], eye[1], eye[2]};
    cam.fx = cam.fy = 1500.0 * width / 1920.0;
    cam.cx = width / 2.0;
    cam.cy = height / 2.0;
    cam.width = width;
    cam.height = height;
    cams.push_back(cam);
  }
  return cams;
}

struct Stages {
  double upload = 0, preprocess = 0, backbone = 0, decoder = 0, postprocess = 0, total = 0;
};

Stages pick(std::vector<Stages> runs, bool median) {
  Stages out;
  for (double Stages::*f : {&Stages::upload, &Stages::preprocess, &Stages::backbone,
                            &Stages::decoder, &Stages::postprocess, &Stages::total}) {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r.*f);
    std::sort(v.begin(), v.end());
    out.*f = v.empty() ? 0 : (median ? v[v.size() / 2] : v.front());
  }
  return out;
}

void stages_json(Json& j, const Stages& s) {
  j.begin_object()
      .field("upload", s.upload)
      .field("preprocess", s.preprocess)
      .field("backbone", s.backbone)
      .field("decoder", s.decoder)
      .field("postprocess", s.postprocess)
      .field("total", s.total)
      .end_object();
}

double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

int cmd_bench(const std::vector<std::string>& argv) {
  auto args = Args::parse(argv,
                          {"model", "weights", "views", "instances", "device", "precision",
                           "iterations", "warmup", "raw-width", "raw-height", "threads", "json"},
                          {"graphs"});
  if (!args.ok()) return fail(args.error());
  auto model = args->require("model");
  if (!model.ok()) return fail(model.error());
  auto config = inference::load_model_text(model.value());
  if (!config.ok()) return fail(config.error());
  int views = 0, instances = 0, iterations = 0, warmup = 0, raw_w = 0, raw_h = 0, threads = 0;
  for (auto [name, dst, def] :
       {std::tuple{"views", &views, config->num_views},
        std::tuple{"instances", &instances, config->num_instance},
        std::tuple{"iterations", &iterations, 20}, std::tuple{"warmup", &warmup, 3},
        std::tuple{"raw-width", &raw_w, 1920}, std::tuple{"raw-height", &raw_h, 1080},
        std::tuple{"threads", &threads, 0}}) {
    auto v = args->get_int(name, def);
    if (!v.ok()) return fail(v.error());
    *dst = v.value();
  }
  if (views < 1 || iterations < 1 || raw_w < 16 || raw_h < 16)
    return fail(make_error(ErrorCode::kInvalidInput,
                           "--views and --iterations must be at least 1, the raw size 16x16"));
  if (threads > 0) at::set_num_threads(threads);
  const std::string dev = args->get("device", "cuda");
  const std::string precision = args->get("precision", "fp32");
  const bool want_graphs = args->has("graphs");
  if (dev != "cpu" && dev != "cuda")
    return fail(make_error(ErrorCode::kInvalidInput, "--device must be cpu or cuda, not " + dev));
  if (precision != "fp32" && precision != "tf32" && precision != "fp16")
    return fail(make_error(ErrorCode::kInvalidInput,
                           "--precision must be fp32, tf32 or fp16, not " + precision));
  const CudaInfo cuda = cuda_info();
  if (dev == "cuda" && !cuda.available)
    return fail(make_error(ErrorCode::kUnavailable, "--device cuda: " + cuda.why_absent));
  if (dev == "cpu" && precision != "fp32")
    return fail(
        make_error(ErrorCode::kInvalidInput, "--precision " + precision + " needs --device cuda"));
  config->num_views = views;
  config->num_instance = instances;
  if (auto s = config->validate(); !s.ok()) return fail(s.error());
  const bool half = precision == "fp16";
  // tf32: tensor cores for fp32 convolutions and matrix products (10-bit mantissa); fp32: off.
  at::globalContext().setAllowTF32CuDNN(precision == "tf32");
  at::globalContext().setAllowTF32CuBLAS(precision == "tf32");
  at::globalContext().setBenchmarkCuDNN(true);  // fixed shapes: let cuDNN time its algorithms

  const at::Device device(dev);
  const auto& c = config.value();
  std::string weights_path = args->get("weights");
  auto weights = weights_path.empty()
                     ? inference::initialized_state_dict(c, /*seed=*/1, /*half=*/false)
                     : inference::read_tensor_file(weights_path);
  if (!weights.ok()) return fail(weights.error());
  if (weights_path.empty()) weights_path = "(seeded random weights)";
  auto net = inference::torch_guard("loading the weights", inference::TorchOrigin::kInputData, [&] {
    return inference::MvPNetwork::create(
        c, weights.value(), weights_path, device,
        half ? inference::BackbonePrecision::kFloat16 : inference::BackbonePrecision::kFloat32);
  });
  if (!net.ok()) return fail(net.error());

  std::vector<inference::ViewInput> rig;
  for (const auto& cam : ring_rig(c, views, raw_w, raw_h)) {
    inference::ViewInput v;
    v.camera = cam;
    v.affine = inference::official_affine(raw_w, raw_h, c.image_width, c.image_height);
    rig.push_back(v);
  }

  Json graphs;
  std::vector<Stages> runs;
  int persons = 0;
  auto run = inference::torch_guard("benchmark on " + dev, [&]() -> Status {
    at::NoGradGuard no_grad;
    at::manual_seed(7);
    // Raw BGR frames as a camera delivers them; pinned so the upload is one asynchronous DMA.
    at::Tensor host_frames = at::randint(0, 256, {views, raw_h, raw_w, 3}, at::kByte);
    if (device.is_cuda()) host_frames = host_frames.pin_memory();
    at::Tensor frames =
        at::empty({views, raw_h, raw_w, 3}, at::TensorOptions(at::kByte).device(device));
    at::Tensor input = at::empty({views, 3, c.image_height, c.image_width},
                                 at::TensorOptions(at::kFloat).device(device));
    const int N = c.num_instance, J = c.output_joints();
    at::Tensor host_out = at::empty({N * J * 3 + N}, at::kFloat);
    if (device.is_cuda()) host_out = host_out.pin_memory();

    auto preprocess = [&] {
      for (int v = 0; v < views; ++v) {
        auto crop = inference::warp_affine_linear_u8(frames[v], rig[v].affine, c.image_width,
                                                     c.image_height);
        input[v].copy_(inference::normalize_image(crop, c.color_rgb));
      }
    };
    // Static buffers for graph replay: the backbone reads `input` and writes `features`; the
    // decoder reads `features` and writes `result` (last layer's scores and poses in mm).
    std::vector<at::Tensor> features, rays;
    at::Tensor result;
    auto backbone = [&] { features = net->backbone(input); };
    auto decoder = [&] {
      auto out = net->decode(features, rig, rays, false);
      result = at::cat({net->to_mm(out.poses.back()).flatten(),
                        out.logits.back().select(2, 1).sigmoid().flatten()});
    };
    // First pass (also fills the rays for the fixed rig).
    frames.copy_(host_frames, /*non_blocking=*/true);
    preprocess();
    backbone();
    rays = net->camera_embeddings(features, rig);
    decoder();
    synchronize(device);

    std::unique_ptr<CapturedGraph> backbone_graph, decoder_graph;
    graphs.begin_object().field("requested", want_graphs);
    if (want_graphs) {
      auto bg = capture_graph(backbone, warmup);
      graphs.field("backbone", bg.ok() ? std::string("captured") : bg.error().message);
      if (bg.ok()) backbone_graph = std::move(bg).value();
      // The captured backbone has not run yet: replay it so the decoder's warm-up reads real
      // features.
      if (backbone_graph) backbone_graph->replay();
      auto dg = capture_graph(decoder, warmup);
      graphs.field("decoder", dg.ok() ? std::string("captured") : dg.error().message);
      if (dg.ok()) decoder_graph = std::move(dg).value();
      std::printf("graphs: backbone %s; decoder %s\n",
                  backbone_graph ? "captured" : bg.error().message.c_str(),
                  decoder_graph ? "captured" : dg.error().message.c_str());
    }
    graphs.end_object();

    for (int i = 0; i < warmup + iterations; ++i) {
      Stages s;
      const auto t0 = Clock::now();
      frames.copy_(host_frames, /*non_blocking=*/true);
      synchronize(device);
      const auto t1 = Clock::now();
      preprocess();
      synchronize(device);
      const auto t2 = Clock::now();
      backbone_graph ? backbone_graph->replay() : backbone();
      synchronize(device);
      const auto t3 = Clock::now();
      decoder_graph ? decoder_graph->replay() : decoder();
      synchronize(device);
      const auto t4 = Clock::now();
      host_out.copy_(result, /*non_blocking=*/true);
      synchronize(device);
      const float* scores = host_out.data_ptr<float>() + N * J * 3;
      persons = 0;
      for (int n = 0; n < N; ++n) persons += scores[n] > c.default_threshold();
      const auto t5 = Clock::now();
      s.upload = ms(t0, t1);
      s.preprocess = ms(t1, t2);
      s.backbone = ms(t2, t3);
      s.decoder = ms(t3, t4);
      s.postprocess = ms(t4, t5);
      s.total = ms(t0, t5);
      if (i >= warmup) runs.push_back(s);
    }
    return {};
  });
  if (!run.ok()) return fail(run.error());

  const Stages med = pick(runs, true), mn = pick(runs, false);
  std::printf(
      "bench %s %s%s: %d views, %dx%d -> %dx%d, %d iterations: median total %.2f ms "
      "(upload %.2f, preprocess %.2f, backbone %.2f, decoder %.2f, post %.2f), %.1f sets/s\n",
      dev.c_str(), precision.c_str(), want_graphs ? " graphs" : "", views, raw_w, raw_h,
      c.image_width, c.image_height, iterations, med.total, med.upload, med.preprocess,
      med.backbone, med.decoder, med.postprocess, 1000.0 / med.total);
  Json j;
  j.begin_object().field("tool", "mvpd-infer-check bench").field("torch_version", torch_version());
  j.field("device", dev)
      .field("device_name", dev == "cuda" ? cuda.device_name : std::string("cpu"));
  j.field("precision", precision).field("threads", static_cast<int>(at::get_num_threads()));
  j.field("model", model.value()).field("weights", weights_path);
  j.field("views", views).field("instances", instances);
  j.key("raw_size").begin_array().value(raw_w).value(raw_h).end_array();
  j.key("net_size").begin_array().value(c.image_width).value(c.image_height).end_array();
  j.field("resnet_layers", c.resnet_layers).field("decoder_layers", c.num_decoder_layers);
  j.field("iterations", iterations).field("warmup", warmup);
  j.key("graphs").raw(graphs.str());
  j.key("median_ms");
  stages_json(j, med);
  j.key("min_ms");
  stages_json(j, mn);
  j.field("sets_per_s", 1000.0 / med.total).field("persons_last_run", persons).end_object();
  if (const std::string path = args->get("json"); !path.empty())
    if (auto s = write_text(path, j.str() + "\n"); !s.ok()) return fail(s.error());
  return kExitOk;
}

}  // namespace mvpd::infer_check
