#include "mvpd/calibration/import.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/base/input_file.hpp"
#include "mvpd/base/json/reader.hpp"
#include "mvpd/base/yaml/reader.hpp"
#include "mvpd/calibration/yaml_io.hpp"

namespace mvpd::calib {
namespace {

using json = nlohmann::json;

Error bad(const std::string& path, const std::string& message) {
  return make_error(ErrorCode::kInvalidInput, path + ": " + message);
}

// Through base's input hygiene: a regular file within the calibration size limit, never a
// FIFO or device (kNotFound when missing, kInvalidInput otherwise; the message names the file).
Result<std::string> read_text(const std::string& path) {
  return read_input_file(path, kCalibrationInput);
}

Result<json> read_json(const std::string& path) {
  MVPD_ASSIGN_OR_RETURN(std::string text, read_text(path));
  ParsedJson parsed = parse_json(text);
  if (parsed.error) {
    return bad(parsed.error->place(path),
               parsed.error->at ? "not valid JSON" : "not valid JSON (a number is out of range)");
  }
  return std::move(parsed.value);
}

// Reads a rows x cols matrix from nested or flat JSON arrays at `where`.
Status json_matrix(const std::string& path, const json& node, const std::string& where, int rows,
                   int cols, double* out) {
  std::vector<double> flat;
  auto take = [&](const json& v) {
    if (!v.is_number()) return false;
    flat.push_back(v.get<double>());
    return true;
  };
  bool shape_ok = node.is_array();
  if (shape_ok) {
    for (const auto& row : node) {
      if (row.is_array()) {
        for (const auto& v : row) shape_ok = shape_ok && take(v);
      } else {
        shape_ok = shape_ok && take(row);
      }
    }
  }
  if (!shape_ok || static_cast<int>(flat.size()) != rows * cols) {
    return bad(path, where + " must be a " + std::to_string(rows) + "x" + std::to_string(cols) +
                         " array of numbers");
  }
  for (int i = 0; i < rows * cols; ++i) {
    if (!std::isfinite(flat[i])) return bad(path, where + " holds a non-finite number");
    out[i] = flat[i];
  }
  return {};
}

Status json_matrix3(const std::string& path, const json& node, const std::string& where, Mat3& m) {
  double v[9];
  MVPD_TRY(json_matrix(path, node, where, 3, 3, v));
  for (int i = 0; i < 9; ++i) m[i / 3][i % 3] = v[i];
  return {};
}

}  // namespace

Status validate_camera(const Camera& c) {
  if (c.width <= 0 || c.height <= 0) {
    return make_error(ErrorCode::kInvalidInput, "image size must be positive");
  }
  if (!(c.K[0][0] > 0) || !(c.K[1][1] > 0)) {
    return make_error(ErrorCode::kInvalidInput, "K: fx and fy must be > 0");
  }
  const Mat3 rrt = multiply(c.R, transpose(c.R));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (!(std::abs(rrt[i][j] - (i == j ? 1.0 : 0.0)) < 1e-6)) {
        return make_error(ErrorCode::kInvalidInput, "R is not orthonormal");
      }
  if (!(determinant(c.R) > 0)) {
    return make_error(ErrorCode::kInvalidInput, "R has determinant -1 (a reflection)");
  }
  for (double v : c.t)
    if (!std::isfinite(v)) return make_error(ErrorCode::kInvalidInput, "t is not finite");
  for (double v : c.dist)
    if (!std::isfinite(v)) return make_error(ErrorCode::kInvalidInput, "dist is not finite");
  return {};
}

Result<std::vector<Camera>> import_panoptic(const std::string& path,
                                            const std::vector<std::string>& names) {
  MVPD_ASSIGN_OR_RETURN(json doc, read_json(path));
  if (!doc.is_object() || !doc.contains("cameras") || !doc["cameras"].is_array()) {
    return bad(path, "not a CMU Panoptic calibration file (no \"cameras\" array)");
  }
  std::vector<Camera> all;
  const json& cams = doc["cameras"];
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const json& c = cams[i];
    const std::string where = "cameras[" + std::to_string(i) + "]";
    if (!c.is_object() || !c.contains("name") || !c["name"].is_string()) {
      return bad(path, where + " has no \"name\"");
    }
    Camera cam;
    cam.name = c["name"].get<std::string>();
    const std::string at = where + " (" + cam.name + ")";
    for (const char* key : {"K", "R", "t", "distCoef", "resolution"}) {
      if (!c.contains(key)) return bad(path, at + " has no \"" + key + "\"");
    }
    double res[2];
    MVPD_TRY(json_matrix(path, c["resolution"], at + ".resolution", 1, 2, res));
    cam.width = static_cast<int>(res[0]);
    cam.height = static_cast<int>(res[1]);
    MVPD_TRY(json_matrix3(path, c["K"], at + ".K", cam.K));
    Mat3 r_panoptic;
    MVPD_TRY(json_matrix3(path, c["R"], at + ".R", r_panoptic));
    double t[3];
    MVPD_TRY(json_matrix(path, c["t"], at + ".t", 3, 1, t));
    const json& d = c["distCoef"];
    double dist[5] = {0, 0, 0, 0, 0};
    if (!d.is_array() || (d.size() != 5 && d.size() != 4)) {
      return bad(path, at + ".distCoef must be [k1, k2, p1, p2, k3]");
    }
    MVPD_TRY(json_matrix(path, d, at + ".distCoef", 1, static_cast<int>(d.size()), dist));
    for (int k = 0; k < 5; ++k) cam.dist[k] = dist[k];
    // MvP's panoptic.py: R = R.dot(M); the world becomes z-up, t is in centimetres.
    cam.R = multiply(r_panoptic, kPanopticToMvp);
    for (int k = 0; k < 3; ++k) cam.t[k] = t[k] * 10.0;
    if (auto s = validate_camera(cam); !s.ok()) return bad(path, at + ": " + s.error().message);
    all.push_back(std::move(cam));
  }
  if (names.empty()) return all;
  std::vector<Camera> chosen;
  for (const std::string& name : names) {
    bool found = false;
    for (const Camera& c : all) {
      if (c.name == name) {
        chosen.push_back(c);
        found = true;
        break;
      }
    }
    if (!found) {
      std::string list;
      for (const Camera& c : all) list += (list.empty() ? "" : ", ") + c.name;
      if (list.size() > 200) list = list.substr(0, 200) + "...";
      return make_error(ErrorCode::kNotFound,
                        path + ": no camera named '" + name + "' (the file has " + list + ")");
    }
  }
  return chosen;
}

