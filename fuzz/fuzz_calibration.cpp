// Fuzz target: the calibration importers (Panoptic JSON, VoxelPose Shelf/Campus JSON, OpenCV
// FileStorage YAML, rig-YAML cameras) on arbitrary bytes; the first byte picks the importer.
// Seeds: the fixtures' calibration.json, config/examples/*.yaml.
#include "fuzz_util.hpp"
#include "mvpd/calibration/import.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t which = data[0] % 4;
  const std::string path = mvpd_fuzz::write_file("calibration", data + 1, size - 1);
  namespace calib = mvpd::calib;
  switch (which) {
    case 0: {
      auto r = calib::import_panoptic(path, {});
      if (r.ok())
        for (const auto& c : *r) (void)calib::validate_camera(c);
      break;
    }
    case 1:
      (void)calib::import_voxelpose(path, calib::kShelfImageSize[0], calib::kShelfImageSize[1], "");
      break;
    case 2:
      (void)calib::import_opencv(path, "cam", 1.0);
      break;
    default:
      (void)calib::load_rig_cameras(path);
      break;
  }
  return 0;
}
