// Synthetic cameras showing a ChArUco board (`source: {type: synthetic, scene: charuco, board:
// FILE, seed: N}`): the calibration tool's test input, and the take a person should record. The
// board is waved through the capture volume from key pose to key pose (CharucoScene::kKeyInterval
// frames apart), in a fixed schedule that visits every pair of neighbouring cameras (cameras
// ordered by azimuth around the capture volume; the widest gap is not a pair when it exceeds
// 150 degrees):
//   - kCloseUpKeys close-ups of one camera of the pair (the board 35 % to 80 % of its image
//     width, tilted by up to 50 degrees: views for its intrinsics), then
//   - pair_keys() key poses (4 to 6, more for wider pairs) where both cameras of the pair see and
//     detect it: the board turned
//     toward the bisector of their directions (tilted by up to 20 degrees more), at a spot chosen
//     so that for both cameras the obliquity is at most kMaxObliquityDeg and a square spans at
//     least kMinSquarePx pixels along its foreshortened side and kMinFacingSquarePx face on (the
//     limits of calibration/solve's detector on this renderer, measured), the whole board inside
//     both images. Where no spot keeps both limits (cameras far apart for the board's size), the
//     spot that comes closest is taken.
// Between key poses the board moves smoothly, so there are partial, oblique and single-camera
// views and motion too.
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
//
// Streaming (CharucoSource::next) is lockstep and lossless: every camera of the scene delivers
// every frame 0, 1, 2, ... in order, and frame k is handed on only once every streaming camera of
// the scene has rendered it; the scene runs in real time while the cameras keep up and at the
// rendering's pace when they do not (timestamps stay epoch + k * period). So a recording of a
// synthetic rig holds the frames the scene defines, the same on every run, whatever the load.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <random>
#include <utility>
#include <vector>

#include "mvpd/base/result.hpp"
#include "mvpd/calibration/board.hpp"
#include "mvpd/calibration/camera.hpp"
#include "mvpd/capture/options/options.hpp"
#include "mvpd/capture/source.hpp"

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
  // The detector's limits the pair views keep to (see the file comment).
  static constexpr double kMaxObliquityDeg = 60;
  static constexpr double kMinSquarePx = 10.5;      // along its foreshortened side
  static constexpr double kMinFacingSquarePx = 14;  // face on
  // The neighbouring pairs the schedule visits (indices into the scene's cameras), and how many
  // key poses each visit holds the board where both see it.
  const std::vector<std::pair<int, int>>& pairs() const { return pairs_; }
  const std::vector<int>& pair_keys() const { return pair_keys_; }  // per pair
  static constexpr int kCloseUpKeys = 2;                            // close-up key poses per visit

  // Lockstep streaming (CharucoSource): a streaming camera joins (its first frame index is
  // returned), marks each frame it has rendered, waits until every joined camera has rendered a
  // frame before handing it on, and leaves when it stops. Thread-safe.
  int join(std::int64_t& first_index);
  void leave(int slot);
  void rendered(int slot, std::int64_t index);
  // Blocks until every joined camera has rendered `index` (true), or until `deadline_ns`
  // (CLOCK_MONOTONIC) or interrupt(slot) (false).
  bool wait_rendered(int slot, std::int64_t index, std::int64_t deadline_ns);
  // Blocks until `due_ns` (true), or until `deadline_ns` or interrupt(slot) (false).
  bool wait_until(int slot, std::int64_t due_ns, std::int64_t deadline_ns);
  void interrupt(int slot);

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
  Key close_up(std::mt19937_64& rng, int camera) const;
  Key pair_view(std::mt19937_64& rng, int a, int b) const;
  Key oriented(const calib::Vec3& centre, const calib::Vec3& normal, double roll) const;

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
  std::vector<std::pair<int, int>> pairs_;
  std::vector<int> pair_keys_;    // key poses per visit of each pair
  std::vector<int> visit_start_;  // each visit's first key within a cycle of the schedule
  int cycle_keys_ = 1;
  std::mutex mutex_;
  std::int64_t epoch_ = -1;
  // Lockstep: per slot the last frame rendered (kFree: no camera), and its interrupt flag.
  static constexpr std::int64_t kFree = -1000;
  std::mutex step_mutex_;
  std::condition_variable step_cv_;
  std::vector<std::int64_t> done_;
  std::vector<bool> interrupted_;
};

class CharucoSource final : public Source {
 public:
  CharucoSource(std::string name, int camera_index, const CameraOptions& camera,
                std::shared_ptr<CharucoScene> scene);
  ~CharucoSource() override;

  // Renders frame `index` into `out` (geometry() size, bgr8 or gray8, packed rows). Valid after
  // open(); not thread-safe (it reuses the source's scratch maps): the camera thread only.
  // (next() renders every frame in order, in lockstep with the scene's other cameras; never
  // skips one.)
  void render(std::int64_t index, std::uint8_t* out);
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
  std::shared_ptr<CharucoScene> scene_;
  std::vector<float> rays_;  // per pixel: undistorted normalised (x, y)
  std::vector<std::uint8_t> background_;
  std::vector<float> map_x_, map_y_;
  std::vector<std::uint8_t> gray_;
  int slot_ = -1;                // in the scene's lockstep while streaming
  std::int64_t next_index_ = 0;  // the next frame to deliver
  Frame pending_;                // rendered, waiting for the other cameras
  bool have_pending_ = false;
};

}  // namespace mvpd::capture
