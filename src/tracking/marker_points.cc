#include "tracking/marker_points.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.h"

namespace loupe::tracking {
namespace {

// Closest point of triangle (a, b, c) to p, by the Voronoi regions of its vertices and edges.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double distance_to_part(const Part& part, const Eigen::Vector3d& p_model) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; t < part.triangle_count(); ++t) {
    auto v = [&](int k) { return part.positions[part.indices[3 * t + k]].cast<double>(); };
    best = std::min(best, (closest_point_on_triangle(p_model, v(0), v(1), v(2)) - p_model).norm());
  }
  return best;
}

std::string pixel_text(const Eigen::Vector2d& px) {
  return "(" + std::to_string(px.x()) + ", " + std::to_string(px.y()) + ")";
}

}  // namespace

void MarkerPointsOptions::check() const {
  if (marker_part.empty()) throw Error("marker points: marker_part must name a part");
  if (!(edge_tolerance_mm >= 0) || !std::isfinite(edge_tolerance_mm)) {
    throw Error("marker points: edge_tolerance_mm must be finite and >= 0");
  }
  if (!(face_angle_tolerance_deg >= 0 && face_angle_tolerance_deg < 90)) {
    throw Error("marker points: face_angle_tolerance_deg must be in [0, 90)");
  }
}

MarkerPoints recover_marker_points(const RayCaster& caster, int gripper_model, const Camera& camera,
                                   const std::array<Eigen::Vector2d, 3>& pixels,
                                   const MarkerPointsOptions& options) {
  options.check();
  const Model& model = caster.model(gripper_model);
  const std::string who = "marker points of model '" + caster.model_name(gripper_model) + "'";
  int marker = -1;
  for (std::size_t p = 0; p < model.parts.size(); ++p) {
    if (model.parts[p].name == options.marker_part) marker = static_cast<int>(p);
  }
  if (marker < 0) throw Error(who + ": no part named '" + options.marker_part + "'");
  const Part& marker_part = model.parts[static_cast<std::size_t>(marker)];

  // The marked face's plane, from the datums (model frame), then in the world.
  std::array<Eigen::Vector3d, 3> datum;
  for (int k = 0; k < 3; ++k) datum[k] = model.datum(options.datum_names[k]).point;
  const Eigen::Vector3d normal_raw = (datum[2] - datum[0]).cross(datum[1] - datum[0]);
  if (!(normal_raw.norm() > 1e-12)) throw Error(who + ": the datums T1, T2, T3 are collinear");
  const Eigen::Isometry3d& world_from_model = caster.world_from_model(gripper_model);
  const Eigen::Vector3d normal = world_from_model.linear() * normal_raw.normalized();
  const Eigen::Vector3d on_plane = world_from_model * datum[0];
  const double min_cos = std::cos(options.face_angle_tolerance_deg * std::numbers::pi / 180.0);

  MarkerPoints result;
  for (int k = 0; k < 3; ++k) {
    const std::string point_who = who + ": " + options.datum_names[k] + " at pixel " + pixel_text(pixels[k]);
    if (!pixels[k].allFinite()) throw Error(point_who + ": the pixel is not finite");
    const Ray ray = camera.unproject(pixels[k]);
    const RayHit hit = caster.cast_pixel(camera, pixels[k]);
    MarkerPoint& out = result.t[k];
    // A hit on the marked face itself (not the plate's sides or its other face).
    constexpr double kOnFaceMm = 1e-5;  // float vertices of a model a few cm across
    if (hit.hit && hit.model == gripper_model && hit.part == marker &&
        std::abs(hit.normal_world.dot(normal)) >= min_cos &&
        std::abs((hit.point_world - on_plane).dot(normal)) <= kOnFaceMm) {
      out.point_world = hit.point_world;
      out.source = MarkerPoint::Source::kRayCast;
      out.edge_distance_mm = 0;
      continue;
    }
    // The ray grazes the plate's edge: meet the plate's plane, if it passes close enough.
    const double denom = ray.direction.dot(normal);
    if (std::abs(denom) < 1e-9) throw Error(point_who + ": the ray runs parallel to the marker plate");
    const double t = (on_plane - ray.origin).dot(normal) / denom;
    const Eigen::Vector3d point = ray.origin + t * ray.direction;
    const double gap = distance_to_part(marker_part, world_from_model.inverse() * point);
    if (!(gap <= options.edge_tolerance_mm)) {
      throw Error(point_who + ": the ray misses the marker plate by " + std::to_string(gap * 1000.0) +
                  " um (tolerance " + std::to_string(options.edge_tolerance_mm * 1000.0) + " um)");
    }
    if (options.require_visible && hit.hit && hit.distance_mm < t - options.edge_tolerance_mm &&
        !(hit.model == gripper_model && hit.part == marker)) {
      throw Error(point_who + ": the marker is hidden there by " + caster.model_name(hit.model) + "/" +
                  caster.part_name(hit.model, hit.part) + " (" + std::to_string(t - hit.distance_mm) +
                  " mm in front of it)");
    }
    out.point_world = point;
    out.source = MarkerPoint::Source::kPlatePlane;
    out.edge_distance_mm = gap;
  }
  result.t_prime_world = marker_midpoint(result.t[0].point_world, result.t[2].point_world);
  result.tip_world = gripper_tip_from_marker(result.t_prime_world, options.tip_geometry);
  return result;
}

}  // namespace loupe::tracking
