#include "microgripper.h"

#include <cmath>
#include <numbers>
#include <string>

#include "mesh_builder.h"

namespace loupe::models {
namespace {

const Eigen::Vector3f kSleeveMetal{0.58f, 0.60f, 0.63f};
const Eigen::Vector3f kResin{0.80f, 0.55f, 0.22f};  // stereolithography resin
const Eigen::Vector3f kMarkerWhite{0.92f, 0.92f, 0.90f};

Datum point_datum(const std::string& name, const Eigen::Vector3d& p) {
  return Datum{name, Datum::Kind::kPoint, p, Eigen::Vector3d::Zero()};
}

}  // namespace

Model make_microgripper(const GripperDims& d) {
  const double r = d.sleeve_tip_radius;
  Mesh sleeve;
  {
    const auto circle = circle_points(r, d.sleeve_segments);
    const double z0 = d.sleeve_front - d.sleeve_length;
    const Chain back = add_loop(sleeve, circle, z0);
    const Chain front = add_loop(sleeve, circle, d.sleeve_front);
    add_wall(sleeve, back, front, true);
    add_cap(sleeve, back, {0, 0, z0}, false);
    add_cap(sleeve, front, {0, 0, d.sleeve_front}, true);
    sleeve.transform(z_to_y());
  }

  Mesh jaws;
  for (int k = 0; k < 3; ++k) {
    const double phi = std::numbers::pi / 2 + k * 2 * std::numbers::pi / 3;  // first jaw up
    const Eigen::Vector3d er(std::cos(phi), 0, std::sin(phi));
    const Eigen::Vector3d et(er.z(), 0, -er.x());  // Y x er: (er, et, Y) is right-handed
    Eigen::Vector3d corners[8];
    for (int c = 0; c < 8; ++c) {
      const bool tip = c & 4;
      const double rad = (c & 1) ? (tip ? d.jaw_outer_tip : d.jaw_outer_root)
                                 : (tip ? d.jaw_inner_tip : d.jaw_inner_root);
      const double half = (tip ? d.jaw_width_tip : d.jaw_width_root) / 2;
      corners[c] = rad * er + ((c & 2) ? half : -half) * et +
                   Eigen::Vector3d(0, tip ? 0.0 : d.jaw_root_y, 0);
    }
    add_hexahedron(jaws, corners);
  }

  const Eigen::Vector3d t_prime(0, -d.tip_offset, -r);
  const Eigen::Vector3d t1 = t_prime + Eigen::Vector3d(-d.marker_base / 2, 0, 0);
  const Eigen::Vector3d t3 = t_prime + Eigen::Vector3d(d.marker_base / 2, 0, 0);
  const Eigen::Vector3d t2 = t_prime + Eigen::Vector3d(0, d.marker_height, 0);
  Mesh marker;
  add_prism(marker, {t1.head<2>(), t3.head<2>(), t2.head<2>()}, -r - d.marker_thickness, -r);

  Model model;
  model.name = "microgripper";
  model.parts.push_back(to_part("sleeve", sleeve, kSleeveMetal));
  model.parts.push_back(to_part("jaws", jaws, kResin));
  model.parts.push_back(to_part("marker", marker, kMarkerWhite));
  model.datums.push_back(point_datum("T1", t1));
  model.datums.push_back(point_datum("T2", t2));
  model.datums.push_back(point_datum("T3", t3));
  model.datums.push_back(point_datum("T_prime", t_prime));
  model.datums.push_back(point_datum("tip", {0, 0, 0}));
  model.datums.push_back({"axis", Datum::Kind::kAxis, {0, 0, 0}, {0, 1, 0}});
  return model;
}

}  // namespace loupe::models
