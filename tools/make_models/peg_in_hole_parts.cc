#include "peg_in_hole_parts.h"

#include <string>

#include "mesh_builder.h"

namespace loupe::models {
namespace {

const Eigen::Vector3f kRodMetal{0.70f, 0.71f, 0.73f};
const Eigen::Vector3f kBlockDark{0.16f, 0.17f, 0.19f};
const Eigen::Vector3f kNiTi{0.55f, 0.55f, 0.52f};

Datum point_datum(const std::string& name, const Eigen::Vector3d& p) {
  return Datum{name, Datum::Kind::kPoint, p, Eigen::Vector3d::Zero()};
}

}  // namespace

Model make_mating_rod(const PegInHoleDims& d) {
  // Built along +Z (end face with the hole at z = 0, facing -Z), then turned onto +Y.
  Mesh mesh;
  const double ro = d.rod_diameter / 2;
  const double rh = d.hole_diameter / 2;
  const auto outer = circle_points(ro, d.rod_segments);
  const auto hole = circle_points(rh, d.hole_segments);
  const Chain o0 = add_loop(mesh, outer, 0.0);
  const Chain ol = add_loop(mesh, outer, d.rod_length);
  const Chain h0 = add_loop(mesh, hole, 0.0);
  const Chain hd = add_loop(mesh, hole, d.hole_depth);
  add_wall(mesh, o0, ol, true);
  add_wall(mesh, h0, hd, false);
  add_cap(mesh, ol, {0, 0, d.rod_length}, true);
  add_cap(mesh, hd, {0, 0, d.hole_depth}, false);  // hole bottom faces the entrance
  Chain hole_chain = h0, outer_chain = o0;
  hole_chain.push_back(h0.front());
  outer_chain.push_back(o0.front());
  zip_chains(mesh, hole_chain, outer_chain, false);
  mesh.transform(z_to_y());

  Model model;
  model.name = "mating_rod";
  model.parts.push_back(to_part("rod", mesh, kRodMetal));
  model.datums.push_back(point_datum("hole_centre", {0, 0, 0}));
  model.datums.push_back({"hole_axis", Datum::Kind::kAxis, {0, 0, 0}, {0, 1, 0}});
  model.datums.push_back({"rod_axis", Datum::Kind::kAxis, {0, 0, 0}, {0, 1, 0}});
  model.datums.push_back(point_datum("hole_bottom", {0, d.hole_depth, 0}));
  // The paper's two "horizontal points on the circular edge" of the end face.
  model.datums.push_back(point_datum("edge_point_1", {-ro, 0, 0}));
  model.datums.push_back(point_datum("edge_point_2", {ro, 0, 0}));
  model.datums.push_back(point_datum("centroid", {0, d.rod_length / 2, 0}));
  return model;
}

Model make_support_block(const PegInHoleDims& d) {
  const double x = d.block_width / 2;
  const double y0 = d.block_setback;
  const double y1 = y0 + d.block_length;
  const double z1 = -d.rod_diameter / 2;
  const double z0 = z1 - d.block_height;
  Mesh mesh;
  add_box(mesh, {-x, y0, z0}, {x, y1, z1});
  Model model;
  model.name = "support_block";
  model.parts.push_back(to_part("block", mesh, kBlockDark));
  // Seen by the eye-in-hand camera looking along +Y and 45 deg down: the top face (1-4,
  // counter-clockwise seen from above, starting front left) and the front face's bottom edge (5,
  // 6).
  model.datums.push_back(point_datum("corner_1", {-x, y0, z1}));
  model.datums.push_back(point_datum("corner_2", {x, y0, z1}));
  model.datums.push_back(point_datum("corner_3", {x, y1, z1}));
  model.datums.push_back(point_datum("corner_4", {-x, y1, z1}));
  model.datums.push_back(point_datum("corner_5", {-x, y0, z0}));
  model.datums.push_back(point_datum("corner_6", {x, y0, z0}));
  return model;
}

Model make_micropeg(const PegInHoleDims& d) {
  // Built along +Z with the tip at z = 0, then turned onto +Y.
  Mesh mesh;
  const auto circle = circle_points(d.peg_diameter / 2, d.peg_segments);
  const Chain back = add_loop(mesh, circle, -d.peg_length);
  const Chain tip = add_loop(mesh, circle, 0.0);
  add_wall(mesh, back, tip, true);
  add_cap(mesh, back, {0, 0, -d.peg_length}, false);
  add_cap(mesh, tip, {0, 0, 0}, true);
  mesh.transform(z_to_y());
  Model model;
  model.name = "micropeg";
  model.parts.push_back(to_part("peg", mesh, kNiTi));
  model.datums.push_back(point_datum("tip", {0, 0, 0}));
  model.datums.push_back({"axis", Datum::Kind::kAxis, {0, 0, 0}, {0, 1, 0}});
  model.datums.push_back(point_datum("back", {0, -d.peg_length, 0}));
  return model;
}

}  // namespace loupe::models
