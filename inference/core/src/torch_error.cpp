#include "mvpd/inference/core/torch_error.hpp"

#include <c10/util/Exception.h>
#include <torch/version.h>  // TORCH_VERSION_MAJOR/MINOR

#include <new>
#include <string>

namespace mvpd::inference {
namespace {

// LibTorch's CPU allocator (c10/core/impl/alloc_cpu.cpp) throws a plain c10::Error when
// posix_memalign fails, in 1.13 and in the 2.x releases we build against: "DefaultCPUAllocator:
// can't allocate memory: you tried to allocate N bytes" (and "not enough memory" on builds
// without posix_memalign). CUDA builds before c10::OutOfMemoryError said "CUDA out of memory",
// and a CUDA call outside the caching allocator fails with "CUDA error: out of memory".
// There is no type to catch, so this is the one place in mvpd that reads a dependency's text;
// it is kept here so that nothing downstream ever needs to.
bool is_allocator_failure(std::string_view text) {
  return text.find("DefaultCPUAllocator: can't allocate memory") != std::string_view::npos ||
         text.find("DefaultCPUAllocator: not enough memory") != std::string_view::npos ||
         text.find("CUDA out of memory") != std::string_view::npos ||
         text.find("CUDA error: out of memory") != std::string_view::npos;  // kernel launch
}

ErrorCode by_origin(TorchOrigin origin) {
  switch (origin) {
    case TorchOrigin::kInputData:
      return ErrorCode::kInvalidInput;
    case TorchOrigin::kFileIo:
      return ErrorCode::kIo;
    case TorchOrigin::kComputation:
      break;
  }
  return ErrorCode::kInternal;
}

}  // namespace

Error classify_torch_exception(const std::exception& e, std::string_view context,
                               TorchOrigin origin) {
  std::string text = e.what();
  const auto* c10e = dynamic_cast<const c10::Error*>(&e);
  if (c10e != nullptr) text = c10e->what_without_backtrace();
  const std::string message = std::string(context) + ": " + text;

  // c10::OutOfMemoryError exists in 1.13 and 2.x (CUDA caching allocator; in 2.x also MPS/XPU).
  const bool out_of_memory = dynamic_cast<const std::bad_alloc*>(&e) != nullptr ||
                             dynamic_cast<const c10::OutOfMemoryError*>(&e) != nullptr ||
                             (c10e != nullptr && is_allocator_failure(text));
  if (out_of_memory) return make_error(ErrorCode::kResourceExhausted, message);

  // Index/value/type errors and failed TORCH_CHECKs (shape mismatches) are the input's fault only
  // when the input came from outside; on our own validated tensors they are bugs.
  return make_error(by_origin(origin), message);
}

#if TORCH_VERSION_MAJOR < 1 || (TORCH_VERSION_MAJOR == 1 && TORCH_VERSION_MINOR < 13)
#error "mvpd needs LibTorch 1.13 or newer (c10::OutOfMemoryError)"
#endif

}  // namespace mvpd::inference
