// Move-only owner of one Cyclone DDS entity handle (participant, topic, writer, reader,
// condition, waitset, domain). Deleting an entity deletes its children, so members are declared
// parents first and destroyed in reverse order; deleting an already deleted child is harmless
// (dds_delete returns BAD_PARAMETER/ALREADY_DELETED, which is ignored on purpose).
#pragma once

#include <dds/dds.h>

#include <string>
#include <utility>

#include "dds_error.hpp"
#include "mvpd/base/result.hpp"

namespace mvpd::transport::detail {

class DdsEntity {
 public:
  DdsEntity() = default;
  explicit DdsEntity(dds_entity_t handle) : handle_(handle > 0 ? handle : 0) {}
  ~DdsEntity() { reset(); }
  DdsEntity(DdsEntity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  DdsEntity& operator=(DdsEntity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  DdsEntity(const DdsEntity&) = delete;
  DdsEntity& operator=(const DdsEntity&) = delete;

  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  void reset() {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = 0;
  }

 private:
  dds_entity_t handle_ = 0;
};

// Wraps a handle returned by a dds_create_*() call, or the error it encodes (classify_dds).
inline Result<DdsEntity> checked(dds_entity_t handle, const std::string& what,
                                 DdsInput input = DdsInput::kProgram) {
  if (handle < 0) return classify_dds(handle, what, input);
  return DdsEntity(handle);
}

// Owned dds_qos_t.
class DdsQos {
 public:
  DdsQos() : qos_(dds_create_qos()) {}
  ~DdsQos() { dds_delete_qos(qos_); }
  DdsQos(const DdsQos&) = delete;
  DdsQos& operator=(const DdsQos&) = delete;
  dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

}  // namespace mvpd::transport::detail
