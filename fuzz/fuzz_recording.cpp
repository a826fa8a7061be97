// Fuzz target: the recording reader: index.jsonl lines (frames, offsets, sizes, CRC-32, ground
// truth) and the frame records they point at (PNG decoding), behind a fixed one-camera manifest.
// The input is split: a length-prefixed index text, the rest is the camera's data file.
#include <fuzzer/FuzzedDataProvider.h>

#include <fstream>
#include <vector>

#include "fuzz_util.hpp"
#include "mvpd/capture/recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const std::string index = in.ConsumeRandomLengthString(1 << 16);
  const std::vector<std::uint8_t> frames = in.ConsumeRemainingBytes<std::uint8_t>();
  const std::string dir = mvpd_fuzz::temp_dir();
  static const bool manifest_written = [&] {
    std::ofstream(dir + "/recording.json")
        << R"({"format": "mvpd-recording", "version": 1, "rig": "fuzz", "codec": "png",
  "index": "index.jsonl", "rig_yaml": "rig.yaml",
  "cameras": [{"name": "cam0", "width": 8, "height": 8, "pixel_format": "bgr8",
               "codec": "png", "file": "cam0.png.bin", "fps": 30}]})";
    return true;
  }();
  (void)manifest_written;
  mvpd_fuzz::write_file("index.jsonl", reinterpret_cast<const std::uint8_t*>(index.data()),
                        index.size());
  mvpd_fuzz::write_file("cam0.png.bin", frames.data(), frames.size());
  auto rec = mvpd::capture::Recording::open(dir);
  if (!rec.ok()) return 0;
  std::vector<std::uint8_t> pixels(8 * 8 * 3);
  for (std::size_t s = 0; s < rec->sets().size() && s < 16; ++s)
    (void)rec->read_frame(0, s, pixels.data(), pixels.size());
  return 0;
}
