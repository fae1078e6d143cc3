#include "mesh_builder.h"

#include <cmath>
#include <numbers>

namespace loupe::models {

Index Mesh::add(const Eigen::Vector3d& p) {
  positions.push_back(p);
  return static_cast<Index>(positions.size() - 1);
}

void Mesh::triangle(Index a, Index b, Index c) { indices.insert(indices.end(), {a, b, c}); }

void Mesh::quad(Index a, Index b, Index c, Index d) {
  triangle(a, b, c);
  triangle(a, c, d);
}

void Mesh::append(const Mesh& other, const Eigen::Isometry3d& transform) {
  const Index base = static_cast<Index>(positions.size());
  for (const auto& p : other.positions) positions.push_back(transform * p);
  for (Index i : other.indices) indices.push_back(base + i);
}

void Mesh::transform(const Eigen::Isometry3d& transform) {
  for (auto& p : positions) p = transform * p;
}

Chain add_loop(Mesh& mesh, const std::vector<Eigen::Vector2d>& points, double z) {
  Chain chain;
  chain.reserve(points.size());
  for (const auto& p : points) chain.push_back(mesh.add({p.x(), p.y(), z}));
  return chain;
}

std::vector<Eigen::Vector2d> circle_points(double radius, int n, double phase) {
  std::vector<Eigen::Vector2d> points;
  points.reserve(n);
  for (int k = 0; k < n; ++k) {
    const double a = phase + 2.0 * std::numbers::pi * k / n;
    points.emplace_back(radius * std::cos(a), radius * std::sin(a));
  }
  return points;
}

void add_wall_segment(Mesh& mesh, const Chain& bottom, const Chain& top, std::size_t k,
                      bool outward) {
  const std::size_t n = bottom.size();
  const std::size_t k1 = (k + 1) % n;
  if (outward) {
    mesh.quad(bottom[k], bottom[k1], top[k1], top[k]);
  } else {
    mesh.quad(bottom[k], top[k], top[k1], bottom[k1]);
  }
}

void add_wall(Mesh& mesh, const Chain& bottom, const Chain& top, bool outward) {
  for (std::size_t k = 0; k < bottom.size(); ++k) add_wall_segment(mesh, bottom, top, k, outward);
}

void add_cap(Mesh& mesh, const Chain& loop, const Eigen::Vector3d& centre, bool facing_up) {
  const Index c = mesh.add(centre);
  const std::size_t n = loop.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Index a = loop[k];
    const Index b = loop[(k + 1) % n];
    if (facing_up) {
      mesh.triangle(c, a, b);
    } else {
      mesh.triangle(c, b, a);
    }
  }
}

namespace {

// Fraction of the chain's (unwrapped) polar angle span reached at each vertex.
std::vector<double> angle_fractions(const Mesh& mesh, const Chain& chain) {
  std::vector<double> angle(chain.size(), 0.0);
  for (std::size_t k = 1; k < chain.size(); ++k) {
    const auto& p = mesh.positions[chain[k - 1]];
    const auto& q = mesh.positions[chain[k]];
    double d = std::atan2(q.y(), q.x()) - std::atan2(p.y(), p.x());
    while (d <= -std::numbers::pi) d += 2.0 * std::numbers::pi;
    while (d > std::numbers::pi) d -= 2.0 * std::numbers::pi;
    angle[k] = angle[k - 1] + d;
  }
  const double span = angle.back();
  for (auto& a : angle) a = span != 0.0 ? a / span : 0.0;
  return angle;
}

}  // namespace

void zip_chains(Mesh& mesh, const Chain& inner, const Chain& outer, bool facing_up) {
  const std::vector<double> ti = angle_fractions(mesh, inner);
  const std::vector<double> to = angle_fractions(mesh, outer);
  std::size_t i = 0;
  std::size_t o = 0;
  const auto emit = [&](Index a, Index b, Index c) {
    if (facing_up) {
      mesh.triangle(a, b, c);
    } else {
      mesh.triangle(a, c, b);
    }
  };
  while (i + 1 < inner.size() || o + 1 < outer.size()) {
    const bool advance_outer =
        i + 1 == inner.size() || (o + 1 < outer.size() && to[o + 1] <= ti[i + 1]);
    if (advance_outer) {
      emit(inner[i], outer[o], outer[o + 1]);
      ++o;
    } else {
      emit(inner[i], outer[o], inner[i + 1]);
      ++i;
    }
  }
}

void add_hexahedron(Mesh& mesh, const Eigen::Vector3d corners[8]) {
  Index c[8];
  for (int k = 0; k < 8; ++k) c[k] = mesh.add(corners[k]);
  mesh.quad(c[0], c[4], c[6], c[2]);  // -u
  mesh.quad(c[1], c[3], c[7], c[5]);  // +u
  mesh.quad(c[0], c[1], c[5], c[4]);  // -v
  mesh.quad(c[2], c[6], c[7], c[3]);  // +v
  mesh.quad(c[0], c[2], c[3], c[1]);  // -w
  mesh.quad(c[4], c[5], c[7], c[6]);  // +w
}

void add_box(Mesh& mesh, const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  Eigen::Vector3d corners[8];
  for (int k = 0; k < 8; ++k) {
    corners[k] = {(k & 1) ? max.x() : min.x(), (k & 2) ? max.y() : min.y(),
                  (k & 4) ? max.z() : min.z()};
  }
  add_hexahedron(mesh, corners);
}

void add_prism(Mesh& mesh, const std::vector<Eigen::Vector2d>& polygon, double z0, double z1) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : polygon) centroid += p;
  centroid /= static_cast<double>(polygon.size());
  const Chain bottom = add_loop(mesh, polygon, z0);
  const Chain top = add_loop(mesh, polygon, z1);
  add_wall(mesh, bottom, top, true);
  add_cap(mesh, bottom, {centroid.x(), centroid.y(), z0}, false);
  add_cap(mesh, top, {centroid.x(), centroid.y(), z1}, true);
}

Eigen::Isometry3d z_to_y() {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  return t;
}

Part to_part(const std::string& name, const Mesh& mesh, const Eigen::Vector3f& color,
             double crease_angle_deg) {
  Part part;
  part.name = name;
  part.color = color;
  std::vector<Index> remap(mesh.positions.size(), ~Index{0});
  for (Index i : mesh.indices) {
    if (remap[i] == ~Index{0}) {
      remap[i] = static_cast<Index>(part.positions.size());
      part.positions.push_back(mesh.positions[i].cast<float>());
    }
    part.indices.push_back(remap[i]);
  }
  compute_normals(part, crease_angle_deg * std::numbers::pi / 180.0);
  return part;
}

}  // namespace loupe::models
