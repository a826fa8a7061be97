// The frame stage: what happens to one frame set's views, the same in the daemon's inference
// worker and in `mvpctl predict`. The model runs over the views (inference::Pipeline); while the
// views are alive the describer samples each person's appearance from them; the tracker is fed
// the persons (as a DetectionBatch read in place) at the frame set's capture time. The caller
// decides what the result becomes (a published PoseFrame, a row of the frames file).
//
// Thread context: one thread at a time (the worker thread, or a tool's main thread); owns its
// tracker and describer, borrows the pipeline (it must outlive the stage). Allocation: once its
// buffers have grown to the largest crowd seen, a frame set allocates nothing here (the result,
// descriptors and tracker input are reused).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "mvpd/appearance/describer.hpp"
#include "mvpd/base/result.hpp"
#include "mvpd/inference/pipeline.hpp"
#include "mvpd/tracking/tracker.hpp"

namespace mvpd::stage {

class FrameStage {
 public:
  // `tracker`: the persons are tracked (track()); nullopt: they are not. `describer`: each run's
  // persons are described from the views when their joint count is the describer's.
  FrameStage(inference::Pipeline& pipeline, std::optional<tracking::Tracker> tracker,
             std::optional<appearance::Describer> describer);

  // The model over `views` (one BGR image per camera in the rig's order; an empty Mat is an
  // absent view) keeping the persons with score > threshold, then their descriptors. Blocking
  // (the forward pass). Errors: the pipeline's (kCancelled, kResourceExhausted, kInvalidInput,
  // kInternal); after one there are no persons and no descriptors. The views are read only during
  // the call: the caller may release them when it returns.
  Status infer(const std::vector<cv::Mat>& views, double threshold);

  // Feeds the last infer()'s persons to the tracker at `stamp_ns` (the frame set's capture time;
  // the filters' time steps come from it). Returns the published tracks (valid until the next
  // track()), or nullptr when the persons are not tracked: no tracker, or a joint count other
  // than the tracker's. Never fails.
  const std::vector<tracking::TrackedPerson>* track(std::int64_t stamp_ns);

  // The last infer()'s persons (query order) and stage times.
  const inference::FrameResult& result() const { return result_; }
  const inference::PoseBatch& persons() const { return result_.persons; }
  // Whether the last infer() described its persons; then descriptor(p) is person p's
  // descriptor_dims() values (NaN: a bone no view saw), else nullptr.
  bool described() const { return described_; }
  const float* descriptor(int p) const {
    return described_ ? descriptors_.data() + static_cast<std::size_t>(p) * dims() : nullptr;
  }
  int descriptor_dims() const { return describer_ ? describer_->dims() : 0; }

  bool has_tracker() const { return tracker_.has_value(); }
  const tracking::Tracker& tracker() const { return *tracker_; }  // only with has_tracker()
  const inference::Pipeline& pipeline() const { return pipeline_; }

 private:
  std::size_t dims() const { return static_cast<std::size_t>(descriptor_dims()); }

  inference::Pipeline& pipeline_;
  std::optional<tracking::Tracker> tracker_;
  std::optional<appearance::Describer> describer_;
  inference::FrameResult result_;   // reused across frame sets
  std::vector<float> descriptors_;  // persons x dims, reused
  std::vector<float> scores_;       // the tracker's score input, reused
  bool described_ = false;
};

}  // namespace mvpd::stage
