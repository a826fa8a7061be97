// The one error model of every mvpd library: functions that can fail return Result<T>, a value
// or an Error carrying one clear sentence for the user (file and place included where there is
// one). Libraries never call exit() and never let an exception cross their public API; the
// binaries in service/ turn an Error into a message and an exit code.
//
// Header-only and dependency-free on purpose: inference/'s core must build on a machine that has
// nothing but a compiler and a LibTorch. What an ErrorCode means for a process's exit status is
// decided in one place, mvpd/base/exit_code.hpp.
#pragma once

#include <cassert>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace mvpd {

// Coarse classes let callers pick an exit code or a retry policy without parsing messages.
enum class ErrorCode {
  kInvalidInput,       // malformed file, bad value, wrong shape: the user must fix something
  kNotFound,           // a file, device or key that does not exist
  kIo,                 // read/write/system-call failure
  kUnavailable,        // a device or peer that is gone or busy; retrying may help
  kTimeout,            // a bounded wait ran out
  kResourceExhausted,  // out of memory (host or device) or another finite resource
  kCancelled,          // the caller asked the operation to stop (shutdown)
  kInternal,           // a bug or an exception from a dependency converted at a module boundary
};

struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;

  // Prefixes context ("while loading rig.yaml: ") keeping the code.
  Error with_context(const std::string& context) const& { return {code, context + message}; }
};

inline Error make_error(ErrorCode code, std::string message) {
  return Error{code, std::move(message)};
}

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value)
      : storage_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Result(Error error) : storage_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

  bool ok() const noexcept { return storage_.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<0>(storage_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(storage_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(storage_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const& {
    assert(!ok());
    return std::get<1>(storage_);
  }
  Error&& error() && {
    assert(!ok());
    return std::get<1>(std::move(storage_));
  }

 private:
  std::variant<T, Error> storage_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT: implicit by design

  bool ok() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  const Error& error() const& {
    assert(!ok_);
    return error_;
  }
  Error&& error() && {
    assert(!ok_);
    return std::move(error_);
  }

 private:
  Error error_;
  bool ok_ = true;
};

using Status = Result<void>;

}  // namespace mvpd

// Propagates an error from an expression returning Result<...>/Status.
#define MVPD_TRY(expr)                                                      \
  do {                                                                      \
    auto mvpd_try_result_ = (expr);                                         \
    if (!mvpd_try_result_.ok()) return std::move(mvpd_try_result_).error(); \
  } while (0)

#define MVPD_CONCAT_INNER_(a, b) a##b
#define MVPD_CONCAT_(a, b) MVPD_CONCAT_INNER_(a, b)
// Binds the value of a Result<T> expression to `lhs` or returns its error.
#define MVPD_ASSIGN_OR_RETURN(lhs, expr) \
  MVPD_ASSIGN_OR_RETURN_IMPL_(MVPD_CONCAT_(mvpd_result_, __LINE__), lhs, expr)
#define MVPD_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                                \
  if (!tmp.ok()) return std::move(tmp).error();     \
  lhs = std::move(tmp).value()
