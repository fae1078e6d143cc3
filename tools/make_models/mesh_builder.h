#pragma once
// Small toolkit for building closed triangle meshes of the parametric CAD models: rings of
// vertices, walls between rings, caps, zippers between two loops with different sampling, boxes.
// Everything is built in double precision and converted to a loupe::Part at the end.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "render/model.h"

namespace loupe::models {

using Index = std::uint32_t;
using Chain =
    std::vector<Index>;  // vertex indices along a polyline (or a loop, first not repeated)

// Triangles are counter-clockwise seen from outside the solid.
struct Mesh {
  std::vector<Eigen::Vector3d> positions;
  std::vector<Index> indices;

  Index add(const Eigen::Vector3d& p);
  void triangle(Index a, Index b, Index c);
  // Two triangles (a, b, c) and (a, c, d); a-b-c-d counter-clockwise seen from outside.
  void quad(Index a, Index b, Index c, Index d);
  // Appends other, mapped by transform.
  void append(const Mesh& other,
              const Eigen::Isometry3d& transform = Eigen::Isometry3d::Identity());
  void transform(const Eigen::Isometry3d& transform);
  std::size_t triangle_count() const { return indices.size() / 3; }
};

// Adds the 2D points at height z (in the XY plane) and returns their indices.
Chain add_loop(Mesh& mesh, const std::vector<Eigen::Vector2d>& points, double z);

// n points on a circle of radius r about the Z axis, counter-clockwise seen from +Z, the first at
// angle phase (rad).
std::vector<Eigen::Vector2d> circle_points(double radius, int n, double phase = 0.0);

// Side wall between two copies of a closed loop (same point count), bottom below top. The loop is
// counter-clockwise seen from +Z; outward = true makes the wall face away from the loop's inside
// (an outer surface), false towards it (a bore).
void add_wall(Mesh& mesh, const Chain& bottom, const Chain& top, bool outward);
// One wall quad for edge k -> k+1 of the loops (indices wrap).
void add_wall_segment(Mesh& mesh, const Chain& bottom, const Chain& top, std::size_t k,
                      bool outward);

// Fan from a new centre vertex over a closed loop that is star-shaped about it; facing_up: the
// cap's outside is +Z (the loop is counter-clockwise seen from +Z).
void add_cap(Mesh& mesh, const Chain& loop, const Eigen::Vector3d& centre, bool facing_up);

// Triangulates the planar strip between two open chains that start at a common "sync" pair
// (inner.front(), outer.front()) and end at one (inner.back(), outer.back()); both run
// counter-clockwise about the Z axis. Vertices are matched by their fraction of the chain's polar
// angle span, so the chains may be sampled differently. facing_up as in add_cap.
void zip_chains(Mesh& mesh, const Chain& inner, const Chain& outer, bool facing_up);

// A hexahedron from its 8 corners, corner index bits (1: +u, 2: +v, 4: +w) in a right-handed
// local frame (u, v, w), e.g. an axis-aligned box or a tapered bar.
void add_hexahedron(Mesh& mesh, const Eigen::Vector3d corners[8]);
void add_box(Mesh& mesh, const Eigen::Vector3d& min, const Eigen::Vector3d& max);

// A closed prism: a simple polygon (counter-clockwise seen from +Z, convex or star-shaped about its
// centroid) extruded from z0 to z1.
void add_prism(Mesh& mesh, const std::vector<Eigen::Vector2d>& polygon, double z0, double z1);

// Rotation taking a mesh built along +Z to one along +Y: (x, y, z) -> (x, z, -y).
Eigen::Isometry3d z_to_y();

// Drops unreferenced vertices, converts to float and computes creased normals.
Part to_part(const std::string& name, const Mesh& mesh, const Eigen::Vector3f& color,
             double crease_angle_deg = 30.0);

}  // namespace loupe::models
