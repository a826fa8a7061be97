// Fuzz target: the official MvP model-config reader (YAML -> ModelConfig, validation, the
// state-dict layout it implies). Seeds: config/examples/models/*.yaml, tests/*/data/*.yaml.
#include <string>

#include "mvpd/inference/model/official_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)mvpd::inference::parse_official_config(text, "model.yaml");
  return 0;
}
