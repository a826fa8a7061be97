#include "samples.hpp"

#include <opencv2/imgproc.hpp>

namespace mvpd::cli {
namespace {

// Ground-truth people as the trainer takes them (J joints, world mm, float).
void append_persons(const std::vector<capture::PersonPose>& people, training::TrainSample& out) {
  for (const auto& p : people) {
    std::vector<std::array<float, 3>> joints;
    for (const auto& j : p.joints)
      joints.push_back(
          {static_cast<float>(j[0]), static_cast<float>(j[1]), static_cast<float>(j[2])});
    out.persons_mm.push_back(std::move(joints));
  }
}

}  // namespace

Result<std::unique_ptr<SyntheticSamples>> SyntheticSamples::create(const config::RigConfig& rig,
                                                                   int persons,
                                                                   std::uint64_t scene_seed,
                                                                   std::int64_t stride,
                                                                   int random_max_persons) {
  auto s = std::unique_ptr<SyntheticSamples>(new SyntheticSamples());
  s->stride_ = stride;
  s->scene_seed_ = scene_seed;
  s->random_max_persons_ = random_max_persons;
  const auto& first = rig.cameras.front().source;
  // The rig's people style (scene: people | actors) for the rig's scene and the random ones.
  const capture::PeopleStyle style = first.synthetic() != nullptr
                                         ? capture::people_style(first.synthetic()->scene)
                                         : capture::PeopleStyle::kWalkers;
  s->scene_ = std::make_shared<capture::SyntheticScene>(persons, scene_seed, first.fps, style);
  int index = 0;
  for (const auto& cam : rig.cameras) {
    const int w = cam.source.width > 0 ? cam.source.width : cam.calibration.width;
    const int h = cam.source.height > 0 ? cam.source.height : cam.calibration.height;
    if (w != cam.calibration.width || h != cam.calibration.height)
      return make_error(ErrorCode::kInvalidInput,
                        rig.source_file + ": camera '" + cam.name +
                            "' renders at another size than it is calibrated for; training "
                            "needs them equal");
    auto src = std::make_unique<capture::SyntheticSource>(cam.name, index++, cam, s->scene_);
    MVPD_TRY(src->open());
    s->sizes_.push_back({w, h});
    s->sources_.push_back(std::move(src));
  }
  return s;
}

std::vector<capture::PersonPose> SyntheticSamples::poses(std::int64_t index) const {
  std::vector<capture::PersonPose> out;
  if (random_max_persons_ > 0) {
    // splitmix64 of (seed, index): independent draws per sample without a sequential state.
    std::uint64_t z = scene_seed_ * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(index);
    auto next = [&z] {
      std::uint64_t x = (z += 0x9E3779B97F4A7C15ULL);
      x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
      x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
      return x ^ (x >> 31);
    };
    const int persons =
        1 + static_cast<int>(next() % static_cast<std::uint64_t>(random_max_persons_));
    const std::uint64_t seed = next() >> 16;
    const auto frame = static_cast<std::int64_t>(next() % 1000000ULL);
    capture::SyntheticScene(persons, seed, scene_->fps(), scene_->style()).poses(frame, out);
  } else {
    scene_->poses(first_frame_ + index * stride_, out);
  }
  return out;
}

Result<training::TrainSample> SyntheticSamples::sample(std::int64_t index) {
  training::TrainSample out;
  const std::vector<capture::PersonPose> people = poses(index);
  for (std::size_t v = 0; v < sources_.size(); ++v) {
    cv::Mat img(sizes_[v].height, sizes_[v].width, CV_8UC3);
    sources_[v]->render_poses(people, img.data);
    out.images.push_back(img);
  }
  append_persons(people, out);
  return out;
}

Result<std::unique_ptr<RecordingSamples>> RecordingSamples::create(const std::string& dir,
                                                                   const config::RigConfig& rig) {
  auto s = std::unique_ptr<RecordingSamples>(new RecordingSamples());
  MVPD_ASSIGN_OR_RETURN(s->recording_, capture::Recording::open(dir));
  const capture::Recording& rec = s->recording_;
  if (rec.sets().empty())
    return make_error(ErrorCode::kInvalidInput, dir + ": the recording has no frame sets");
  bool any_gt = false;
  for (const auto& set : rec.sets()) any_gt = any_gt || !set.ground_truth.empty();
  if (!any_gt)
    return make_error(ErrorCode::kInvalidInput,
                      dir +
                          ": the recording carries no ground truth (only recordings of "
                          "synthetic rigs do)");
  for (const auto& cam : rig.cameras) {
    const int index = rec.camera_index(cam.name);
    if (index < 0)
      return make_error(ErrorCode::kInvalidInput, dir + ": the recording has no camera '" +
                                                      cam.name + "' of " + rig.source_file);
    const capture::RecordedCamera& rc = rec.cameras()[static_cast<std::size_t>(index)];
    if (rc.width != cam.calibration.width || rc.height != cam.calibration.height)
      return make_error(
          ErrorCode::kInvalidInput,
          dir + ": camera '" + cam.name + "' was recorded at " + std::to_string(rc.width) + "x" +
              std::to_string(rc.height) + " but " + rig.source_file + " calibrates it at " +
              std::to_string(cam.calibration.width) + "x" + std::to_string(cam.calibration.height));
    if (rc.format != capture::PixelFormat::kBgr8 && rc.format != capture::PixelFormat::kGray8)
      return make_error(ErrorCode::kInvalidInput,
                        dir + ": camera '" + cam.name + "' has pixel format " +
                            capture::to_string(rc.format) + " (expected bgr8 or gray8)");
    s->cameras_.push_back(index);
  }
  return s;
}

Result<std::vector<cv::Mat>> RecordingSamples::images(std::int64_t index) {
  if (index < 0 || index >= sets())
    return make_error(ErrorCode::kInvalidInput, recording_.dir() + ": no frame set " +
                                                    std::to_string(index) + " (the recording has " +
                                                    std::to_string(sets()) + ")");
  std::vector<cv::Mat> out;
  for (const int camera : cameras_) {
    const capture::RecordedCamera& rc = recording_.cameras()[static_cast<std::size_t>(camera)];
    // A fresh Mat per view: the caller may keep the images (training holds them per sample).
    if (rc.format == capture::PixelFormat::kGray8) {
      cv::Mat gray(rc.height, rc.width, CV_8UC1);
      MVPD_TRY(
          recording_.read_frame(camera, static_cast<std::size_t>(index), gray.data, gray.total()));
      cv::Mat bgr;
      cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
      out.push_back(bgr);
    } else {
      cv::Mat bgr(rc.height, rc.width, CV_8UC3);
      MVPD_TRY(recording_.read_frame(camera, static_cast<std::size_t>(index), bgr.data,
                                     bgr.total() * 3));
      out.push_back(bgr);
    }
  }
  return out;
}

const std::vector<capture::PersonPose>& RecordingSamples::poses(std::int64_t index) const {
  return recording_.sets()[static_cast<std::size_t>(index)].ground_truth;
}

Result<training::TrainSample> RecordingSamples::sample(std::int64_t index) {
  const std::int64_t set = ((index % sets()) + sets()) % sets();
  training::TrainSample out;
  MVPD_ASSIGN_OR_RETURN(out.images, images(set));
  append_persons(poses(set), out);
  return out;
}

}  // namespace mvpd::cli
