#pragma once
// A camera's pose alone from line pairs, its intrinsics held (Zhang's), with a prior that keeps the
// pose near a start within a mounting tolerance.
//
// Gauss-Newton on eq (9)'s normal distances (px) of the image endpoints from the projected model
// lines, over a twist applied in the camera frame (numeric derivatives; 6 unknowns); one sigma of
// the prior weighs as 1 px of h. Why a prior: seen from 60 mm, paper 002's block front is nearly
// flat, and a shift across the view and a turn trade against each other (unregularised, 1.8 mm
// against 30 mrad, 2026-12-17), which would tilt every ray. Why the intrinsics held: the step-wise
// calibration estimates the focal lengths with the pose, and the same few, nearly coplanar edges
// let focal length trade against distance (6 % and 3.7 mm along the view, 2026-12-17).
#include <Eigen/Geometry>

#include "calib/line_pairs.h"
#include "core/pinhole_camera.h"

namespace loupe::calib {

struct PoseFromLinesResult {
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  double rms_px = 0.0;                   // of h over every endpoint
  std::vector<std::array<double, 2>> h_px;  // per pair and endpoint
};

// `pairs` in image pixels (distortion included); `start` is the prior's centre and the first
// guess. Throws loupe::Error for non-positive sigmas or fewer than 3 pairs.
PoseFromLinesResult refine_pose_from_lines(const LinePairSet& pairs, const PinholeIntrinsics& intrinsics,
                                           const Eigen::Isometry3d& start, double rotation_sigma_rad,
                                           double position_sigma_mm);

}  // namespace loupe::calib
