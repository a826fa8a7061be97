// What mvpd-infer-check needs from CUDA beyond the device-generic ATen API: whether this build and
// this machine have CUDA, the GPU's name, stream synchronisation for stage timing, and CUDA graph
// capture. This is the only part of the project that includes CUDA headers; it is compiled with
// them only when the LibTorch found by CMake has CUDA (MVPD_WITH_CUDA), and otherwise reports
// CUDA as absent, so the same sources build against Debian's CPU-only LibTorch 1.13 and a CUDA
// LibTorch 2.x.
//
// Call from one thread (the tool is single-threaded). synchronize() blocks until the device is
// idle; capture_graph() blocks for its warm-up runs and the capture.
#pragma once

#include <ATen/core/Tensor.h>

#include <functional>
#include <memory>
#include <string>

#include "mvpd/base/result.hpp"

namespace mvpd::infer_check {

struct CudaInfo {
  bool built = false;      // this LibTorch was built with CUDA (and so was this tool)
  bool available = false;  // ... and a CUDA device is usable now
  int device_count = 0;
  std::string device_name;  // of device 0, when available
  std::string why_absent;   // one sentence when !available
};

CudaInfo cuda_info();

// Waits for the work queued on `device` (the current CUDA stream); nothing on CPU.
void synchronize(const at::Device& device);

// A captured CUDA graph: replay() launches the captured kernels on the current stream. The
// tensors the captured function wrote stay valid and are overwritten by every replay.
class CapturedGraph {
 public:
  virtual ~CapturedGraph() = default;
  virtual void replay() = 0;
};

// Runs `fn` `warmup` times on a side stream (cuDNN algorithm choice, allocator warm-up), then
// captures one more run into a CUDA graph. `fn` must read and write only tensors that outlive the
// graph (static buffers). Errors: kUnavailable without CUDA; kInternal with LibTorch's message
// when `fn` cannot be captured (a host synchronisation or a pageable copy inside it).
Result<std::unique_ptr<CapturedGraph>> capture_graph(const std::function<void()>& fn, int warmup);

}  // namespace mvpd::infer_check
