// mvpctl calib import | show
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "mvpd/calibration/import.hpp"
#include "mvpd/calibration/yaml_io.hpp"
#include "mvpd/cli/output.hpp"
#include "mvpd/cli/rig.hpp"

namespace mvpd::cli {
namespace {

struct ImportArgs {
  std::string panoptic, shelf, campus;
  std::vector<std::string> opencv;
  std::vector<std::string> cameras;
  std::string output;
  std::string rig_name;
  std::string unit = "mm";
};

void run_import(const ImportArgs& a) {
  const int sources =
      !a.panoptic.empty() + !a.shelf.empty() + !a.campus.empty() + !a.opencv.empty();
  if (sources != 1)
    fail(kExitBadInput,
         "calib import: give exactly one of --panoptic, --shelf, --campus, --opencv");
  const std::vector<std::string> names = a.cameras;
  std::vector<calib::Camera> cameras;
  std::string provenance;
  if (!a.panoptic.empty()) {
    auto r = calib::import_panoptic(a.panoptic, names);
    if (!r.ok()) fail(r.error());
    cameras = std::move(r).value();
    provenance = "imported from CMU Panoptic " + a.panoptic + " (R = R*M, t in mm)";
  } else if (!a.shelf.empty() || !a.campus.empty()) {
    const bool shelf = !a.shelf.empty();
    const std::string& file = shelf ? a.shelf : a.campus;
    const int* size = shelf ? calib::kShelfImageSize : calib::kCampusImageSize;
    auto r = calib::import_voxelpose(file, size[0], size[1], shelf ? "shelf_" : "campus_");
    if (!r.ok()) fail(r.error());
    cameras = std::move(r).value();
    if (!names.empty()) {
      std::vector<calib::Camera> chosen;
      for (const auto& n : names) {
        auto it = std::find_if(cameras.begin(), cameras.end(),
                               [&](const auto& c) { return c.name == n; });
        if (it == cameras.end()) fail(kExitBadInput, file + ": no camera named '" + n + "'");
        chosen.push_back(*it);
      }
      cameras = chosen;
    }
    provenance = std::string("imported from VoxelPose ") + (shelf ? "Shelf " : "Campus ") + file;
  } else {
    const double scale = a.unit == "m" ? 1000.0 : a.unit == "cm" ? 10.0 : 1.0;
    if (!names.empty() && names.size() != a.opencv.size())
      fail(kExitBadInput, "calib import: --cameras must name one camera per --opencv file");
    for (std::size_t i = 0; i < a.opencv.size(); ++i) {
      const std::string name =
          names.empty() ? std::filesystem::path(a.opencv[i]).stem().string() : names[i];
      auto r = calib::import_opencv(a.opencv[i], name, scale);
      if (!r.ok()) fail(r.error());
      cameras.push_back(std::move(r).value());
    }
    provenance = "imported from OpenCV FileStorage files";
  }
  const std::string rig_name =
      a.rig_name.empty() ? std::filesystem::path(a.output).stem().string() : a.rig_name;
  const std::string text =
      calib::write_rig_yaml(rig_name.empty() ? "rig" : rig_name, cameras, provenance);
  if (a.output.empty() || a.output == "-") {
    std::cout << text;
    return;
  }
  write_output(a.output, text, "-o");
  std::cerr << "wrote " << cameras.size() << " cameras to " << a.output << "\n";
}

// A Panoptic calibration JSON or a rig YAML; a file that does not load ends the command.
std::vector<calib::Camera> load_any(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".json") {
    auto cams = calib::import_panoptic(path);
    if (!cams.ok()) fail(cams.error());
    return std::move(cams).value();
  }
  std::vector<calib::Camera> cams;
  for (const auto& c : load_rig_or_fail(path).cameras) cams.push_back(c.calibration);
  return cams;
}

nlohmann::json mat(const calib::Mat3& m) {
  return {{m[0][0], m[0][1], m[0][2]}, {m[1][0], m[1][1], m[1][2]}, {m[2][0], m[2][1], m[2][2]}};
}

void run_show(const std::string& path, bool as_json) {
  const std::vector<calib::Camera> cams = load_any(path);
  if (as_json) {
    nlohmann::json doc;
    doc["cameras"] = nlohmann::json::array();
    for (const auto& c : cams) {
      const calib::Vec3 center = c.center();
      doc["cameras"].push_back({{"name", c.name},
                                {"width", c.width},
                                {"height", c.height},
                                {"K", mat(c.K)},
                                {"dist", c.dist},
                                {"R", mat(c.R)},
                                {"t", c.t},
                                {"center", center}});
    }
    std::cout << doc.dump(2) << "\n";
    return;
  }
  std::printf("%s: %zu cameras (world frame, mm)\n", path.c_str(), cams.size());
  for (const auto& c : cams) {
    const calib::Vec3 C = c.center(), d = c.viewing_direction();
    const calib::Vec3 zero{0, 0, 0};
    const calib::Vec2 o = calib::project_point(c, zero);
    const double depth = c.t[2];
    std::printf(
        "%-12s %dx%d  centre [%.1f, %.1f, %.1f]  looking [%.3f, %.3f, %.3f]  f %.1f x %.1f px  "
        "c (%.1f, %.1f)\n",
        c.name.c_str(), c.width, c.height, C[0], C[1], C[2], d[0], d[1], d[2], c.fx(), c.fy(),
        c.cx(), c.cy());
    if (depth > 0) {
      const bool inside = o[0] >= 0 && o[0] < c.width && o[1] >= 0 && o[1] < c.height;
      std::printf("%-12s world origin -> (%.1f, %.1f) px%s\n", "", o[0], o[1],
                  inside ? "" : "  (outside the image)");
    } else {
      std::printf("%-12s world origin is behind the camera\n", "");
    }
  }
}

}  // namespace

