// Synthetic cameras (`source: synthetic`): procedurally walking people rendered into each
// calibrated camera of the rig, with the ground-truth 3D joints of every frame.
//
// People are capsule bodies on the 15 Panoptic joints, in this order (mm, rig world frame, z up):
//   0 neck, 1 nose, 2 mid-hip, 3 l-shoulder, 4 l-elbow, 5 l-wrist, 6 l-hip, 7 l-knee, 8 l-ankle,
//   9 r-shoulder, 10 r-elbow, 11 r-wrist, 12 r-hip, 13 r-knee, 14 r-ankle.
// Each walks a circle of its own around the capture volume (so it keeps turning), swinging arms
// and legs; the circles overlap, so people pass in front of each other (painter's order occludes).
// In the actors' style (PeopleStyle::kActors, rig `scene: actors`), on top of walking, every few
// seconds a person raises its arms, waves, reaches forward, holds its
// arms out, crouches or bends forward, blending in and out of the walk. Bodies differ in size
// (0.85-1.15), proportions and girth. Limbs are coloured by side and segment (the same on every
// person) with light caps on elbows and knees, hands, shoes and a face marker, so joints can be
// told apart in the images; shirts, trousers and skin differ between people.
// Everything is a pure function of (seed, person count, frame index): the same rig renders the
// same pixels on every run and machine (integer OpenCV rasterisation, no random state).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "mvpd/capture/frame_pacer.hpp"
#include "mvpd/capture/options/options.hpp"
#include "mvpd/capture/source.hpp"

namespace mvpd::capture {

// How the people of a scene look and move (rig `scene:`).
//   kWalkers (`people`): walkers of one colour each, shaded per limb (what the shipped demo
//     model, config/examples/models/demo-r18-5view.pth, was trained on).
//   kActors (`actors`): limbs coloured by side and segment, joint caps, hands, shoes and a face
//     marker, varied sizes and proportions, and actions beyond walking (see above).
enum class PeopleStyle { kWalkers, kActors };

// The people style of a rig's `scene:` (kWalkers for everything but `actors`).
inline PeopleStyle people_style(SyntheticSceneKind scene) {
  return scene == SyntheticSceneKind::kActors ? PeopleStyle::kActors : PeopleStyle::kWalkers;
}

class SyntheticScene {
 public:
  // `shared_clock`: frame indices follow a grid on CLOCK_REALTIME (frame k is due when the
  // real time is a multiple of the period, k counted modulo 2^20 frames), so that the scenes of
  // separate processes, and of hosts whose clocks agree, show the same frame at the same
  // instant: the capture nodes of a rig split across hosts (service.role: capture). Otherwise
  // frame 0 is one period after the first camera starts.
  SyntheticScene(int persons, std::uint64_t seed, double fps,
                 PeopleStyle style = PeopleStyle::kWalkers, bool shared_clock = false);

  // Joints of every person at frame `index` (time index / fps). Pure; thread-safe.
  void poses(std::int64_t index, std::vector<PersonPose>& out) const;
  int persons() const { return static_cast<int>(people_.size()); }
  double fps() const { return fps_; }
  std::uint64_t seed() const { return seed_; }
  PeopleStyle style() const { return style_; }
  std::int64_t period_ns() const { return period_ns_; }
  // The CLOCK_MONOTONIC time of frame 0, fixed by the first camera that starts, so that all
  // cameras of the rig sharing the scene show frame k at the same instant. Thread-safe.
  std::int64_t epoch_ns();

 private:
  struct Person {
    double cx, cy, radius, speed, phase, direction;
    double scale, arm_scale, leg_scale, width, girth;  // body size and proportions
    double action_period, action_phase;                // s, cycles
    std::uint64_t action_key;                          // draws the action of each cycle
    int shirt, trousers, skin;                         // appearance (palette indices)
  };
  std::vector<Person> people_;
  PeopleStyle style_;
  std::uint64_t seed_;
  double fps_;
  std::int64_t period_ns_;
  bool shared_clock_ = false;
  std::mutex mutex_;
  bool epoch_set_ = false;
  std::int64_t epoch_ = 0;  // may be negative with shared_clock
};

class SyntheticSource final : public Source {
 public:
  // `scene` is shared by every synthetic camera of the rig with the same seed/persons/fps.
  SyntheticSource(std::string name, int camera_index, const CameraOptions& camera,
                  std::shared_ptr<SyntheticScene> scene);
  ~SyntheticSource() override;

  // Renders frame `index` into `out` (geometry().width x height, bgr8 or gray8, packed rows).
  // Pure apart from `out`; valid after open(). Thread-safe.
  void render(std::int64_t index, std::uint8_t* out) const;
  // Renders the given people instead of the scene's (training draws scenes of its own per
  // sample). Same output and guarantees as render().
  void render_poses(const std::vector<PersonPose>& poses, std::uint8_t* out) const;
  void interrupt() override;

 protected:
  Status do_open() override;
  Status do_start() override;
  Result<Frame> do_next(int timeout_ms) override;
  void do_stop() override;
  void do_close() override;

 private:
  CameraOptions camera_;
  calib::Camera calib_;  // scaled to the output size
  std::shared_ptr<SyntheticScene> scene_;
  std::vector<std::uint8_t> background_;  // BGR
  FramePacer pacer_;
};

}  // namespace mvpd::capture