Result<std::vector<Camera>> import_voxelpose(const std::string& path, int width, int height,
                                             const std::string& name_prefix) {
  MVPD_ASSIGN_OR_RETURN(json doc, read_json(path));
  if (!doc.is_object() || doc.empty()) {
    return bad(path,
               "not a Shelf/Campus calibration file (expected {\"0\": {R, T, fx, ...}, ...})");
  }
  std::vector<std::pair<int, Camera>> cams;
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    const std::string where = "\"" + it.key() + "\"";
    char* end = nullptr;
    const long index = std::strtol(it.key().c_str(), &end, 10);
    if (it.key().empty() || *end != '\0' || index < 0) {
      return bad(path, "camera key " + where + " is not a camera index");
    }
    const json& c = it.value();
    if (!c.is_object()) return bad(path, where + " is not an object");
    for (const char* key : {"R", "T", "fx", "fy", "cx", "cy", "k", "p"}) {
      if (!c.contains(key)) return bad(path, where + " has no \"" + key + "\"");
    }
    Camera cam;
    cam.name = name_prefix + it.key();
    cam.width = width;
    cam.height = height;
    MVPD_TRY(json_matrix3(path, c["R"], where + ".R", cam.R));
    double center[3], k[3], p[2], f[4];
    MVPD_TRY(json_matrix(path, c["T"], where + ".T", 3, 1, center));
    MVPD_TRY(json_matrix(path, c["k"], where + ".k", 3, 1, k));
    MVPD_TRY(json_matrix(path, c["p"], where + ".p", 2, 1, p));
    const char* fk[4] = {"fx", "fy", "cx", "cy"};
    for (int i = 0; i < 4; ++i) {
      if (!c[fk[i]].is_number()) return bad(path, where + "." + fk[i] + " must be a number");
      f[i] = c[fk[i]].get<double>();
    }
    cam.K = {{{f[0], 0, f[2]}, {0, f[1], f[3]}, {0, 0, 1}}};
    cam.dist = {k[0], k[1], p[0], p[1], k[2]};
    // The file stores the camera centre C; our extrinsics are t = -R C.
    const Vec3 rc = multiply(cam.R, Vec3{center[0], center[1], center[2]});
    cam.t = {-rc[0], -rc[1], -rc[2]};
    if (auto s = validate_camera(cam); !s.ok()) return bad(path, where + ": " + s.error().message);
    cams.emplace_back(static_cast<int>(index), std::move(cam));
  }
  std::sort(cams.begin(), cams.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Camera> out;
  for (auto& c : cams) out.push_back(std::move(c.second));
  return out;
}

