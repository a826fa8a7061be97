// The inference entry point for the rest of mvpd (mvpctl infer/bench, the daemon's worker):
// raw frames of one synchronized frame set in, 3-D poses out. LibTorch stays behind this
// header (pimpl), so including it costs no torch compile time.
//
// Threading: a Pipeline may be created on any thread; run() must not be called concurrently on
// the same Pipeline (it reuses cached per-rig tensors); separate Pipelines are independent.
// run() blocks for the whole forward pass. Errors are returned, never thrown: kInvalidInput for
// bad frames (count, size, type), kResourceExhausted when host or device memory runs out (the
// Pipeline stays usable), kCancelled when `cancel` was set, kInternal for other LibTorch failures.
#pragma once

#include <opencv2/core/mat.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/inference/model/model_config.hpp"
#include "mvpd/inference/model/view_geometry.hpp"
#include "mvpd/inference/peak_triangulation.hpp"

namespace mvpd::inference {

struct PipelineOptions {
  std::string device = "cpu";  // "cpu", "cuda", "cuda:N"
  int threads = 0;             // CPU intra-op threads; 0 leaves LibTorch's setting
  bool half = false;           // CUDA only: run the backbone in float16
  // Run the backbone in bfloat16 (CUDA, or a CPU with AVX512_BF16; kInvalidInput elsewhere).
  // The decoder stays float32. Accuracy against float32: docs/performance.md.
  bool bf16 = false;
  // false: the official path (cv::warpAffine on the host, then upload). true: upload the raw
  // uint8 frame once and crop with tensor ops on the device (bit-identical, see preprocess.hpp).
  bool device_preprocess = false;
  // Borrowed; when set and true, run() gives up between stages (after preprocessing, after the
  // backbone) with kCancelled, so a shutdown need not wait for a whole forward pass.
  const std::atomic<bool>* cancel = nullptr;
  // After the network: each reported person's joints moved onto the point where the backbone's
  // heatmaps of several views agree (peak_triangulation.hpp). Off: the authors' poses. Needs a
  // checkpoint with the 2-D head (create() refuses one without).
  HeatmapRefinement refine;
  // Then the persons a higher-scored person already covers dropped (suppress_duplicates).
  DuplicateSuppression duplicates;
};

// The persons of one frame set in flat buffers that keep their capacity across runs (no heap
// allocation per person once the buffer has grown to the largest crowd seen). Person p is
// 0..size()-1 in query order. Not thread-safe; filled by Pipeline::run, read by the caller.
class PoseBatch {
 public:
  int size() const { return static_cast<int>(scores_.size()); }
  bool empty() const { return scores_.empty(); }
  int joints_per_person() const { return joints_; }  // J
  int query(int p) const { return queries_[p]; }     // instance index among the N queries
  float score(int p) const { return scores_[p]; }    // sigmoid of the grouped class logit
  // J joints as x, y, z (3 J floats), world millimetres.
  const float* joints_mm(int p) const { return joints_mm_.data() + std::size_t(p) * joints_ * 3; }
  float* mutable_joints_mm(int p) { return joints_mm_.data() + std::size_t(p) * joints_ * 3; }
  // J per-joint sigmoids of the class logit.
  const float* joint_scores(int p) const { return joint_scores_.data() + std::size_t(p) * joints_; }

  // Empties the batch for persons of `joints_per_person` joints, keeping the capacity.
  void clear(int joints_per_person) {
    joints_ = joints_per_person;
    queries_.clear();
    scores_.clear();
    joints_mm_.clear();
    joint_scores_.clear();
  }
  // Appends one person: `xyz` holds 3 J floats, `joint_scores` J floats.
  void add(int query, float score, const float* xyz, const float* joint_scores) {
    queries_.push_back(query);
    scores_.push_back(score);
    joints_mm_.insert(joints_mm_.end(), xyz, xyz + std::size_t(joints_) * 3);
    joint_scores_.insert(joint_scores_.end(), joint_scores, joint_scores + joints_);
  }
  // Keeps only the persons at `ascending` (strictly increasing indices), in place.
  void retain(const std::vector<int>& ascending) {
    std::size_t to = 0;
    const std::size_t J = static_cast<std::size_t>(joints_);
    for (int from : ascending) {
      const auto f = static_cast<std::size_t>(from);
      queries_[to] = queries_[f];
      scores_[to] = scores_[f];
      std::copy_n(joints_mm_.begin() + f * J * 3, J * 3, joints_mm_.begin() + to * J * 3);
      std::copy_n(joint_scores_.begin() + f * J, J, joint_scores_.begin() + to * J);
      ++to;
    }
    queries_.resize(to);
    scores_.resize(to);
    joints_mm_.resize(to * J * 3);
    joint_scores_.resize(to * J);
  }

 private:
  int joints_ = 0;
  std::vector<int> queries_;
  std::vector<float> scores_;
  std::vector<float> joints_mm_;     // size() x J x 3
  std::vector<float> joint_scores_;  // size() x J
};

// DuplicateSuppression (options.hpp) on `persons`, in place: in order of score (the higher
// first, the earlier query on ties) each person is kept unless it duplicates one already kept.
// The survivors stay in query order. `scratch` keeps its capacity between calls. Returns the
// number dropped. Pure, never blocks.
int suppress_duplicates(PoseBatch& persons, const DuplicateSuppression& options,
                        std::vector<int>& scratch);

struct LayerCandidates {
  std::vector<float> logits;                                // N values, before sigmoid
  std::vector<std::vector<std::array<float, 3>>> poses_mm;  // N x J x 3
};

struct StageTimes {
  double preprocess_ms = 0, backbone_ms = 0, decoder_ms = 0, postprocess_ms = 0, total_ms = 0;
};

struct FrameResult {
  PoseBatch persons;                    // score > threshold, query order
  std::vector<LayerCandidates> layers;  // every decoder layer, when requested (not refined)
  int refined_joints = 0;               // joints of `persons` the heatmap refinement moved
  int suppressed = 0;                   // persons the duplicate suppression dropped
  StageTimes timing;
};

class Pipeline {
 public:
  // Loads and validates the checkpoint against `config`, moves it to the device. `cameras` are
  // the views in model order (their count must equal DATASET.CAMERA_NUM).
  static Result<std::unique_ptr<Pipeline>> create(const ModelConfig& config,
                                                  const std::string& checkpoint_path,
                                                  std::vector<ViewCamera> cameras,
                                                  const PipelineOptions& options);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // frames: 8-bit BGR images as cv::imread returns them, in view order, each of its camera's
  // raw size; an empty cv::Mat is an absent view (a lost camera), masked out of the network
  // (MvPNetwork::decode), and at least one view must be present. threshold: keep persons with
  // score > threshold. Fills `out` (its buffers are
  // reused: a caller that keeps one FrameResult across frame sets allocates nothing per person).
  // On error `out` holds no persons.
  Status run(const std::vector<cv::Mat>& frames, double threshold, FrameResult& out,
             bool with_layers = false);
  // The same into a fresh FrameResult (tools that run once).
  Result<FrameResult> run(const std::vector<cv::Mat>& frames, double threshold,
                          bool with_layers = false);

  const ModelConfig& config() const;

 private:
  struct Impl;
  explicit Pipeline(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mvpd::inference
