// Fuzz target: the torch-free checkpoint index `mvpctl config check` uses (no LibTorch: cheap to
// build, so CI fuzzes it on every run). An input starting with "PK" is a whole checkpoint file:
// input hygiene, libzip (CRC-32 of every member), data.pkl, storage records, layout match against
// the default model config. Anything else goes straight to the pickle interpreter, so mutations
// reach its opcodes without first having to repair zip CRCs. Seeds: the tiny checkpoint and its
// data.pkl (scripts/fuzz.sh makes both).
#include <cstring>

#include "fuzz_util.hpp"
#include "mvpd/inference/model/checkpoint_index.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size >= 2 && std::memcmp(data, "PK", 2) == 0) {
    static const mvpd::inference::ModelConfig config{};
    const std::string path = mvpd_fuzz::write_file("checkpoint.pth", data, size);
    (void)mvpd::inference::verify_checkpoint_without_torch(path, config);
  } else {
    (void)mvpd::inference::parse_state_dict_pickle(
        std::string_view(reinterpret_cast<const char*>(data), size));
  }
  return 0;
}
