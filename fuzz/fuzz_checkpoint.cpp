// Fuzz target: the checkpoint reader (input hygiene, libzip CRC-32 pass, PyTorchStreamReader,
// our pickle interpreter, tensor records) on arbitrary bytes. Seeds: small torch.save files
// (scripts/fuzz.sh makes one with `mvpctl model init` of the tiny test model).
#include "fuzz_util.hpp"
#include "mvpd/inference/core/checkpoint.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = mvpd_fuzz::write_file("checkpoint.pth", data, size);
  (void)mvpd::inference::read_tensor_file(path);
  return 0;
}
