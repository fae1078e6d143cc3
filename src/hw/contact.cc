#include "hw/contact.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace loupe::hw {
namespace {

Eigen::Vector3d datum_point(const SceneModel& sm, const std::string& name) {
  return sm.model->datum(name).point;
}

std::string um(double mm) {
  std::ostringstream s;
  s.precision(3);
  s << mm * 1000.0 << " um";
  return s.str();
}

std::optional<std::string> check(const PegInHoleRule& r, const Scene& scene) {
  const SceneModel& peg = scene.model(r.peg);
  const SceneModel& hole = scene.model(r.hole_part);
  const Eigen::Isometry3d hole_from_peg = hole.world_from_model.inverse() * peg.world_from_model;
  const Eigen::Vector3d tip = hole_from_peg * datum_point(peg, "tip");
  const Eigen::Vector3d back = hole_from_peg * datum_point(peg, "back");
  // Samples along the peg's axis; its rim adds the peg radius sideways.
  constexpr int kSamples = 48;
  for (int i = 0; i <= kSamples; ++i) {
    const Eigen::Vector3d p = back + (tip - back) * (static_cast<double>(i) / kSamples);
    if (p.y() < 0) continue;  // still in front of the end face
    const double off_axis = std::hypot(p.x(), p.z());
    if (off_axis - r.peg_radius_mm >= r.face_radius_mm) continue;  // beside the rod
    if (off_axis + r.peg_radius_mm > r.hole_radius_mm) {
      return "peg '" + r.peg + "' touches '" + r.hole_part + "': " + um(off_axis) +
             " off the hole axis at " + um(p.y()) + " depth (hole radius " + um(r.hole_radius_mm) +
             ", peg radius " + um(r.peg_radius_mm) + ")";
    }
    if (p.y() > r.hole_depth_mm) return "peg '" + r.peg + "' reached the bottom of the hole";
  }
  return std::nullopt;
}

std::optional<std::string> check(const LeversInGroovesRule& r, const Scene& scene) {
  const SceneModel& inner = scene.model(r.inner);
  const SceneModel& outer = scene.model(r.outer);
  const Eigen::Isometry3d outer_from_inner = outer.world_from_model.inverse() * inner.world_from_model;
  const double top = datum_point(outer, "top_centre").z();
  struct Groove {
    Eigen::Vector2d radial, lateral;
    double bottom, half_width;
  };
  std::vector<Groove> grooves;
  for (int g = 1; g <= 3; ++g) {
    const Datum& d = outer.model->datum("groove_" + std::to_string(g));
    const Eigen::Vector2d a = d.point.head<2>(), b = d.other.head<2>();
    const Eigen::Vector2d mid = 0.5 * (a + b);
    grooves.push_back({mid.normalized(), (b - a).normalized(), mid.norm(), 0.5 * (b - a).norm()});
  }
  auto inside_outer = [&](const Eigen::Vector3d& p) { return p.z() < top && p.z() > 0; };
  // The helix core must stay inside the bore.
  for (double z = 0; z <= r.lever_length_mm + 1e-9; z += r.lever_length_mm / 8) {
    const Eigen::Vector3d p = outer_from_inner * Eigen::Vector3d(0, 0, z);
    if (inside_outer(p) && p.head<2>().norm() + r.core_radius_mm > r.bore_radius_mm) {
      return "core of '" + r.inner + "' touches the bore of '" + r.outer + "'";
    }
  }
  for (int l = 1; l <= 3; ++l) {
    const Eigen::Vector3d P = datum_point(inner, "P" + std::to_string(l));
    const Eigen::Vector3d Q = datum_point(inner, "Q" + std::to_string(l));
    const Eigen::Vector2d mid = 0.5 * (P + Q).head<2>();
    const Eigen::Vector2d er = mid.normalized(), et = (P - Q).head<2>().normalized();
    const double half = 0.5 * (P - Q).head<2>().norm();
    // The lever's section outside the bore: its far corners and where its sides cross the wall.
    for (double radius : {mid.norm(), r.bore_radius_mm}) {
      for (double side : {-half, half}) {
        for (double z : {0.0, r.lever_length_mm}) {
          const Eigen::Vector2d xy = radius * er + side * et;
          const Eigen::Vector3d p = outer_from_inner * Eigen::Vector3d(xy.x(), xy.y(), z);
          if (!inside_outer(p) || p.head<2>().norm() < r.bore_radius_mm - 1e-9) continue;
          bool in_groove = false;
          for (const Groove& g : grooves) {
            const double along = p.head<2>().dot(g.radial), across = p.head<2>().dot(g.lateral);
            if (along > 0 && along <= g.bottom && std::abs(across) <= g.half_width) in_groove = true;
          }
          if (!in_groove) {
            return "lever " + std::to_string(l) + " of '" + r.inner + "' touches the wall of '" +
                   r.outer + "' at depth " + um(top - p.z());
          }
        }
      }
    }
  }
  return std::nullopt;
}

std::optional<std::string> check(const KeepOutRule& r, const Scene& scene) {
  const SceneModel& part = scene.model(r.part);
  const Eigen::Vector3d p_world = part.world_from_model * datum_point(part, r.datum);
  for (const std::string& name : r.obstacles) {
    const SceneModel& obstacle = scene.model(name);
    const AlignedBox box = obstacle.model->bounds();
    const Eigen::Vector3d p = obstacle.world_from_model.inverse() * p_world;
    const Eigen::Vector3d lo = box.min.array() - r.radius_mm, hi = box.max.array() + r.radius_mm;
    if ((p.array() > lo.array()).all() && (p.array() < hi.array()).all()) {
      return "'" + r.part + "' (" + r.datum + ") touches '" + name + "'";
    }
  }
  return std::nullopt;
}

}  // namespace

