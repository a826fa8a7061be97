// Fuzz target: the evaluation input reader (frames JSON: ground truth and predicted rows, every
// style) on arbitrary text. Seeds: the fixtures' eval/*/frames.json.
#include <string_view>

#include "mvpd/evaluation/input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  (void)mvpd::evaluation::parse_eval_input(text, "frames.json", {});
  return 0;
}
