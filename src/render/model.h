#pragma once
// The one in-memory model type: named parts (triangle meshes) and named datums, in millimetres,
// in model coordinates. Every loader produces it, the generator writes it, the renderer draws it.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace loupe {

struct Part {
  std::string name;
  std::vector<Eigen::Vector3f> positions;  // mm, model frame
  std::vector<Eigen::Vector3f> normals;    // unit, one per position (split vertices at creases)
  std::vector<std::uint32_t> indices;      // triangles, counter-clockwise seen from outside
  Eigen::Vector3f color{0.7f, 0.7f, 0.7f}; // linear RGB in [0, 1]

  std::size_t triangle_count() const { return indices.size() / 3; }
};

// A feature the procedures refer to by name: the hole centre and axis, block corners, lever
// corners P_r/Q_r, marker points T1-T3, ...
struct Datum {
  enum class Kind { kPoint, kAxis, kSegment };
  std::string name;
  Kind kind = Kind::kPoint;
  Eigen::Vector3d point{0, 0, 0};  // point; axis origin; segment start (mm)
  Eigen::Vector3d other{0, 0, 0};  // axis: unit direction; segment: end point (mm); point: unused
};

const char* to_string(Datum::Kind kind);
std::optional<Datum::Kind> datum_kind_from_string(const std::string& name);

struct AlignedBox {
  Eigen::Vector3d min{0, 0, 0};
  Eigen::Vector3d max{0, 0, 0};
};

struct Model {
  std::string name;
  std::vector<Part> parts;
  std::vector<Datum> datums;

  std::size_t triangle_count() const;
  AlignedBox bounds() const;  // over all part positions; throws if the model is empty
  // Throws loupe::Error naming the datum if it is missing.
  const Datum& datum(const std::string& name) const;
  const Datum* find_datum(const std::string& name) const;
  const Part* find_part(const std::string& name) const;
  // Checks indices in range, normals present and finite positions; throws naming the part.
  void validate() const;
};

// Replaces each part's normals by area-weighted vertex normals, splitting vertices whose adjacent
// faces bend by more than crease_angle_rad so that creases stay sharp.
void compute_normals(Part& part, double crease_angle_rad);

}  // namespace loupe
