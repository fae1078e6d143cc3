#include "tracking/gripper_tip.h"

namespace loupe::tracking {

Eigen::Vector3d marker_midpoint(const Eigen::Vector3d& t1_world, const Eigen::Vector3d& t3_world) {
  return 0.5 * (t1_world + t3_world);
}

Eigen::Vector3d gripper_tip_from_marker(const Eigen::Vector3d& t_prime_world,
                                        const GripperTipGeometry& geometry) {
  return t_prime_world +
         Eigen::Vector3d(0.0, geometry.axial_distance_mm, geometry.sleeve_radius_mm);
}

}  // namespace loupe::tracking
