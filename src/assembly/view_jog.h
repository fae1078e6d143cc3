#pragma once
// The keyboard jog of the workstation moves "what I see to the right" in a chosen camera's image:
// a direction in the camera's frame (x right, y down, z along the optical axis, away from the
// camera) becomes one move of a stage's translation axes, from the bench file's axis directions
// and the camera's pose (calibrated where the calibration set has it, else nominal).
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "hw/bench_config.h"

namespace loupe::assembly {

// Per axis of `stage`, the travel (mm) that moves the stage's load by `distance_mm` along
// `direction_in_camera` as `camera` sees it: the least-squares solution over the stage's
// translation axes. Throws loupe::Error when the stage has no translation axes or cannot move
// that way (more than a fifth of the motion would be lost), naming the stage and the camera.
std::vector<std::pair<std::string, double>> stage_travel_for_view_direction(const hw::StageConfig& stage,
                                                                            const Camera& camera,
                                                                            const Eigen::Vector3d& direction_in_camera,
                                                                            double distance_mm);

}  // namespace loupe::assembly
