#include "render/model.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace loupe {

const char* to_string(Datum::Kind kind) {
  switch (kind) {
    case Datum::Kind::kPoint: return "point";
    case Datum::Kind::kAxis: return "axis";
    case Datum::Kind::kSegment: return "segment";
  }
  return "?";
}

std::optional<Datum::Kind> datum_kind_from_string(const std::string& name) {
  if (name == "point") return Datum::Kind::kPoint;
  if (name == "axis") return Datum::Kind::kAxis;
  if (name == "segment") return Datum::Kind::kSegment;
  return std::nullopt;
}

std::size_t Model::triangle_count() const {
  std::size_t n = 0;
  for (const auto& p : parts) n += p.triangle_count();
  return n;
}

AlignedBox Model::bounds() const {
  const double inf = std::numeric_limits<double>::infinity();
  AlignedBox box{{inf, inf, inf}, {-inf, -inf, -inf}};
  bool any = false;
  for (const auto& part : parts) {
    for (const auto& p : part.positions) {
      box.min = box.min.cwiseMin(p.cast<double>());
      box.max = box.max.cwiseMax(p.cast<double>());
      any = true;
    }
  }
  if (!any) throw Error("model '" + name + "': has no vertices");
  return box;
}

const Datum* Model::find_datum(const std::string& datum_name) const {
  for (const auto& d : datums) {
    if (d.name == datum_name) return &d;
  }
  return nullptr;
}

const Datum& Model::datum(const std::string& datum_name) const {
  const Datum* d = find_datum(datum_name);
  if (d == nullptr) throw Error("model '" + name + "': no datum named '" + datum_name + "'");
  return *d;
}

const Part* Model::find_part(const std::string& part_name) const {
  for (const auto& p : parts) {
    if (p.name == part_name) return &p;
  }
  return nullptr;
}

void Model::validate() const {
  for (const auto& part : parts) {
    const std::string who = "model '" + name + "', part '" + part.name + "'";
    if (part.indices.size() % 3 != 0) throw Error(who + ": index count is not a multiple of 3");
    if (part.normals.size() != part.positions.size()) {
      throw Error(who + ": normals and positions differ in count");
    }
    for (auto i : part.indices) {
      if (i >= part.positions.size()) throw Error(who + ": index out of range");
    }
    for (const auto& p : part.positions) {
      if (!p.allFinite()) throw Error(who + ": non-finite vertex position");
    }
  }
}

void compute_normals(Part& part, double crease_angle_rad) {
  const std::size_t tri_count = part.indices.size() / 3;
  std::vector<Eigen::Vector3f> face_normal(tri_count);
  std::vector<float> face_area(tri_count);
  for (std::size_t t = 0; t < tri_count; ++t) {
    const auto& a = part.positions[part.indices[3 * t]];
    const auto& b = part.positions[part.indices[3 * t + 1]];
    const auto& c = part.positions[part.indices[3 * t + 2]];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    face_area[t] = n.norm();
    face_normal[t] = face_area[t] > 0 ? Eigen::Vector3f(n / face_area[t]) : Eigen::Vector3f::Zero();
  }
  // Faces around each original vertex.
  std::vector<std::vector<std::size_t>> faces_of(part.positions.size());
  for (std::size_t t = 0; t < tri_count; ++t) {
    for (int k = 0; k < 3; ++k) faces_of[part.indices[3 * t + k]].push_back(t);
  }
  const float cos_crease = static_cast<float>(std::cos(crease_angle_rad));
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;
  std::vector<std::uint32_t> indices(part.indices.size());
  for (std::size_t v = 0; v < part.positions.size(); ++v) {
    // Group the faces at v into smoothing groups: a face joins the first group whose seed normal
    // is within the crease angle. A face of no area has no normal and adds nothing to a sum: it
    // joins the first group, so that a vertex shared by thousands of them (a damaged file's
    // polygon, fanned out) costs one pass, not one group each and a pass over all groups per face.
    std::vector<std::size_t> group_seed;
    std::vector<Eigen::Vector3f> group_sum;
    std::vector<std::uint32_t> group_vertex;
    for (std::size_t t : faces_of[v]) {
      std::size_t g = 0;
      if (face_area[t] > 0 || group_seed.empty()) {
        for (; g < group_seed.size(); ++g) {
          if (face_normal[group_seed[g]].dot(face_normal[t]) >= cos_crease) break;
        }
      }
      if (g == group_seed.size()) {
        group_seed.push_back(t);
        group_sum.push_back(Eigen::Vector3f::Zero());
        group_vertex.push_back(static_cast<std::uint32_t>(positions.size()));
        positions.push_back(part.positions[v]);
        normals.push_back(Eigen::Vector3f::Zero());
      }
      group_sum[g] += face_normal[t] * face_area[t];
      for (int k = 0; k < 3; ++k) {
        if (part.indices[3 * t + k] == v) indices[3 * t + k] = group_vertex[g];
      }
    }
    for (std::size_t g = 0; g < group_seed.size(); ++g) {
      const float len = group_sum[g].norm();
      normals[group_vertex[g]] = len > 0 ? Eigen::Vector3f(group_sum[g] / len) : face_normal[group_seed[g]];
    }
  }
  part.positions = std::move(positions);
  part.normals = std::move(normals);
  part.indices = std::move(indices);
}

}  // namespace loupe
