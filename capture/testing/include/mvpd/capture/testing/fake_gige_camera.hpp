// Test doubles for GigE Vision (target mvpd::capture_testing, never part of mvpd::capture).
#pragma once

#include <string>

#include "mvpd/base/result.hpp"

namespace mvpd::capture::testing {

// Aravis's GigE Vision fake camera (real GVCP/GVSP over UDP) serving on `address` (an interface
// address such as 127.0.0.1) in this process: for tests, demos (`mvpctl fake-gige`) and
// benchmarks. Move-only; the camera thread stops when destroyed.
class FakeGigeCamera {
 public:
  // Starts the camera (any thread; returns once its sockets are bound). kUnavailable when this
  // process does not own the GVCP socket on interface_address:3956 afterwards (the interface is
  // down, or another process's camera serves there: two tests at once): Aravis itself reports
  // such a camera as running. kInvalidInput for an address that is not IPv4.
  static Result<FakeGigeCamera> start(const std::string& interface_address,
                                      const std::string& serial);
  FakeGigeCamera(FakeGigeCamera&& other) noexcept : camera_(other.camera_) {
    other.camera_ = nullptr;
  }
  FakeGigeCamera& operator=(FakeGigeCamera&&) = delete;
  ~FakeGigeCamera();
  bool running() const;

 private:
  explicit FakeGigeCamera(void* camera) : camera_(camera) {}
  void* camera_;  // ArvGvFakeCamera*
};

}  // namespace mvpd::capture::testing
