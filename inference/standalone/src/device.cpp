#include "device.hpp"

#include <ATen/Context.h>

#include "mvpd/inference/core/torch_error.hpp"

#ifdef MVPD_WITH_CUDA
#include <ATen/cuda/CUDAContext.h>
#include <ATen/cuda/CUDAGraph.h>
#include <c10/cuda/CUDAFunctions.h>
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>
#endif

namespace mvpd::infer_check {

CudaInfo cuda_info() {
  CudaInfo info;
#ifdef MVPD_WITH_CUDA
  info.built = true;
  try {
    info.available = at::hasCUDA();
    if (info.available) {
      info.device_count = static_cast<int>(c10::cuda::device_count());
      info.device_name = at::cuda::getDeviceProperties(0)->name;
    } else {
      info.why_absent =
          "this LibTorch has CUDA but no CUDA device is usable (driver or GPU absent)";
    }
  } catch (const std::exception& e) {
    info.available = false;
    info.why_absent = std::string("CUDA initialisation failed: ") + e.what();
  }
#else
  info.why_absent = at::hasCUDA() ? "this tool was built without CUDA headers"
                                  : "this LibTorch build has no CUDA support";
#endif
  return info;
}

void synchronize(const at::Device& device) {
#ifdef MVPD_WITH_CUDA
  if (device.is_cuda()) c10::cuda::getCurrentCUDAStream(device.index()).synchronize();
#else
  (void)device;
#endif
}

#ifdef MVPD_WITH_CUDA
namespace {
class CudaGraph final : public CapturedGraph {
 public:
  void replay() override { graph.replay(); }
  at::cuda::CUDAGraph graph;
};
}  // namespace
#endif

Result<std::unique_ptr<CapturedGraph>> capture_graph(const std::function<void()>& fn, int warmup) {
#ifdef MVPD_WITH_CUDA
  return inference::torch_guard("capturing a CUDA graph",
                                [&]() -> Result<std::unique_ptr<CapturedGraph>> {
                                  auto g = std::make_unique<CudaGraph>();
                                  // Capture needs a stream other than the legacy default one;
                                  // replay() later runs on whatever stream is current, so the
                                  // caller's stream order is kept.
                                  c10::cuda::CUDAStream side = c10::cuda::getStreamFromPool();
                                  c10::cuda::getCurrentCUDAStream().synchronize();
                                  {
                                    c10::cuda::CUDAStreamGuard guard(side);
                                    for (int i = 0; i < warmup; ++i) fn();
                                    side.synchronize();
                                    g->graph.capture_begin();
                                    try {
                                      fn();
                                    } catch (...) {
                                      // End the (now invalid) capture so the stream is usable
                                      // again; its own error is secondary to the one fn threw.
                                      try {
                                        g->graph.capture_end();
                                      } catch (...) {
                                      }
                                      throw;
                                    }
                                    g->graph.capture_end();
                                    side.synchronize();
                                  }
                                  return std::unique_ptr<CapturedGraph>(std::move(g));
                                });
#else
  (void)fn;
  (void)warmup;
  return make_error(ErrorCode::kUnavailable, "CUDA graphs need a CUDA build of LibTorch");
#endif
}

}  // namespace mvpd::infer_check
