#include "mvpd/capture/testing/fake_gige_camera.hpp"

#include <arv.h>

namespace mvpd::capture::testing {

Result<FakeGigeCamera> FakeGigeCamera::start(const std::string& interface_address,
                                             const std::string& serial) {
  ArvGvFakeCamera* cam = arv_gv_fake_camera_new(interface_address.c_str(), serial.c_str());
  if (cam == nullptr) {
    return make_error(ErrorCode::kUnavailable,
                      "cannot start the GigE Vision fake camera on " + interface_address);
  }
  if (!arv_gv_fake_camera_is_running(cam)) {
    g_object_unref(cam);
    return make_error(ErrorCode::kUnavailable, "the GigE Vision fake camera could not bind " +
                                                   interface_address +
                                                   " (is the interface up? port 3956 in use?)");
  }
  return FakeGigeCamera(cam);
}

FakeGigeCamera::~FakeGigeCamera() {
  if (camera_ != nullptr) g_object_unref(static_cast<ArvGvFakeCamera*>(camera_));
}

bool FakeGigeCamera::running() const {
  return camera_ != nullptr &&
         arv_gv_fake_camera_is_running(static_cast<ArvGvFakeCamera*>(camera_));
}

}  // namespace mvpd::capture::testing
