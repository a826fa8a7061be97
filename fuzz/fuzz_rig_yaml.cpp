// Fuzz target: the rig YAML loader (config::load_rig_config: YamlReader, schema, validation) on
// arbitrary bytes. Paths inside the rig resolve relative to the temporary directory, so nothing
// outside it is read. Seeds: config/examples/*.yaml.
#include "fuzz_util.hpp"
#include "mvpd/base/diagnostics.hpp"
#include "mvpd/config/load.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = mvpd_fuzz::write_file("rig.yaml", data, size);
  mvpd::Diagnostics diagnostics;
  auto rig = mvpd::config::load_rig_config(path, diagnostics);
  if (rig.ok()) {
    (void)mvpd::config::to_yaml(*rig);
    (void)mvpd::config::summary(*rig);
  }
  return 0;
}
