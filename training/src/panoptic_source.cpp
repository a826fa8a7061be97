#include "mvpd/training/panoptic_source.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "input_limits.hpp"
#include "mvpd/base/diagnostics.hpp"
#include "mvpd/base/input_file.hpp"
#include "mvpd/base/json/reader.hpp"
#include "mvpd/calibration/import.hpp"
#include "mvpd/inference/image.hpp"

namespace mvpd::training {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr int kCoco19Joints = 19;
// panoptic.py: joints_vis = pose3d[:, -1] > 0.1
constexpr double kVisibleConfidence = 0.1;

Error bad(const std::string& where, const std::string& message) {
  return make_error(ErrorCode::kInvalidInput, where + ": " + message);
}

bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

Result<json> read_json(const std::string& path) {
  MVPD_ASSIGN_OR_RETURN(const std::string text, read_input_file(path, kDatasetAnnotationInput));
  ParsedJson parsed = parse_json(text);
  if (parsed.error) return bad(parsed.error->place(path), "not valid JSON");
  return std::move(parsed.value);
}

// The image the authors' loader pairs with a pose file: basename with "body3DScene" removed and
// the json extension made jpg, prefixed with the camera name, under hdImgs/<cam>/.
std::string image_name(const std::string& pose_basename, const std::string& cam) {
  std::string postfix = pose_basename;
  const std::string tag = "body3DScene";
  for (std::size_t at; (at = postfix.find(tag)) != std::string::npos;)
    postfix.erase(at, tag.size());
  postfix = postfix.substr(0, postfix.size() - 4) + "jpg";  // "...json" -> "...jpg"
  return cam + postfix;
}

struct Bodies {
  std::vector<std::vector<std::array<float, 3>>> persons_mm;
  std::vector<std::vector<float>> vis;
};

// One pose file -> the kept persons. Bodies with an invisible root are dropped (panoptic.py
// `if not joints_vis[self.root_id]: continue`).
Result<Bodies> read_bodies(const std::string& path, int num_joints, int root_joint) {
  MVPD_ASSIGN_OR_RETURN(json doc, read_json(path));
  if (!doc.is_object() || !doc.contains("bodies") || !doc["bodies"].is_array())
    return bad(path, "not a Panoptic hdPose3d_stage1_coco19 file (no \"bodies\" array)");
  Bodies out;
  const json& bodies = doc["bodies"];
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const std::string where = "bodies[" + std::to_string(b) + "].joints19";
    const json& body = bodies[b];
    if (!body.is_object() || !body.contains("joints19") || !body["joints19"].is_array())
      return bad(path, "bodies[" + std::to_string(b) + "] has no \"joints19\" array");
    const json& j19 = body["joints19"];
    if (j19.size() != static_cast<std::size_t>(kCoco19Joints * 4))
      return bad(path, where + " has " + std::to_string(j19.size()) +
                           " values; a coco19 body has 19 joints x (x, y, z, confidence) = 76");
    double v[kCoco19Joints * 4];
    for (std::size_t k = 0; k < j19.size(); ++k) {
      if (!j19[k].is_number() || !std::isfinite(j19[k].get<double>()))
        return bad(path, where + "[" + std::to_string(k) + "] is not a finite number");
      v[k] = j19[k].get<double>();
    }
    std::vector<std::array<float, 3>> joints(num_joints);
    std::vector<float> vis(num_joints);
    for (int j = 0; j < num_joints; ++j) {
      const double x = v[4 * j], y = v[4 * j + 1], z = v[4 * j + 2], conf = v[4 * j + 3];
      vis[j] = conf > kVisibleConfidence ? 1.0f : 0.0f;
      // Row vector times M = [[1,0,0],[0,0,-1],[0,1,0]]: (x, y, z) -> (x, z, -y); cm -> mm.
      joints[j] = {static_cast<float>(x * 10.0), static_cast<float>(z * 10.0),
                   static_cast<float>(-y * 10.0)};
    }
    if (vis[root_joint] == 0.0f) continue;
    out.persons_mm.push_back(std::move(joints));
    out.vis.push_back(std::move(vis));
  }
  return out;
}

}  // namespace

