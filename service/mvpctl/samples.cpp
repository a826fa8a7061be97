#include "samples.hpp"

namespace mvpd::cli {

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
  s->scene_ = std::make_shared<capture::SyntheticScene>(persons, scene_seed, first.fps);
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
    capture::SyntheticScene(persons, seed, scene_->fps()).poses(frame, out);
  } else {
    scene_->poses(index * stride_, out);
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
  for (const auto& p : people) {
    std::vector<std::array<float, 3>> joints;
    for (const auto& j : p.joints)
      joints.push_back(
          {static_cast<float>(j[0]), static_cast<float>(j[1]), static_cast<float>(j[2])});
    out.persons_mm.push_back(std::move(joints));
  }
  return out;
}

}  // namespace mvpd::cli
