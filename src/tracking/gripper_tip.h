#pragma once
// The gripper tip from the triangular plate marker (paper 002, §V.A): T' lies midway between the
// plate's corners T1 and T3; the tip is T' + (0, delta, r) in the world frame, delta being the
// axial distance from T' to the tip along the gripper (world +Y) and r the sleeve tip's radius
// (world +Z), ignoring the plate's thickness.
#include <Eigen/Core>

namespace loupe::tracking {

struct GripperTipGeometry {
  double axial_distance_mm = 3.6;  // delta
  double sleeve_radius_mm = 1.0;   // r
};

// T' from the marker's corners in world coordinates (T2, the apex, does not enter).
Eigen::Vector3d marker_midpoint(const Eigen::Vector3d& t1_world, const Eigen::Vector3d& t3_world);

// The tip from T' (world, mm).
Eigen::Vector3d gripper_tip_from_marker(const Eigen::Vector3d& t_prime_world,
                                        const GripperTipGeometry& geometry = {});

}  // namespace loupe::tracking