namespace {

// OpenCV writes matrices as !!opencv-matrix {rows, cols, dt, data}; older tools plain lists.
bool opencv_matrix(YamlReader& reader, const YAML::Node& node, const std::string& what, int rows,
                   int cols, std::vector<double>& out) {
  if (node.IsMap() && node["data"]) {
    const YAML::Node data = node["data"];
    if (!data.IsSequence()) {
      reader.error(node, what + ".data must be a list of numbers");
      return false;
    }
    const int n = static_cast<int>(data.size());
    if (rows * cols != 0 && n != rows * cols) {
      reader.error(data, what + " must hold " + std::to_string(rows * cols) + " numbers, not " +
                             std::to_string(n));
      return false;
    }
    out.resize(n);
    return reader.matrix(data, what, 1, n, out.data());
  }
  if (node.IsSequence()) {
    const int n = rows * cols != 0 ? rows * cols : static_cast<int>(node.size());
    out.resize(n);
    return reader.matrix(node, what, rows == 0 ? 1 : rows, rows == 0 ? n : cols, out.data());
  }
  reader.error(node, what + " must be an OpenCV matrix (rows, cols, dt, data)");
  return false;
}

YAML::Node first_of(const YAML::Node& map, std::initializer_list<const char*> keys) {
  for (const char* k : keys)
    if (map[k]) return map[k];
  return YAML::Node(YAML::NodeType::Undefined);
}

}  // namespace