const std::vector<std::string>& PanopticSamples::authors_camera_list() {
  static const std::vector<std::string> list{"00_12", "00_06", "00_23", "00_13", "00_03"};
  return list;
}

Result<std::vector<std::string>> PanopticSamples::authors_cameras(
    const std::string& calibration_json, int views) {
  const auto& list = authors_camera_list();
  if (views < 1 || views > static_cast<int>(list.size()))
    return make_error(ErrorCode::kInvalidInput,
                      "the authors' Panoptic camera list has 5 cameras; a model with " +
                          std::to_string(views) + " views needs the cameras named explicitly");
  MVPD_ASSIGN_OR_RETURN(std::vector<calib::Camera> all, calib::import_panoptic(calibration_json));
  const std::vector<std::string> wanted(list.begin(), list.begin() + views);
  std::vector<std::string> out;
  for (const auto& c : all)
    if (std::find(wanted.begin(), wanted.end(), c.name) != wanted.end() &&
        std::find(out.begin(), out.end(), c.name) == out.end())
      out.push_back(c.name);
  if (out.size() != wanted.size()) {
    for (const auto& w : wanted)
      if (std::find(out.begin(), out.end(), w) == out.end())
        return make_error(ErrorCode::kNotFound, calibration_json + ": no camera named '" + w +
                                                    "' (the authors' camera list needs it)");
  }
  return out;
}

Result<std::unique_ptr<PanopticSamples>> PanopticSamples::create(
    const std::string& root, const std::vector<std::string>& sequences,
    const std::vector<std::string>& cameras, int frame_interval, int num_joints, int root_joint) {
  if (frame_interval < 1)
    return make_error(ErrorCode::kInvalidInput, "the Panoptic frame interval must be >= 1");
  if (num_joints < 1 || num_joints > kCoco19Joints)
    return make_error(ErrorCode::kInvalidInput, "Panoptic coco19 bodies keep 1..19 joints, not " +
                                                    std::to_string(num_joints));
  if (root_joint < 0 || root_joint >= num_joints)
    return make_error(ErrorCode::kInvalidInput, "the root joint " + std::to_string(root_joint) +
                                                    " is not one of the " +
                                                    std::to_string(num_joints) + " kept joints");
  if (sequences.empty()) return make_error(ErrorCode::kInvalidInput, "no Panoptic sequence given");
  if (cameras.empty()) return make_error(ErrorCode::kInvalidInput, "no Panoptic camera given");
  if (std::set<std::string>(cameras.begin(), cameras.end()).size() != cameras.size())
    return make_error(ErrorCode::kInvalidInput, "a Panoptic camera is named twice");
  if (!is_dir(root))
    return make_error(ErrorCode::kNotFound, root + ": no such Panoptic dataset directory");

  std::unique_ptr<PanopticSamples> self(new PanopticSamples());
  self->sequences_ = sequences;
  self->camera_names_ = cameras;
  std::int64_t pose_files = 0;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const std::string& seq = sequences[s];
    const fs::path dir = fs::path(root) / seq;
    if (seq.empty() || !is_dir(dir))
      return make_error(ErrorCode::kNotFound,
                        dir.string() + ": no such Panoptic sequence directory");
    const fs::path calib_path = dir / ("calibration_" + seq + ".json");
    if (!is_file(calib_path))
      return make_error(ErrorCode::kNotFound,
                        calib_path.string() + ": the sequence's calibration file is missing");
    MVPD_ASSIGN_OR_RETURN(std::vector<calib::Camera> cams,
                          calib::import_panoptic(calib_path.string(), cameras));
    self->cameras_.push_back(std::move(cams));

    std::vector<fs::path> cam_dirs;
    for (const auto& cam : cameras) {
      cam_dirs.push_back(dir / "hdImgs" / cam);
      if (!is_dir(cam_dirs.back()))
        return make_error(ErrorCode::kNotFound,
                          cam_dirs.back().string() + ": no image directory for camera " + cam);
    }
    const fs::path pose_dir = dir / "hdPose3d_stage1_coco19";
    if (!is_dir(pose_dir))
      return make_error(ErrorCode::kNotFound, pose_dir.string() + ": no such pose directory");
    // glob('*.json') sorted: regular files, no hidden ones, byte order of the names.
    std::vector<std::string> names;
    std::error_code ec;
    for (fs::directory_iterator it(pose_dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.size() > 5 && name[0] != '.' && name.compare(name.size() - 5, 5, ".json") == 0 &&
          is_file(it->path()))
        names.push_back(name);
    }
    if (ec)
      return make_error(ErrorCode::kIo,
                        pose_dir.string() + ": cannot list the directory (" + ec.message() + ")");
    std::sort(names.begin(), names.end());
    for (std::size_t i = 0; i < names.size(); i += static_cast<std::size_t>(frame_interval)) {
      ++pose_files;
      Frame f;
      f.sequence = s;
      f.pose_file = (pose_dir / names[i]).string();
      MVPD_ASSIGN_OR_RETURN(Bodies bodies, read_bodies(f.pose_file, num_joints, root_joint));
      if (bodies.persons_mm.empty()) {
        ++self->without_people_;
        continue;
      }
      bool complete = true;
      for (std::size_t c = 0; c < cameras.size() && complete; ++c) {
        f.images.push_back((cam_dirs[c] / image_name(names[i], cameras[c])).string());
        complete = is_file(f.images.back());
      }
      if (!complete) {
        ++self->missing_images_;
        continue;
      }
      f.persons_mm = std::move(bodies.persons_mm);
      f.vis = std::move(bodies.vis);
      self->frames_.push_back(std::move(f));
    }
  }
  if (self->frames_.empty()) {
    std::string seqs;
    for (const auto& s : sequences) seqs += (seqs.empty() ? "" : ", ") + s;
    return make_error(ErrorCode::kInvalidInput,
                      root + ": no usable frame in " + seqs + " (" + std::to_string(pose_files) +
                          " pose files picked, " + std::to_string(self->without_people_) +
                          " without people, " + std::to_string(self->missing_images_) +
                          " missing an image)");
  }
  spdlog::info("panoptic: {} frames from {} pose files ({} without people, {} missing an image)",
               self->frames_.size(), pose_files, self->without_people_, self->missing_images_);
  return self;
}