ContactRule contact_rule_from_json(const JsonNode& n, const Scene& scene) {
  const std::string type = n.at("type").as_string();
  auto model_name = [&](const std::string& key) { return scene_model_name(n.at(key), scene); };
  if (type == "peg_in_hole") {
    PegInHoleRule r;
    r.peg = model_name("peg");
    r.hole_part = model_name("hole_part");
    r.peg_radius_mm = n.get_double("peg_radius_mm", r.peg_radius_mm);
    r.hole_radius_mm = n.get_double("hole_radius_mm", r.hole_radius_mm);
    r.hole_depth_mm = n.get_double("hole_depth_mm", r.hole_depth_mm);
    r.face_radius_mm = n.get_double("face_radius_mm", r.face_radius_mm);
    if (!(r.hole_radius_mm > r.peg_radius_mm)) n.fail("hole_radius_mm must exceed peg_radius_mm");
    return r;
  }
  if (type == "levers_in_grooves") {
    LeversInGroovesRule r;
    r.inner = model_name("inner");
    r.outer = model_name("outer");
    r.bore_radius_mm = n.get_double("bore_radius_mm", r.bore_radius_mm);
    r.core_radius_mm = n.get_double("core_radius_mm", r.core_radius_mm);
    r.lever_length_mm = n.get_double("lever_length_mm", r.lever_length_mm);
    return r;
  }
  if (type == "keep_out") {
    KeepOutRule r;
    r.part = model_name("part");
    r.datum = n.at("datum").as_string();
    r.radius_mm = n.get_double("radius_mm", 0.0);
    for (const JsonNode& o : n.at("obstacles").items()) r.obstacles.push_back(scene_model_name(o, scene));
    return r;
  }
  n.at("type").fail("expected peg_in_hole, levers_in_grooves or keep_out");
}

std::optional<std::string> find_contact(const std::vector<ContactRule>& rules, const Scene& scene) {
  for (const ContactRule& rule : rules) {
    if (auto c = std::visit([&](const auto& r) { return check(r, scene); }, rule)) return c;
  }
  return std::nullopt;
}

double insertion_depth_mm(const PegInHoleRule& r, const Scene& scene) {
  const SceneModel& peg = scene.model(r.peg);
  const SceneModel& hole = scene.model(r.hole_part);
  return (hole.world_from_model.inverse() * peg.world_from_model * datum_point(peg, "tip")).y();
}

}  // namespace loupe::hw
