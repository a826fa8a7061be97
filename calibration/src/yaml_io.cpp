#include "mvpd/calibration/yaml_io.hpp"

#include <cmath>

#include "mvpd/base/yaml/reader.hpp"

namespace mvpd::calib {

const std::vector<std::string>& inline_calibration_keys() {
  static const std::vector<std::string> keys = {"width", "height", "K", "dist", "R", "t"};
  return keys;
}

bool parse_inline_calibration(const YAML::Node& node, const std::string& file, double unit_to_mm,
                              Camera& camera, Diagnostics& diagnostics) {
  YamlReader reader(file, diagnostics);
  const std::size_t before = diagnostics.size();
  const std::string where = camera.name.empty() ? "calibration" : camera.name + ".calibration";
  if (!reader.expect_map(node, where)) return false;
  reader.check_keys(node, inline_calibration_keys(), where);
  for (const char* key : {"K", "R", "t"}) {
    if (!node[key]) reader.error(node, where + " is missing '" + key + "'");
  }
  if (node["width"]) {
    if (auto v = reader.integer(node["width"], where + ".width", 1, 65535)) camera.width = *v;
  }
  if (node["height"]) {
    if (auto v = reader.integer(node["height"], where + ".height", 1, 65535)) camera.height = *v;
  }
  if (node["K"]) {
    double k[9];
    if (reader.matrix(node["K"], where + ".K", 3, 3, k)) {
      for (int i = 0; i < 9; ++i) camera.K[i / 3][i % 3] = k[i];
      if (!(k[0] > 0) || !(k[4] > 0)) reader.error(node["K"], where + ".K: fx and fy must be > 0");
      if (k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1)
        reader.error(node["K"], where + ".K: the last row must be [0, 0, 1] and K[1][0] must be 0");
    }
  }
  camera.dist = {0, 0, 0, 0, 0};
  if (node["dist"]) {
    const YAML::Node d = node["dist"];
    if (d.IsSequence() && (d.size() == 4 || d.size() == 5)) {
      double v[5] = {0, 0, 0, 0, 0};
      if (reader.matrix(d, where + ".dist", 1, static_cast<int>(d.size()), v))
        for (int i = 0; i < 5; ++i) camera.dist[i] = v[i];
    } else {
      reader.error(d, where + ".dist must be a list [k1, k2, p1, p2, k3] (k3 may be left out)");
    }
  }
  if (node["R"]) {
    double r[9];
    if (reader.matrix(node["R"], where + ".R", 3, 3, r)) {
      for (int i = 0; i < 9; ++i) camera.R[i / 3][i % 3] = r[i];
      const Mat3 rrt = multiply(camera.R, transpose(camera.R));
      double worst = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(rrt[i][j] - (i == j)));
      if (worst > 1e-6 || determinant(camera.R) < 0)
        reader.error(node["R"], where + ".R is not a rotation matrix (R*R^T must be I, det +1)");
    }
  }
  if (node["t"]) {
    double t[3];
    if (reader.matrix(node["t"], where + ".t", 3, 1, t))
      for (int i = 0; i < 3; ++i) camera.t[i] = t[i] * unit_to_mm;
  }
  return diagnostics.size() == before;
}

namespace {

void emit_row(YAML::Emitter& out, const double* v, int n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << YAML::Node(format_double(v[i]));
  out << YAML::EndSeq;
}

}  // namespace

void emit_inline_calibration(YAML::Emitter& out, const Camera& camera) {
  out << YAML::BeginMap;
  out << YAML::Key << "width" << YAML::Value << camera.width;
  out << YAML::Key << "height" << YAML::Value << camera.height;
  out << YAML::Key << "K" << YAML::Value << YAML::BeginSeq;
  for (const auto& row : camera.K) emit_row(out, row.data(), 3);
  out << YAML::EndSeq;
  out << YAML::Key << "dist" << YAML::Value;
  emit_row(out, camera.dist.data(), 5);
  out << YAML::Key << "R" << YAML::Value << YAML::BeginSeq;
  for (const auto& row : camera.R) emit_row(out, row.data(), 3);
  out << YAML::EndSeq;
  out << YAML::Key << "t" << YAML::Value;
  emit_row(out, camera.t.data(), 3);
  out << YAML::Comment("mm, world to camera");
  out << YAML::EndMap;
}

std::string write_rig_yaml(const std::string& rig_name, const std::vector<Camera>& cameras,
                           const std::string& provenance) {
  YAML::Emitter out;
  out << YAML::Comment("mvpd rig; " + provenance) << YAML::Newline;
  out << YAML::BeginMap;
  out << YAML::Key << "rig" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << rig_name;
  out << YAML::Key << "units" << YAML::Value << "mm";
  out << YAML::Key << "axes" << YAML::Value << "z-up";
  out << YAML::EndMap;
  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const Camera& c : cameras) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << c.name;
    out << YAML::Key << "source" << YAML::Value;
    out << YAML::Comment("placeholder: replace with this camera's v4l2/gige/replay source");
    out << YAML::BeginMap << YAML::Key << "type" << YAML::Value << "synthetic";
    out << YAML::Key << "width" << YAML::Value << c.width;
    out << YAML::Key << "height" << YAML::Value << c.height;
    out << YAML::EndMap;
    out << YAML::Key << "calibration" << YAML::Value;
    emit_inline_calibration(out, c);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace mvpd::calib
