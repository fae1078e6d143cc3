#pragma once
// The calibration wizard's target: paper 002's chessboard model (assets/models/chessboard.glb:
// 17 x 10 squares, a 16 x 9 grid of inner corners) scaled to the square a camera's field needs,
// the target poses the wizard suggests for Zhang's method within the camera's depth of field, and
// on the simulated bench the holder that places the target in front of a camera, where it is
// rendered and imaged like every part (never projected through the true camera).
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "calib/board_detection.h"
#include "core/camera.h"
#include "hw/bench_config.h"
#include "hw/simulated_bench.h"
#include "render/model.h"

namespace loupe::assembly {

struct CalibrationTarget {
  std::string name = "calibration_target";
  std::shared_ptr<const Model> model;  // scaled: one square is square_mm
  calib::BoardSpec spec;               // inner corners 16 x 9, square_mm, classic detector
  // The board frame of spec.object_points() in the model's frame: the model's inner corner
  // (1, 1, 0) squares is object point (0, 0, 0).
  Eigen::Isometry3d model_from_board = Eigen::Isometry3d::Identity();
  double width_mm() const { return 17.0 * spec.square_mm; }
  double height_mm() const { return 10.0 * spec.square_mm; }
};

// Loads the chessboard model and scales it to squares of `square_mm`. Throws loupe::Error naming
// the file when it cannot be read, or for square_mm <= 0.
CalibrationTarget chessboard_target(const std::filesystem::path& chessboard_glb, double square_mm);

// The square (mm) of a target that fills about `board_fraction` of the camera's image width at
// `distance_mm`, rounded to the nearest catalogue value (1, 2, 2.5, 5 times a power of ten).
double chessboard_square_for(const Camera& camera, double distance_mm, double board_fraction = 0.45);

// Where the camera is focused (mm along its axis) and how far the target may leave that plane
// while its corners stay sharp (CoC under max_coc_px), from the bench file's imaging section.
struct FocusRange {
  double focus_mm = 0.0;
  double half_depth_mm = 0.0;  // in-focus half depth either side of the focal plane
};
FocusRange camera_focus_range(const hw::BenchConfig& config, const Camera& nominal, double max_coc_px = 2.0);

struct TargetPoseOptions {
  int views = 12;
  double max_tilt_deg = 20.0;     // also bounded by the depth of field
  double margin_px = 40.0;        // the board's outside corners stay this far inside the image
};

// cam_from_model poses (the target model in the camera frame) the wizard suggests: the board
// spread over the image (a 3 x 3 grid, then the quarter points between its cells), tilted
// alternately about the camera's x and y axes as far as the depth of field lets its far corners
// stay sharp, and turned 12-24 deg in its plane (never square to the pixel rows). Throws
// loupe::Error when the board cannot fit the image at that distance.
std::vector<Eigen::Isometry3d> suggested_target_poses(const Camera& camera, const FocusRange& focus,
                                                      const CalibrationTarget& target,
                                                      const TargetPoseOptions& options = {});

// The operator's hand on the simulated bench: holds the target in front of a camera at a pose in
// that camera's frame (where the operator sees it, so through the camera as it really is).
class SimulatedTargetHolder {
 public:
  SimulatedTargetHolder(hw::SimulatedBench& bench, CalibrationTarget target);
  ~SimulatedTargetHolder();  // takes the target away
  void place(const std::string& camera, const Eigen::Isometry3d& cam_from_model);
  void remove();
  const CalibrationTarget& target() const { return target_; }

 private:
  hw::SimulatedBench& bench_;
  CalibrationTarget target_;
};

}  // namespace loupe::assembly
