// Synthetic cameras showing a ChArUco board (`source: {type: synthetic, scene: charuco, board:
// FILE, seed: N}`): the calibration tool's test input. A board is waved through the capture
// volume: every few frames (a key pose) it is either held close to a random camera (filling much
// of its image at a tilt of up to 50 degrees: views for its intrinsics) or placed somewhere in the
// capture volume turned toward two cameras that both see the spot (views that connect cameras),
// tilted by up to 30 degrees and rolled at random; between key poses it moves smoothly. So it shows
// partial views, oblique views, frames that only one camera sees, and motion between frames.
//
// With `floor_frames` K > 0 the board first lies flat on the floor for frames 0..K-1 (printed face
// up, centre at the world origin, columns along x: the rig's world as `mvpctl calib solve
// --origin board-on-floor` defines it), then is picked up and moves on to the first key pose.
//
// Each camera renders the board through its own (true) calibration, lens distortion included, by
// inverse mapping: every output pixel is undistorted to its viewing ray (once, when the camera
// opens), the ray is intersected with the board plane (a homography per frame) and the board
// image is sampled there (cv::remap from a mip level close to the projected scale, so that
// far boards do not alias). Then blur and sensor noise. Everything is a pure function of (board,
// seed, rig calibrations, frame index): the same pixels on every run.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/calibration/board.hpp"
#include "mvpd/calibration/camera.hpp"
#include "mvpd/capture/frame_pacer.hpp"
#include "mvpd/capture/source.hpp"
#include "mvpd/config/rig.hpp"

namespace mvpd::capture {

// The moving board shared by every camera of the rig that names the same board, seed and fps.
class CharucoScene {
 public:
  // `cameras`: the true calibrations of the cameras that show this scene (the board is placed
  // in front of them). `floor_frames`: frames that show the board lying on the floor first.
  // Errors: kInvalidInput when the board is invalid or there is no camera.
  static Result<std::shared_ptr<CharucoScene>> create(const calib::CharucoBoardSpec& board,
                                                      std::string board_path,
                                                      std::vector<calib::Camera> cameras,
                                                      std::uint64_t seed, double fps,
                                                      int floor_frames = 0);

  // The board pose at frame `index`: X_world = R * X_board + t (board frame: calib/board.hpp).
  // Pure; thread-safe.
  void pose(std::int64_t index, calib::Mat3& R, calib::Vec3& t) const;
  // Frames between key poses.
  static constexpr int kKeyInterval = 2;

  const calib::CharucoBoardSpec& board() const { return board_; }
  const std::string& board_path() const { return board_path_; }
  std::uint64_t seed() const { return seed_; }
  int floor_frames() const { return floor_frames_; }
  double fps() const { return fps_; }
  std::int64_t period_ns() const { return period_ns_; }
  // The CLOCK_MONOTONIC time of frame 0, fixed by the first camera that starts (as for the
  // people scene). Thread-safe.
  std::int64_t epoch_ns();

  // The printed board at `pixels_per_mm` levels (white paper margin of half a square around
  // the squares): level 0 is the finest; each next one is half the resolution.
  struct Level {
    int width = 0, height = 0;
    double pixels_per_mm = 0;  // level 0's / 2^level
    // Where a board point lands: (mm + margin) * pixels_per_mm - pixel_offset (pyrDown keeps
    // the even pixels of the finer level, so the centre of pixel i of level L is the centre of
    // pixel 2^L i of level 0).
    double pixel_offset = 0.5;
    std::vector<std::uint8_t> gray;
  };
  const std::vector<Level>& levels() const { return levels_; }
  double margin_mm() const { return 0.5 * board_.square_mm; }
  // The margin as printed (whole pixels of level 0), where the squares' origin lies in a level.
  double printed_margin_mm() const { return printed_margin_mm_; }

 private:
  CharucoScene() = default;
  struct Key {
    calib::Vec3 rotation;  // Rodrigues vector of the board -> world rotation
    calib::Vec3 t;
  };
  Key key(std::int64_t k) const;
  Key floor_key() const;  // the board on the floor (floor_frames)

  calib::CharucoBoardSpec board_;
  std::string board_path_;
  std::vector<calib::Camera> cameras_;
  std::uint64_t seed_ = 1;
  int floor_frames_ = 0;
  double fps_ = 30;
  std::int64_t period_ns_ = 0;
  std::vector<Level> levels_;
  double printed_margin_mm_ = 0;
  calib::Vec3 volume_centre_{};
  calib::Vec3 volume_half_{};
  std::mutex mutex_;
  std::int64_t epoch_ = -1;
};

class CharucoSource final : public Source {
 public:
  CharucoSource(std::string name, int camera_index, const config::CameraConfig& camera,
                std::shared_ptr<CharucoScene> scene);
  ~CharucoSource() override;

  // Renders frame `index` into `out` (geometry() size, bgr8 or gray8, packed rows). Valid after
  // open(); not thread-safe (it reuses the source's scratch maps): the camera thread only.
  void render(std::int64_t index, std::uint8_t* out);
  void interrupt() override;

 protected:
  Status do_open() override;
  Status do_start() override;
  Result<Frame> do_next(int timeout_ms) override;
  void do_stop() override;
  void do_close() override;

 private:
  config::CameraConfig camera_;
  calib::Camera calib_;  // scaled to the output size
  std::shared_ptr<CharucoScene> scene_;
  std::vector<float> rays_;  // per pixel: undistorted normalised (x, y)
  std::vector<std::uint8_t> background_;
  std::vector<float> map_x_, map_y_;
  std::vector<std::uint8_t> gray_;
  FramePacer pacer_;
};

}  // namespace mvpd::capture
