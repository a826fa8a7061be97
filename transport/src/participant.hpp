// A DDS participant on the domain of an Options, honouring Options::cyclonedds_xml, and the QoS
// mapping shared by writers and readers.
#pragma once

#include <memory>

#include "dds_entity.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/transport/options.hpp"

namespace mvpd::transport::detail {

struct DomainRef;  // an explicitly created (XML-configured) domain, shared per process

class Participant {
 public:
  // Validates `options`, creates the domain from the XML if one is given and this process has
  // not created that domain yet, then the participant. Cyclone's own complaints (bad XML, no
  // network interface) are captured and returned as the error message instead of being printed.
  static Result<Participant> create(const Options& options);

  Participant(Participant&&) noexcept = default;
  Participant& operator=(Participant&&) noexcept = default;
  ~Participant();
  dds_entity_t get() const { return participant_.get(); }

 private:
  Participant() = default;
  std::shared_ptr<DomainRef> domain_;  // declared first: outlives the participant
  DdsEntity participant_;
};

enum class TopicKind { kPoses, kSkeleton, kStatus, kPreview, kFrames };

// QoS for a writer (`for_writer`) or reader of one of the three topics.
void fill_qos(dds_qos_t* qos, const Options& options, TopicKind kind, bool for_writer);

}  // namespace mvpd::transport::detail
