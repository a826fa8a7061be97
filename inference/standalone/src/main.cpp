// mvpd-infer-check: the MvP network without the daemon, for GPU machines that carry nothing but a
// (CUDA) LibTorch and a compiler. Built by the inference-only configuration
// (cmake -DMVPD_INFERENCE_ONLY=ON) and by the full build; scripts/device-check.sh drives it.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "device.hpp"
#include "mvpd/base/exit_code.hpp"
#include "mvpd/inference/core/torch_error.hpp"

namespace mvpd::infer_check {

int fail(const Error& error) {
  std::fprintf(stderr, "mvpd-infer-check: %s\n", error.message.c_str());
  return exit_status(error);
}

int cmd_info(const std::vector<std::string>& args) {
  if (!args.empty()) return fail(make_error(ErrorCode::kInvalidInput, "info takes no arguments"));
  const CudaInfo cuda = cuda_info();
  std::printf("torch %s\ncuda_built %d\ncuda_available %d\ncuda_devices %d\n",
              torch_version().c_str(), cuda.built, cuda.available, cuda.device_count);
  if (cuda.available)
    std::printf("cuda_device %s\n", cuda.device_name.c_str());
  else
    std::printf("cuda_absent %s\n", cuda.why_absent.c_str());
#ifdef MVPD_INFER_CHECK_HAS_PREPARE
  std::printf("prepare 1\n");
#else
  std::printf("prepare 0\n");
#endif
  return kExitOk;
}

#ifndef MVPD_INFER_CHECK_HAS_PREPARE
int cmd_prepare(const std::vector<std::string>&) {
  return fail(make_error(ErrorCode::kInvalidInput,
                         "prepare reads the authors' YAML and exists only in the full build "
                         "(build/inference/standalone/mvpd-infer-check), not in the "
                         "inference-only one"));
}
#endif

}  // namespace mvpd::infer_check

namespace {
const char* kUsage =
    "usage: mvpd-infer-check COMMAND [options]\n"
    "  info                     torch version, CUDA built/available, GPU name\n"
    "  parity --model M.model --weights W.pth --inputs inputs.pt [--expected expected.pt]\n"
    "         [--reference ref.pt] [--devices cpu,cuda] [--threads N] [--poses-dir DIR]\n"
    "         [--write-reference ref.pt] [--json OUT]\n"
    "      runs the network on cpu fp32, cuda fp32 and cuda fp16 (backbone), writes every\n"
    "      layer's poses, checks cpu vs expected/reference and cuda fp32 vs cpu fp32\n"
    "      (<= 0.05 mm every layer, same persons), reports cuda fp16 vs fp32; exit 1 on a failed "
    "check\n"
    "  bench --model M.model [--weights W.pth] [--views 5] [--instances N] [--device cuda|cpu]\n"
    "         [--precision fp32|tf32|fp16] [--graphs] [--iterations 20] [--warmup 3]\n"
    "         [--raw-width 1920] [--raw-height 1080] [--threads N] [--json OUT]\n"
    "      per-stage ms and sets/s on a synthetic rig with random frames\n"
    "  prepare --fixture DIR --released-config YAML --out DIR   (full build only)\n"
    "      writes the inputs scripts/device-check.sh carries to a GPU machine\n";
}

int main(int argc, char** argv) {
  using namespace mvpd::infer_check;
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? mvpd::kExitBadInput : mvpd::kExitOk;
  }
  const std::string cmd = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  // The commands guard their LibTorch work; this catches what escapes between the guards (a
  // comparison on the host, a tensor file of unexpected dtype) through the same classifier.
  try {
    if (cmd == "info") return cmd_info(args);
    if (cmd == "parity") return cmd_parity(args);
    if (cmd == "bench") return cmd_bench(args);
    if (cmd == "prepare") return cmd_prepare(args);
  } catch (const std::exception& e) {
    return fail(mvpd::inference::classify_torch_exception(e, cmd));
  }
  std::fprintf(stderr, "mvpd-infer-check: unknown command '%s'\n%s", cmd.c_str(), kUsage);
  return mvpd::kExitBadInput;
}