void add_calib_commands(CLI::App& app) {
  CLI::App* calib = app.add_subcommand("calib", describe("calib"));
  calib->require_subcommand(1);

  static ImportArgs import_args;
  CLI::App* imp = calib->add_subcommand("import", "Convert a calibration into an mvpd rig YAML");
  auto* p =
      imp->add_option("--panoptic", import_args.panoptic, "CMU Panoptic calibration_<seq>.json")
          ->check(CLI::ExistingFile);
  auto* s = imp->add_option("--shelf", import_args.shelf, "VoxelPose/MvP Shelf calibration JSON")
                ->check(CLI::ExistingFile);
  auto* c = imp->add_option("--campus", import_args.campus, "VoxelPose/MvP Campus calibration JSON")
                ->check(CLI::ExistingFile);
  auto* o =
      imp->add_option("--opencv", import_args.opencv, "OpenCV FileStorage YAML, one per camera")
          ->check(CLI::ExistingFile);
  p->excludes(s)->excludes(c)->excludes(o);
  s->excludes(c)->excludes(o);
  c->excludes(o);
  imp->add_option("--cameras", import_args.cameras,
                  "cameras to keep, in view order (00_03,00_06,...)")
      ->delimiter(',');
  imp->add_option("--unit", import_args.unit, "translation unit of --opencv files")
      ->check(CLI::IsMember({"mm", "cm", "m"}));
  imp->add_option("--name", import_args.rig_name, "rig name (default: output file stem)");
  imp->add_option("-o,--output", import_args.output, "rig YAML to write (default: stdout)");
  imp->callback([] { run_import(import_args); });

  static std::string show_path;
  static bool show_json = false;
  CLI::App* show = calib->add_subcommand(
      "show", "Per camera: centre, viewing direction, focal length, origin reprojection");
  show->add_option("FILE", show_path, "rig YAML (or Panoptic calibration JSON)")->required();
  show->add_flag("--json", show_json,
                 "machine-readable: {\"cameras\": [{name, width, height, K, dist, R, t, center}]}");
  show->callback([] { run_show(show_path, show_json); });
}

}  // namespace mvpd::cli