Result<Camera> import_opencv(const std::string& path, const std::string& name, double unit_to_mm) {
  MVPD_ASSIGN_OR_RETURN(std::string text, read_text(path));
  // FileStorage starts with the YAML 1.0 directive "%YAML:1.0", which YAML 1.2 parsers reject;
  // blank it out (keeping line numbers) rather than asking users to edit their files.
  if (text.rfind("%YAML", 0) == 0) {
    const std::size_t eol = text.find('\n');
    text.replace(0, eol == std::string::npos ? text.size() : eol, "");
  }
  Diagnostics diagnostics;
  YamlReader reader(path, diagnostics);
  auto root = reader.load_string(text);
  if (!root) return diagnostics.to_error();
  if (!reader.expect_map(*root, "the OpenCV calibration file")) return diagnostics.to_error();
  Camera cam;
  cam.name = name;
  const YAML::Node k = first_of(*root, {"camera_matrix", "K", "cameraMatrix", "M"});
  const YAML::Node d =
      first_of(*root, {"distortion_coefficients", "D", "dist_coeffs", "distCoeffs"});
  const YAML::Node w = first_of(*root, {"image_width", "width"});
  const YAML::Node h = first_of(*root, {"image_height", "height"});
  const YAML::Node r = first_of(*root, {"R", "rotation_matrix"});
  const YAML::Node rv = first_of(*root, {"rvec", "rvecs", "rotation_vector"});
  const YAML::Node t = first_of(*root, {"T", "t", "tvec", "tvecs", "translation_vector"});
  if (!k) reader.error(*root, "no camera_matrix (or K) in the file");
  if (!w || !h) reader.error(*root, "no image_width / image_height in the file");
  if (!r && !rv) reader.error(*root, "no extrinsics: need R (3x3) or rvec (3x1)");
  if (!t) reader.error(*root, "no extrinsics: need T or tvec (3x1)");
  if (!diagnostics.empty()) return diagnostics.to_error();
  std::vector<double> v;
  if (opencv_matrix(reader, k, "camera_matrix", 3, 3, v))
    for (int i = 0; i < 9; ++i) cam.K[i / 3][i % 3] = v[i];
  if (d) {
    if (opencv_matrix(reader, d, "distortion_coefficients", 0, 0, v)) {
      if (v.size() < 4) {
        reader.error(d, "distortion_coefficients must hold at least k1 k2 p1 p2");
      } else {
        for (std::size_t i = 0; i < 5 && i < v.size(); ++i) cam.dist[i] = v[i];
        for (std::size_t i = 5; i < v.size(); ++i)
          if (v[i] != 0)
            reader.error(d, "only 5 distortion coefficients (k1 k2 p1 p2 k3) are supported");
      }
    }
  }
  if (auto x = reader.integer(w, "image_width", 1, 65535)) cam.width = static_cast<int>(*x);
  if (auto x = reader.integer(h, "image_height", 1, 65535)) cam.height = static_cast<int>(*x);
  if (r) {
    if (opencv_matrix(reader, r, "R", 3, 3, v))
      for (int i = 0; i < 9; ++i) cam.R[i / 3][i % 3] = v[i];
  } else if (opencv_matrix(reader, rv, "rvec", 3, 1, v)) {
    // Rodrigues: rotation by |v| about v/|v|.
    const double theta = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    cam.R = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    if (theta > 0) {
      const double x = v[0] / theta, y = v[1] / theta, z = v[2] / theta;
      const double c = std::cos(theta), s = std::sin(theta), C = 1 - c;
      cam.R = {{{c + x * x * C, x * y * C - z * s, x * z * C + y * s},
                {y * x * C + z * s, c + y * y * C, y * z * C - x * s},
                {z * x * C - y * s, z * y * C + x * s, c + z * z * C}}};
    }
  }
  if (opencv_matrix(reader, t, "T", 3, 1, v))
    for (int i = 0; i < 3; ++i) cam.t[i] = v[i] * unit_to_mm;
  if (!diagnostics.empty()) return diagnostics.to_error();
  if (auto s = validate_camera(cam); !s.ok()) return bad(path, s.error().message);
  return cam;
}

Result<std::vector<Camera>> load_rig_cameras(const std::string& path) {
  Diagnostics diagnostics;
  YamlReader reader(path, diagnostics);
  auto root = reader.load_file(kCalibrationInput);
  if (!root) return diagnostics.to_error();
  if (!root->IsMap() || !(*root)["cameras"] || !(*root)["cameras"].IsSequence()) {
    return bad(path, "not an mvpd rig file (no 'cameras' list)");
  }
  double unit_to_mm = 1.0;
  // Every subscript below is on a node checked to be a map first: yaml-cpp throws BadSubscript
  // for operator[] on a scalar (a fuzzed rig file had `calibration: 5`).
  if ((*root)["rig"] && (*root)["rig"].IsMap() && (*root)["rig"]["units"] &&
      (*root)["rig"]["units"].IsScalar() && (*root)["rig"]["units"].Scalar() == "m") {
    unit_to_mm = 1000.0;
  }
  std::vector<Camera> cams;
  for (const YAML::Node& c : (*root)["cameras"]) {
    Camera cam;
    if (c.IsMap() && c["name"] && c["name"].IsScalar()) cam.name = c["name"].Scalar();
    if (!c.IsMap() || !c["calibration"]) {
      reader.error(c, "camera '" + cam.name + "' has no calibration");
      continue;
    }
    if (!c["calibration"].IsMap()) {
      reader.error(c["calibration"], "camera '" + cam.name + "': calibration must be a map");
      continue;
    }
    if (c["calibration"]["file"]) {
      reader.error(c["calibration"], "camera '" + cam.name +
                                         "' refers to a calibration file; load the rig with "
                                         "`mvpctl config show` to resolve it");
      continue;
    }
    if (parse_inline_calibration(c["calibration"], path, unit_to_mm, cam, diagnostics)) {
      cams.push_back(std::move(cam));
    }
  }
  if (!diagnostics.empty()) return diagnostics.to_error();
  return cams;
}

}  // namespace mvpd::calib
