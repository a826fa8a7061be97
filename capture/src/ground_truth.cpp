#include "mvpd/capture/ground_truth.hpp"

#include "mvpd/capture/recording.hpp"
#include "mvpd/capture/synthetic.hpp"

namespace mvpd::capture {
namespace {

class SceneGroundTruth final : public GroundTruthSource {
 public:
  explicit SceneGroundTruth(std::shared_ptr<const SyntheticScene> scene)
      : scene_(std::move(scene)) {}
  bool poses(std::int64_t index, std::vector<PersonPose>& out) const override {
    out.clear();
    if (index < 0) return false;
    scene_->poses(index, out);
    return true;
  }

 private:
  std::shared_ptr<const SyntheticScene> scene_;
};

class RecordedGroundTruth final : public GroundTruthSource {
 public:
  explicit RecordedGroundTruth(std::vector<std::vector<PersonPose>> sets)
      : sets_(std::move(sets)) {}
  bool poses(std::int64_t index, std::vector<PersonPose>& out) const override {
    out.clear();
    if (index < 0 || static_cast<std::size_t>(index) >= sets_.size()) return false;
    out = sets_[static_cast<std::size_t>(index)];
    return true;
  }

 private:
  std::vector<std::vector<PersonPose>> sets_;  // per recorded set
};

}  // namespace

std::unique_ptr<GroundTruthSource> scene_ground_truth(std::shared_ptr<const SyntheticScene> scene) {
  return std::make_unique<SceneGroundTruth>(std::move(scene));
}

std::unique_ptr<GroundTruthSource> recorded_ground_truth(const Recording& recording) {
  std::vector<std::vector<PersonPose>> sets;
  sets.reserve(recording.sets().size());
  for (const auto& s : recording.sets()) sets.push_back(s.ground_truth);
  return std::make_unique<RecordedGroundTruth>(std::move(sets));
}

Result<std::unique_ptr<GroundTruthSource>> make_ground_truth(const RigOptions& rig) {
  std::unique_ptr<GroundTruthSource> none;
  if (rig.cameras.empty()) return none;
  const SourceOptions& first = rig.cameras.front().source;
  if (const auto* y = first.synthetic()) {
    for (const auto& c : rig.cameras) {
      const auto* s = c.source.synthetic();
      // Cameras of different scenes see different people: no one ground truth.
      // A board scene shows nobody: no ground truth of persons. Walkers and actors have one.
      if (s == nullptr || s->scene == SyntheticSceneKind::kCharuco || s->scene != y->scene ||
          s->persons != y->persons || s->seed != y->seed || c.source.fps != first.fps) {
        return none;
      }
    }
    return scene_ground_truth(
        std::make_shared<SyntheticScene>(y->persons, y->seed, first.fps, people_style(y->scene)));
  }
  if (const auto* r = first.replay()) {
    for (const auto& c : rig.cameras) {
      const auto* s = c.source.replay();
      if (s == nullptr || s->path != r->path) return none;
    }
    MVPD_ASSIGN_OR_RETURN(Recording rec, Recording::open(r->path));
    if (rec.sets().empty() || rec.sets().front().ground_truth.empty()) return none;
    return recorded_ground_truth(rec);
  }
  return none;
}

}  // namespace mvpd::capture