const PanopticSamples::Frame& PanopticSamples::frame(std::int64_t index) const {
  const std::int64_t n = size();
  return frames_[static_cast<std::size_t>(((index % n) + n) % n)];
}

std::size_t PanopticSamples::sequence_of(std::int64_t index) const {
  return frame(index).sequence;
}

const std::string& PanopticSamples::pose_file(std::int64_t index) const {
  return frame(index).pose_file;
}

Result<TrainSample> PanopticSamples::sample(std::int64_t index) {
  const Frame& f = frame(index);
  TrainSample out;
  for (std::size_t c = 0; c < f.images.size(); ++c) {
    const std::string& path = f.images[c];
    cv::Mat img;
    auto bytes = read_input_file(path, inference::kImageInput);  // never a FIFO or device
    if (!bytes.ok()) return bytes.error();
    try {
      const cv::Mat raw(1, static_cast<int>(bytes->size()), CV_8UC1, bytes->data());
      img = cv::imdecode(raw, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
    } catch (const cv::Exception&) {
      img.release();
    }
    if (img.empty() || img.type() != CV_8UC3)
      return bad(path, "cannot read the image (missing, or not a decodable JPEG)");
    const calib::Camera& cam = cameras_[f.sequence][c];
    if (img.cols != cam.width || img.rows != cam.height)
      return bad(path, "the image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                           " but calibration_" + sequences_[f.sequence] + ".json gives camera " +
                           cam.name + " " + std::to_string(cam.width) + "x" +
                           std::to_string(cam.height));
    out.images.push_back(std::move(img));
  }
  out.persons_mm = f.persons_mm;
  out.vis = f.vis;
  return out;
}

}  // namespace mvpd::training
