// mvpd-infer-check parity: the network on the official preprocessed inputs on every requested
// device and precision, every decoder layer's poses written to files, and the comparisons the
// GPU check needs: CPU fp32 against the fixture's expected outputs (the tolerances of
// tests/inference/parity_test.cpp), CPU fp32 against a reference computed elsewhere with the same
// weights (another machine / LibTorch version), CUDA fp32 against CPU fp32 (<= 0.05 mm on every
// layer, the same persons), and CUDA fp16 against CUDA fp32 (reported, no bound).
#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <cstdio>
#include <iostream>

#include "args.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "device.hpp"
#include "json.hpp"
#include "mvpd/base/exit_code.hpp"
#include "mvpd/inference/core/torch_error.hpp"
#include "mvpd/inference/model/model_text.hpp"

namespace mvpd::infer_check {
namespace {

constexpr double kPoseMmTolerance = 0.05;    // mm, every layer (fixture README)
constexpr double kPoseNormTolerance = 1e-5;  // normalised poses
constexpr double kLogitTolerance = 1e-4;
constexpr double kScoreTolerance = 1e-5;

double max_abs(const at::Tensor& a, const at::Tensor& b) {
  if (a.sizes() != b.sizes()) return 1e30;
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
}
double mean_abs(const at::Tensor& a, const at::Tensor& b) {
  if (a.sizes() != b.sizes()) return 1e30;
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().mean().item<double>();
}

// Indices of the queries above the threshold ("persons").
std::vector<int> persons(const at::Tensor& scores, double threshold) {
  std::vector<int> out;
  auto s = scores.to(at::kDouble).contiguous();
  for (int64_t n = 0; n < s.numel(); ++n)
    if (s[n].item<double>() > threshold) out.push_back(static_cast<int>(n));
  return out;
}

void persons_json(Json& j, const std::vector<int>& p) {
  j.begin_array();
  for (int n : p) j.value(n);
  j.end_array();
}

struct Checks {
  Json json;
  bool pass = true;
  int failed = 0;
  Checks() { json.begin_array(); }
  // A bounded comparison: recorded, printed, and counted against the exit status.
  void bound(const std::string& what, int layer, const std::string& quantity, double value,
             double tolerance) {
    const bool ok = value <= tolerance;
    json.begin_object()
        .field("check", what)
        .field("layer", layer)
        .field("quantity", quantity)
        .field("max_abs", value)
        .field("tolerance", tolerance)
        .field("pass", ok)
        .end_object();
    std::printf("%-4s %s layer %d %s max|diff| %.3g (tolerance %.3g)\n", ok ? "ok" : "FAIL",
                what.c_str(), layer, quantity.c_str(), value, tolerance);
    if (!ok) pass = false, ++failed;
  }
  void same(const std::string& what, const std::vector<int>& a, const std::vector<int>& b) {
    const bool ok = a == b;
    json.begin_object().field("check", what).field("quantity", "persons above threshold");
    json.key("a");
    persons_json(json, a);
    json.key("b");
    persons_json(json, b);
    json.field("pass", ok).end_object();
    std::printf("%-4s %s: %zu vs %zu persons%s\n", ok ? "ok" : "FAIL", what.c_str(), a.size(),
                b.size(), ok ? ", the same queries" : ", different queries");
    if (!ok) pass = false, ++failed;
  }
};

struct Run {
  std::string name, device, precision;
  LayerOutputs out;
};

// Distance of the closest score to the threshold: how far the "same persons" decision is from
// flipping (the fixture's is 0.0063).
double threshold_margin(const at::Tensor& scores, double threshold) {
  return (scores.to(at::kDouble) - threshold).abs().min().item<double>();
}

}  // namespace

int cmd_parity(const std::vector<std::string>& argv) {
  auto args = Args::parse(argv,
                          {"model", "weights", "inputs", "expected", "reference", "devices",
                           "threads", "poses-dir", "json", "write-reference"},
                          {});
  if (!args.ok()) return fail(args.error());
  auto model = args->require("model");
  auto weights_path = args->require("weights");
  auto inputs_path = args->require("inputs");
  auto threads = args->get_int("threads", 0);
  for (const auto* r : {&model, &weights_path, &inputs_path})
    if (!r->ok()) return fail(r->error());
  if (!threads.ok()) return fail(threads.error());
  if (threads.value() > 0) at::set_num_threads(threads.value());

  auto config = inference::load_model_text(model.value());
  if (!config.ok()) return fail(config.error());
  auto weights = inference::read_tensor_file(weights_path.value());
  if (!weights.ok()) return fail(weights.error());
  auto inputs = load_official_inputs(inputs_path.value());
  if (!inputs.ok()) return fail(inputs.error());
  const double thr = config->default_threshold();
  const int layers = config->num_decoder_layers;

  // fp32 means fp32: cuDNN would otherwise use TF32 tensor cores for convolutions on Ampere and
  // newer (PyTorch's default), whose 10-bit mantissa alone moves the poses by far more than 0.05
  // mm.
  at::globalContext().setAllowTF32CuDNN(false);
  at::globalContext().setAllowTF32CuBLAS(false);

  const CudaInfo cuda = cuda_info();
  std::vector<Run> runs;
  std::vector<std::string> skipped;
  for (const std::string& dev : args->get_list("devices", "cpu,cuda")) {
    if (dev != "cpu" && dev != "cuda")
      return fail(make_error(ErrorCode::kInvalidInput, "--devices takes cpu and cuda, not " + dev));
    if (dev == "cuda" && !cuda.available) {
      skipped.push_back("cuda: " + cuda.why_absent);
      std::printf("skip cuda: %s\n", cuda.why_absent.c_str());
      continue;
    }
    for (bool half : dev == "cuda" ? std::vector<bool>{false, true} : std::vector<bool>{false}) {
      Run r{dev + (half ? "-fp16" : "-fp32"), dev, half ? "fp16 backbone" : "fp32", {}};
      auto out = run_network(config.value(), weights.value(), weights_path.value(), inputs.value(),
                             at::Device(dev), half);
      if (!out.ok()) return fail(out.error().with_context(r.name + ": "));
      r.out = std::move(out).value();
      std::printf("ran  %s: %.1f ms (first forward pass, warm-up included)\n", r.name.c_str(),
                  r.out.forward_ms);
      runs.push_back(std::move(r));
    }
  }
  auto find = [&](const std::string& name) -> const Run* {
    for (const auto& r : runs)
      if (r.name == name) return &r;
    return nullptr;
  };
  const Run* cpu = find("cpu-fp32");
  const Run* gpu = find("cuda-fp32");
  const Run* gpu16 = find("cuda-fp16");

  if (const std::string dir = args->get("poses-dir"); !dir.empty()) {
    for (const auto& r : runs)
      if (auto s = write_layer_outputs(dir + "/poses-" + r.name + ".pt", r.out); !s.ok())
        return fail(s.error());
  }
  if (const std::string ref = args->get("write-reference"); !ref.empty()) {
    if (!cpu)
      return fail(make_error(ErrorCode::kInvalidInput, "--write-reference needs cpu in --devices"));
    if (auto s = write_layer_outputs(ref, cpu->out); !s.ok()) return fail(s.error());
  }

  Checks checks;
  auto guarded = inference::torch_guard("comparing outputs", [&]() -> Status {
    if (const std::string path = args->get("expected"); !path.empty()) {
      if (!cpu) return make_error(ErrorCode::kInvalidInput, "--expected needs cpu in --devices");
      MVPD_ASSIGN_OR_RETURN(inference::TensorDict exp, inference::read_tensor_file(path));
      auto get = [&](const std::string& key) -> Result<at::Tensor> {
        const at::Tensor* t = exp.find(key);
        if (!t)
          return make_error(ErrorCode::kInvalidInput, path + ": entry '" + key + "' is missing");
        return *t;
      };
      const std::string what = "cpu-fp32 vs expected";
      for (int l = 0; l < layers; ++l) {
        const std::string s = std::to_string(l);
        MVPD_ASSIGN_OR_RETURN(at::Tensor mm, get("pred_poses_mm_" + s));
        MVPD_ASSIGN_OR_RETURN(at::Tensor norm, get("pred_poses_" + s));
        MVPD_ASSIGN_OR_RETURN(at::Tensor logits, get("pred_logits_" + s));
        checks.bound(what, l, "poses_mm", max_abs(cpu->out.poses_mm[l], mm), kPoseMmTolerance);
        checks.bound(what, l, "poses", max_abs(cpu->out.poses[l], norm), kPoseNormTolerance);
        checks.bound(what, l, "logits", max_abs(cpu->out.logits[l], logits), kLogitTolerance);
      }
      MVPD_ASSIGN_OR_RETURN(at::Tensor scores, get("final_scores"));
      MVPD_ASSIGN_OR_RETURN(at::Tensor valid, get("final_valid"));
      checks.bound(what, layers - 1, "scores", max_abs(cpu->out.scores(), scores), kScoreTolerance);
      // final_valid is 0 for a person, -1 otherwise (validate_3d).
      checks.same(what + " (final_valid)", persons(cpu->out.scores(), thr),
                  persons(valid + 0.5, 0.0));
    }
    if (const std::string path = args->get("reference"); !path.empty()) {
      if (!cpu) return make_error(ErrorCode::kInvalidInput, "--reference needs cpu in --devices");
      MVPD_ASSIGN_OR_RETURN(LayerOutputs ref, read_layer_outputs(path, layers));
      const std::string what = "cpu-fp32 vs reference";
      for (int l = 0; l < layers; ++l)
        checks.bound(what, l, "poses_mm", max_abs(cpu->out.poses_mm[l], ref.poses_mm[l]),
                     kPoseMmTolerance);
      checks.same(what, persons(cpu->out.scores(), thr), persons(ref.scores(), thr));
    }
    if (cpu && gpu) {
      const std::string what = "cuda-fp32 vs cpu-fp32";
      for (int l = 0; l < layers; ++l) {
        checks.bound(what, l, "poses_mm", max_abs(gpu->out.poses_mm[l], cpu->out.poses_mm[l]),
                     kPoseMmTolerance);
        checks.bound(what, l, "logits", max_abs(gpu->out.logits[l], cpu->out.logits[l]),
                     kLogitTolerance);
      }
      checks.same(what, persons(gpu->out.scores(), thr), persons(cpu->out.scores(), thr));
    }
    return {};
  });
  if (!guarded.ok()) return fail(guarded.error());

  // fp16 backbone against fp32 on the same GPU: reported, not bounded (the accuracy cost of the
  // precision the daemon offers as `precision: fp16`).
  Json fp16;
  fp16.begin_array();
  if (gpu && gpu16) {
    for (int l = 0; l < layers; ++l) {
      const double mx = max_abs(gpu16->out.poses_mm[l], gpu->out.poses_mm[l]);
      const double mn = mean_abs(gpu16->out.poses_mm[l], gpu->out.poses_mm[l]);
      fp16.begin_object().field("layer", l).field("max_abs_mm", mx).field("mean_abs_mm", mn);
      fp16.field("max_abs_logit", max_abs(gpu16->out.logits[l], gpu->out.logits[l])).end_object();
      std::printf("info cuda-fp16 vs cuda-fp32 layer %d poses_mm max|diff| %.3g mean %.3g\n", l, mx,
                  mn);
    }
  }
  fp16.end_array();

  Json j;
  j.begin_object().field("tool", "mvpd-infer-check parity").field("torch_version", torch_version());
  j.field("threads", static_cast<int>(at::get_num_threads()));
  j.key("cuda").begin_object().field("built", cuda.built).field("available", cuda.available);
  j.field("device", cuda.device_name).field("why_absent", cuda.why_absent).end_object();
  j.field("model", model.value())
      .field("weights", weights_path.value())
      .field("inputs", inputs_path.value());
  j.field("threshold", thr);
  j.key("skipped").begin_array();
  for (const auto& s : skipped) j.value(s);
  j.end_array();
  j.key("runs").begin_array();
  for (const auto& r : runs) {
    j.begin_object()
        .field("name", r.name)
        .field("device", r.device)
        .field("precision", r.precision);
    j.field("first_forward_ms", r.out.forward_ms);
    j.field("threshold_margin", threshold_margin(r.out.scores(), thr));
    j.key("persons");
    persons_json(j, persons(r.out.scores(), thr));
    j.end_object();
  }
  j.end_array();
  j.key("checks").raw(checks.json.end_array().str());
  j.key("fp16_vs_fp32").raw(fp16.str());
  j.field("pass", checks.pass).end_object();
  if (const std::string path = args->get("json"); !path.empty())
    if (auto s = write_text(path, j.str() + "\n"); !s.ok()) return fail(s.error());
  std::printf("%s: %d checks failed\n", checks.pass ? "PASS" : "FAIL", checks.failed);
  return checks.pass ? kExitOk : kExitFailure;
}

}  // namespace mvpd::infer_check
