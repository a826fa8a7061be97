// mvpd-infer-check prepare (full build only: it reads the authors' YAML with the project's
// reader): everything a GPU machine needs for `scripts/device-check.sh`, in one folder small
// enough for the device tool to carry (< 64 MiB):
//   r18-3view.model       the fixture's model description (inference/model/model_text.hpp)
//   r18-3view-fp16.pth    the fixture's weights stored as float16 (79 MiB -> ~40 MiB); the
//                         network still runs them in fp32, so CPU and CUDA see identical weights
//   inputs.pt             the fixture's official preprocessed inputs (copied)
//   reference-cpu.pt      every decoder layer's poses and logits from those fp16-stored weights,
//                         computed here on the CPU in fp32 (LibTorch of this machine)
//   released.model        the released 5-view ResNet-50 architecture (for the benchmark)
//   MANIFEST              where each file came from
#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <cstdio>
#include <filesystem>

#include "args.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "mvpd/base/exit_code.hpp"
#include "mvpd/inference/core/checkpoint_writer.hpp"
#include "mvpd/inference/model/model_text.hpp"
#include "mvpd/inference/model/official_config.hpp"

namespace mvpd::infer_check {

int cmd_prepare(const std::vector<std::string>& argv) {
  auto args = Args::parse(argv, {"fixture", "released-config", "out", "threads"}, {});
  if (!args.ok()) return fail(args.error());
  auto fixture = args->require("fixture");
  auto released = args->require("released-config");
  auto out = args->require("out");
  auto threads = args->get_int("threads", 0);
  for (const auto* r : {&fixture, &released, &out})
    if (!r->ok()) return fail(r->error());
  if (!threads.ok()) return fail(threads.error());
  if (threads.value() > 0) at::set_num_threads(threads.value());
  const std::string fx = fixture.value(), dir = out.value();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return fail(make_error(ErrorCode::kIo, "cannot create " + dir + ": " + ec.message()));

  auto fixture_config = inference::load_official_config(fx + "/model_config.yaml");
  if (!fixture_config.ok()) return fail(fixture_config.error());
  auto released_config = inference::load_official_config(released.value());
  if (!released_config.ok()) return fail(released_config.error());
  for (auto [name, cfg, src] :
       {std::tuple{"r18-3view.model", &fixture_config.value(), fx + "/model_config.yaml"},
        std::tuple{"released.model", &released_config.value(), released.value()}})
    if (auto s = write_text(dir + "/" + name, inference::format_model_text(*cfg, src)); !s.ok())
      return fail(s.error());

  // Half-precision storage: every floating tensor rounded to fp16 (aliases become copies).
  auto weights = inference::read_tensor_file(fx + "/model.pth.tar");
  if (!weights.ok()) return fail(weights.error());
  inference::TensorDict half;
  for (const auto& [name, t] : weights->entries)
    half.entries.emplace_back(name, t.is_floating_point() ? t.to(at::kHalf).contiguous() : t);
  const std::string half_path = dir + "/r18-3view-fp16.pth";
  if (auto s = inference::write_tensor_file(half_path, half); !s.ok()) return fail(s.error());
  // The fixture's files are read-only: remove an earlier copy instead of overwriting it.
  std::filesystem::remove(dir + "/inputs.pt", ec);
  std::filesystem::copy_file(fx + "/inputs.pt", dir + "/inputs.pt", ec);
  if (!ec)
    std::filesystem::permissions(dir + "/inputs.pt", std::filesystem::perms::owner_write,
                                 std::filesystem::perm_options::add, ec);
  if (ec)
    return fail(make_error(ErrorCode::kIo, "cannot copy " + fx + "/inputs.pt: " + ec.message()));

  // The reference: read back what was written, so it is exactly what the GPU machine will load.
  auto reread = inference::read_tensor_file(half_path);
  if (!reread.ok()) return fail(reread.error());
  auto inputs = load_official_inputs(dir + "/inputs.pt");
  if (!inputs.ok()) return fail(inputs.error());
  auto ref = run_network(fixture_config.value(), reread.value(), half_path, inputs.value(),
                         at::kCPU, false);
  if (!ref.ok()) return fail(ref.error());
  if (auto s = write_layer_outputs(dir + "/reference-cpu.pt", ref.value()); !s.ok())
    return fail(s.error());

  std::string manifest =
      "# inputs for scripts/device-check.sh, written by mvpd-infer-check prepare\n";
  manifest += "fixture " + fx + "\nreleased_config " + released.value() + "\n";
  manifest += "reference_torch_version " + torch_version() + "\n";
  manifest += "reference_threads " + std::to_string(at::get_num_threads()) + "\n";
  if (auto s = write_text(dir + "/MANIFEST", manifest); !s.ok()) return fail(s.error());
  std::uintmax_t total = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file()) total += e.file_size();
  std::printf("prepared %s: %.1f MiB\n", dir.c_str(), total / (1024.0 * 1024.0));
  if (total >= 64ull * 1024 * 1024)
    return fail(make_error(ErrorCode::kResourceExhausted,
                           dir + " is larger than the 64 MiB a device run can carry"));
  return kExitOk;
}

}  // namespace mvpd::infer_check
