// The one place where an exception thrown by LibTorch (or by the standard library inside a
// LibTorch call) becomes an mvpd::Error. Every catch in inference/ and training/ that guards
// LibTorch work goes through classify_torch_exception() (usually via torch_guard()), so callers
// (the daemon, mvpctl) decide by ErrorCode and never by message text.
//
// Classification, in order:
//   - out of memory, host or device -> kResourceExhausted: std::bad_alloc, c10::OutOfMemoryError
//     (CUDA caching allocator), and the CPU allocator's failure, which LibTorch reports as a plain
//     c10::Error (see torch_error.cpp: the only code in mvpd that reads a dependency's text);
//   - otherwise by where the failing values came from (TorchOrigin): a checkpoint, a frame or a
//     user flag -> kInvalidInput; a file LibTorch reads or writes itself -> kIo; our own
//     computation on validated input -> kInternal (a bug or an unclassified dependency failure).
//
// Torch-free header (the classifier takes std::exception); thread-safe, never throws or blocks.
#pragma once

#include <exception>
#include <string_view>
#include <type_traits>
#include <utility>

#include "mvpd/base/result.hpp"

namespace mvpd::inference {

// Where the inputs of the guarded LibTorch work came from.
enum class TorchOrigin {
  kComputation,  // our tensors on validated input: failures are kInternal
  kInputData,    // values or shapes from a checkpoint, an image or a flag: kInvalidInput
  kFileIo,       // LibTorch reading or writing a file itself (stream writer): kIo
};

// "context: what LibTorch said" (without the C++ backtrace) with the code described above.
Error classify_torch_exception(const std::exception& e, std::string_view context,
                               TorchOrigin origin = TorchOrigin::kComputation);

// Runs `fn` (returning Result<T> or Status) and converts any exception it throws. Blocks as
// long as `fn` does.
template <typename F>
auto torch_guard(std::string_view context, TorchOrigin origin, F&& fn) -> decltype(fn()) {
  static_assert(std::is_constructible_v<decltype(fn()), Error>,
                "torch_guard: fn must return mvpd::Result<T> or mvpd::Status");
  try {
    return std::forward<F>(fn)();
  } catch (const std::exception& e) {
    return classify_torch_exception(e, context, origin);
  }
}

template <typename F>
auto torch_guard(std::string_view context, F&& fn) -> decltype(fn()) {
  return torch_guard(context, TorchOrigin::kComputation, std::forward<F>(fn));
}

}  // namespace mvpd::inference
