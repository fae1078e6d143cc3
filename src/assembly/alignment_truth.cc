#include "assembly/alignment_truth.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/units.h"

namespace loupe::assembly {

double AlignmentError::orientation_error_deg() const { return rad_to_deg(rotation_rad.cwiseAbs().maxCoeff()); }
double AlignmentError::position_error_um() const { return 1000.0 * lateral_mm.cwiseAbs().maxCoeff(); }
double AlignmentError::lateral_distance_um() const { return 1000.0 * lateral_mm.norm(); }

AlignmentError alignment_error(const Scene& scene, const AlignmentTruthOptions& options) {
  if (!scene.has_model(options.model_a)) throw Error("alignment truth: the scene has no model '" + options.model_a + "'");
  if (!scene.has_model(options.model_b)) throw Error("alignment truth: the scene has no model '" + options.model_b + "'");
  const SceneModel& a = scene.model(options.model_a);
  const SceneModel& b = scene.model(options.model_b);
  double top_z = options.a_top_z_mm;
  if (a.model) {
    if (const Datum* d = a.model->find_datum("top_centre")) top_z = d->point.z();
  }
  const Eigen::Isometry3d a_from_b = a.world_from_model.inverse() * b.world_from_model;
  AlignmentError e;
  const Eigen::AngleAxisd aa(a_from_b.linear());
  e.rotation_rad = aa.angle() * aa.axis();
  const Eigen::Vector3d tip = a_from_b.translation();
  const Eigen::Vector3d axis = a_from_b.linear().col(2);
  if (std::abs(axis.z()) < 0.5) throw Error("alignment truth: B's axis is more than 60 deg off A's");
  const double t = (top_z - tip.z()) / axis.z();
  const Eigen::Vector3d at_top = tip + t * axis;
  e.lateral_mm = at_top.head<2>();
  e.gap_mm = tip.z() - top_z;
  return e;
}

nlohmann::json to_json(const AlignmentError& e) {
  nlohmann::json j;
  j["errors"] = {{"dtheta_x_deg", rad_to_deg(e.rotation_rad.x())},
                 {"dtheta_y_deg", rad_to_deg(e.rotation_rad.y())},
                 {"dtheta_z_deg", rad_to_deg(e.rotation_rad.z())},
                 {"dx_um", 1000.0 * e.lateral_mm.x()},
                 {"dy_um", 1000.0 * e.lateral_mm.y()}};
  j["gap_um"] = 1000.0 * e.gap_mm;
  j["orientation_error_deg"] = e.orientation_error_deg();
  j["position_error_um"] = e.position_error_um();
  j["lateral_distance_um"] = e.lateral_distance_um();
  return j;
}

}  // namespace loupe::assembly
