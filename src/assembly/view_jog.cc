#include "assembly/view_jog.h"

#include <Eigen/Dense>

#include "core/error.h"

namespace loupe::assembly {

std::vector<std::pair<std::string, double>> stage_travel_for_view_direction(const hw::StageConfig& stage,
                                                                            const Camera& camera,
                                                                            const Eigen::Vector3d& direction_in_camera,
                                                                            double distance_mm) {
  std::vector<const hw::AxisConfig*> axes;
  for (const auto& a : stage.axes) {
    if (a.drive.kind == hw::AxisKind::kTranslation) axes.push_back(&a);
  }
  if (axes.empty()) throw Error("stage '" + stage.name + "' has no translation axes to jog in an image direction");
  if (!(direction_in_camera.norm() > 0)) throw Error("jog in the image: no direction given");
  // The wanted motion in the world.
  const Eigen::Vector3d want =
      distance_mm * (camera.cam_from_world.linear().transpose() * direction_in_camera.normalized());
  Eigen::MatrixXd d(3, static_cast<int>(axes.size()));
  for (std::size_t i = 0; i < axes.size(); ++i) d.col(static_cast<int>(i)) = axes[i]->direction.normalized();
  const Eigen::VectorXd travel = d.completeOrthogonalDecomposition().solve(want);
  const double lost = (d * travel - want).norm();
  if (lost > 0.2 * std::abs(distance_mm)) {
    throw Error("stage '" + stage.name + "' cannot move along that direction of camera '" + camera.name +
                "' (its axes reach only " + std::to_string(int(100 * (1 - lost / std::abs(distance_mm)))) + " % of it)");
  }
  std::vector<std::pair<std::string, double>> out;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    if (std::abs(travel(static_cast<int>(i))) > 1e-12) out.push_back({axes[i]->drive.name, travel(static_cast<int>(i))});
  }
  return out;
}

}  // namespace loupe::assembly
