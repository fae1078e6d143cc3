#pragma once
// The true alignment error of paper 000's components, from the simulated world's truth
// (SimulatedWorld::true_scene(): world_from_model of A and B as they really are), as the paper
// defines alignment (§II.B, §V.C): B's axis and levers on A's axis and grooves. Both models share
// one frame convention (assets/models/README.md: +Z the component axis, lever/groove r at
// (r - 1) x 120 deg from +X), so aligned means A_from_B = a pure translation along A's Z.
//   orientation: the rotation vector of A_from_B's rotation, about A's X, Y, Z (small angles);
//   position: where B's axis crosses A's top-face plane, in A's frame (x, y: lateral error), and
//   B's tip height above that plane (gap; what the insertion closes, not an alignment error).
// For tests, reports and Monte-Carlo statistics only: procedures never see it.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

#include "render/scene.h"

namespace loupe::assembly {

struct AlignmentTruthOptions {
  std::string model_a = "A", model_b = "B";
  // A's top face (model z); from A's `top_centre` datum when the model has one.
  double a_top_z_mm = 30.0;
};

struct AlignmentError {
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();  // about A's X, Y, Z
  Eigen::Vector2d lateral_mm = Eigen::Vector2d::Zero();    // B's axis at A's top plane, A's x, y
  double gap_mm = 0.0;                                     // B's tip above A's top (negative: inserted)

  // max(|about X|, |about Y|, |about Z|) in degrees: the paper's "below 0.1 deg about each axis".
  double orientation_error_deg() const;
  // max(|x|, |y|) in um: the paper's per-axis position error.
  double position_error_um() const;
  // |(x, y)| in um.
  double lateral_distance_um() const;
};

// Throws loupe::Error naming a model the scene has not got.
AlignmentError alignment_error(const Scene& true_scene, const AlignmentTruthOptions& options = {});

// {"errors": {"dtheta_x_deg", "dtheta_y_deg", "dtheta_z_deg", "dx_um", "dy_um"}, "gap_um",
//  "orientation_error_deg", "position_error_um", "lateral_distance_um"}: the names the session's
// estimate records use, so reports plot the truth beside the estimates.
nlohmann::json to_json(const AlignmentError& error);

}  // namespace loupe::assembly
