#include "mvpd/stage/frame_stage.hpp"

#include <utility>

namespace mvpd::stage {

// The tracker reads the pose batch's flat x, y, z floats as its Joint3 records in place.
static_assert(sizeof(tracking::Joint3) == 3 * sizeof(float) &&
                  alignof(tracking::Joint3) == alignof(float),
              "tracking::Joint3 must be three packed floats");

FrameStage::FrameStage(inference::Pipeline& pipeline, std::optional<tracking::Tracker> tracker,
                       std::optional<appearance::Describer> describer)
    : pipeline_(pipeline), tracker_(std::move(tracker)), describer_(std::move(describer)) {}

Status FrameStage::infer(const std::vector<cv::Mat>& views, double threshold) {
  described_ = false;
  MVPD_TRY(pipeline_.run(views, threshold, result_));
  const inference::PoseBatch& persons = result_.persons;
  // Sampled from the views now: the caller hands their buffers back once this returns.
  if (describer_ && persons.joints_per_person() == describer_->num_joints()) {
    const bool any = !persons.empty();
    describer_->describe(views, any ? persons.joints_mm(0) : nullptr,
                         any ? persons.joint_scores(0) : nullptr,
                         static_cast<std::size_t>(persons.size()), descriptors_);
    described_ = true;
  }
  return {};
}

const std::vector<tracking::TrackedPerson>* FrameStage::track(std::int64_t stamp_ns) {
  const inference::PoseBatch& persons = result_.persons;
  if (!tracker_ || persons.joints_per_person() != tracker_->options().num_joints) return nullptr;
  const std::size_t count = static_cast<std::size_t>(persons.size());
  // The batch's flat arrays are read in place; only the scores are gathered.
  scores_.resize(count);
  for (std::size_t p = 0; p < count; ++p) scores_[p] = persons.score(static_cast<int>(p));
  tracking::DetectionBatch batch;
  batch.persons = count;
  if (count > 0) {
    batch.scores = scores_.data();
    batch.joints_mm = reinterpret_cast<const tracking::Joint3*>(persons.joints_mm(0));
    batch.joint_confidence = persons.joint_scores(0);
    if (described_) {
      batch.appearance = descriptors_.data();
      batch.appearance_dims = dims();
    }
  }
  return &tracker_->update(batch, stamp_ns);
}

}  // namespace mvpd::stage
