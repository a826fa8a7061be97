// Fuzz target: the conversion of a received DDS pose sample into the C++ types (from_wire: track
// states, ages, joint counts, non-finite values are validated there) and of the writer identity
// in discovery user data (decode_user_data). The wire struct is filled from the input as a
// subscriber could receive it from any publisher on the domain.
#include <fuzzer/FuzzedDataProvider.h>

#include <string>
#include <vector>

#include "convert.hpp"
#include "mvpd/transport/writer_identity.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const std::string user_data = in.ConsumeRandomLengthString(512);
  (void)mvpd::transport::decode_user_data(user_data);

  std::string rig = in.ConsumeRandomLengthString(64);
  const std::size_t persons = in.ConsumeIntegralInRange<std::size_t>(0, 8);
  std::vector<mvpd_msgs_msg_dds__Person_> people(persons);
  std::vector<std::vector<mvpd_msgs_msg_dds__Joint_>> joints(persons);
  for (std::size_t p = 0; p < persons; ++p) {
    auto& person = people[p];
    person = {};
    person.id = in.ConsumeIntegral<std::uint32_t>();
    person.state = in.ConsumeIntegral<std::uint8_t>();
    person.age_s = in.ConsumeFloatingPoint<float>();
    person.score = in.ConsumeFloatingPoint<float>();
    joints[p].resize(in.ConsumeIntegralInRange<std::size_t>(0, 20));
    for (auto& j : joints[p]) {
      j.x = in.ConsumeFloatingPoint<float>();
      j.y = in.ConsumeFloatingPoint<float>();
      j.z = in.ConsumeFloatingPoint<float>();
      j.confidence = in.ConsumeFloatingPoint<float>();
    }
    person.joints._buffer = joints[p].data();
    person.joints._length = person.joints._maximum = static_cast<std::uint32_t>(joints[p].size());
  }
  mvpd_msgs_msg_dds__PoseFrame_ wire{};
  wire.rig = rig.data();
  wire.seq = in.ConsumeIntegral<std::uint64_t>();
  wire.stamp_ns = in.ConsumeIntegral<std::int64_t>();
  wire.publish_ns = in.ConsumeIntegral<std::int64_t>();
  wire.skeleton_id = in.ConsumeIntegral<std::uint32_t>();
  wire.persons._buffer = people.data();
  wire.persons._length = wire.persons._maximum = static_cast<std::uint32_t>(persons);
  (void)mvpd::transport::detail::from_wire(wire);
  return 0;
}
