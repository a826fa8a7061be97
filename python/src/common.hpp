// What both extension modules of the Python package share: turning an mvpd::Error into the
// Python exception of its code (mvpd/_errors.py), and waiting on a condition variable with the
// GIL released while staying interruptible by Ctrl-C.
#pragma once

#include <pybind11/pybind11.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>

#include "mvpd/base/result.hpp"

namespace mvpd::python {

namespace py = pybind11;

// Raises the mvpd._errors class of `error.code` with `error.message` as its text. The GIL must
// be held. Always throws (py::error_already_set, which pybind11 hands to Python).
[[noreturn]] inline void raise_error(const Error& error) {
  py::object classes = py::module_::import("mvpd._errors").attr("BY_CODE");
  py::object cls = classes[py::int_(static_cast<int>(error.code))];
  PyErr_SetObject(cls.ptr(), py::str(error.message).ptr());
  throw py::error_already_set();
}

template <typename T>
T value_or_raise(Result<T> result) {
  if (!result.ok()) raise_error(result.error());
  return std::move(result).value();
}

inline void ok_or_raise(const Status& status) {
  if (!status.ok()) raise_error(status.error());
}

// A timeout argument in seconds: None = wait forever. Negative or NaN is a bad value.
inline std::optional<std::chrono::steady_clock::time_point> deadline_of(
    std::optional<double> timeout_s) {
  if (!timeout_s) return std::nullopt;
  if (!(*timeout_s >= 0)) {
    raise_error(make_error(
        ErrorCode::kInvalidInput,
        "timeout_s must be a number of seconds >= 0 or None, not " + std::to_string(*timeout_s)));
  }
  const double capped = std::min(*timeout_s, 1e9);  // ~30 years: "forever" without overflow
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(
             std::chrono::duration<double>(capped));
}

// How long one wait with the GIL released lasts at most: the bound on how late Ctrl-C
// (PyErr_CheckSignals, main thread only) is noticed.
inline constexpr std::chrono::milliseconds kSignalCheckInterval{50};

// Waits until `ready()` (called with `lock` held) is true or `deadline` passes, with the GIL
// released, in slices of kSignalCheckInterval; between slices it checks for signals with the
// GIL held and raises their exception (KeyboardInterrupt). Returns ready()'s last value. The GIL
// is released and re-taken by hand rather than with py::gil_scoped_release: a daemon thread that
// re-takes the GIL while the interpreter finalizes is ended by CPython with a forced unwind, and
// that must not pass through a destructor (noexcept: std::terminate).
template <typename Ready>
bool wait_interruptibly(std::mutex& mutex, std::condition_variable& cv, Ready ready,
                        std::optional<std::chrono::steady_clock::time_point> deadline) {
  while (true) {
    bool done = false;
    bool expired = false;
    PyThreadState* state = PyEval_SaveThread();
    try {
      std::unique_lock<std::mutex> lock(mutex);
      auto slice_end = std::chrono::steady_clock::now() + kSignalCheckInterval;
      if (deadline && *deadline < slice_end) slice_end = *deadline;
      done = cv.wait_until(lock, slice_end, [&] { return ready(); });
      expired = !done && deadline && std::chrono::steady_clock::now() >= *deadline;
    } catch (...) {
      PyEval_RestoreThread(state);
      throw;
    }
    PyEval_RestoreThread(state);
    if (done || expired) return done;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  }
}

}  // namespace mvpd::python
