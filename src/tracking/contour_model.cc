// Contour candidates of a model: see contour_model.h.
#include "tracking/contour_model.h"

#include <cmath>
#include <map>
#include <numbers>
#include <tuple>

#include "core/error.h"

namespace loupe::tracking {
namespace {

bool shows(bool crease, bool f1, bool f2) { return crease ? (f1 || f2) : (f1 != f2); }

}  // namespace

void ContourModelOptions::check() const {
  auto bad = [](const std::string& w) { throw Error("contour model options: " + w); };
  if (!(crease_angle_deg > 0 && crease_angle_deg < 180)) bad("crease_angle_deg must be in (0, 180)");
  if (!(coplanar_angle_deg >= 0 && coplanar_angle_deg < crease_angle_deg))
    bad("coplanar_angle_deg must be in [0, crease_angle_deg)");
  if (!(sample_spacing_mm > 0)) bad("sample_spacing_mm must be > 0");
  if (max_samples_per_edge < 1) bad("max_samples_per_edge must be >= 1");
}

ContourModel ContourModel::build(const Model& model, const ContourModelOptions& o) {
  o.check();
  ContourModel cm;
  cm.model_name_ = model.name;
  const double crease_cos = std::cos(o.crease_angle_deg * std::numbers::pi / 180.0);
  const double coplanar_cos = std::cos(o.coplanar_angle_deg * std::numbers::pi / 180.0);
  for (const Part& part : model.parts) {
    // Weld vertices by position on a 1 nm grid (the models split them at creases, and a
    // cylinder's closing seam repeats its first vertex with round-off: sin(2 pi) != 0).
    std::map<std::tuple<long long, long long, long long>, int> index_of;
    std::vector<Eigen::Vector3d> welded;
    std::vector<int> remap(part.positions.size());
    for (std::size_t i = 0; i < part.positions.size(); ++i) {
      const auto& p = part.positions[i];
      auto [it, added] = index_of.try_emplace(
          {std::llround(p.x() * 1e6), std::llround(p.y() * 1e6), std::llround(p.z() * 1e6)},
          static_cast<int>(welded.size()));
      if (added) welded.push_back(p.cast<double>());
      remap[i] = it->second;
    }
    struct EdgeFaces {
      std::vector<Eigen::Vector3d> normals;
    };
    std::map<std::pair<int, int>, EdgeFaces> edge_faces;
    for (std::size_t t = 0; t + 2 < part.indices.size(); t += 3) {
      const int v[3] = {remap[part.indices[t]], remap[part.indices[t + 1]], remap[part.indices[t + 2]]};
      const Eigen::Vector3d n = (welded[static_cast<std::size_t>(v[1])] - welded[static_cast<std::size_t>(v[0])])
                                    .cross(welded[static_cast<std::size_t>(v[2])] - welded[static_cast<std::size_t>(v[0])]);
      if (n.norm() < 1e-15) continue;  // degenerate triangle
      for (int e = 0; e < 3; ++e) {
        const int a = v[e], b = v[(e + 1) % 3];
        if (a == b) continue;
        edge_faces[{std::min(a, b), std::max(a, b)}].normals.push_back(n.normalized());
      }
    }
    for (const auto& [key, faces] : edge_faces) {
      if (faces.normals.size() != 2) continue;  // open boundary or a seam of several shells
      const double c = faces.normals[0].dot(faces.normals[1]);
      if (c > coplanar_cos) continue;
      ContourEdge edge;
      edge.a = welded[static_cast<std::size_t>(key.first)];
      edge.b = welded[static_cast<std::size_t>(key.second)];
      edge.normal_1 = faces.normals[0];
      edge.normal_2 = faces.normals[1];
      edge.crease = c < crease_cos;
      const double length = (edge.b - edge.a).norm();
      const int n = std::clamp(static_cast<int>(std::ceil(length / o.sample_spacing_mm)), 1, o.max_samples_per_edge);
      edge.first_sample = static_cast<int>(cm.samples_.size());
      edge.sample_count = n;
      const Eigen::Vector3d dir = (edge.b - edge.a) / length;
      for (int i = 0; i < n; ++i) {
        const double s = (i + 0.5) / n;  // centres of n equal pieces: never the shared end points
        cm.samples_.push_back({edge.a + s * (edge.b - edge.a), dir, static_cast<int>(cm.edges_.size())});
      }
      cm.edges_.push_back(edge);
    }
  }
  if (cm.edges_.empty()) throw Error("contour model '" + model.name + "': no crease or silhouette edge");
  return cm;
}

ContourViewpoint ContourViewpoint::of(const Camera& camera, const Eigen::Isometry3d& world_from_model) {
  const Eigen::Isometry3d model_from_cam = world_from_model.inverse() * camera.cam_from_world.inverse();
  ContourViewpoint v;
  v.telecentric = !camera.is_pinhole();
  v.centre_in_model = model_from_cam.translation();
  v.towards_camera_in_model = -model_from_cam.linear().col(2);
  return v;
}

bool ContourModel::edge_may_show(const ContourEdge& e, const ContourViewpoint& view) const {
  return shows(e.crease, view.faces(e.a, e.normal_1), view.faces(e.a, e.normal_2)) ||
         shows(e.crease, view.faces(e.b, e.normal_1), view.faces(e.b, e.normal_2));
}

bool ContourModel::sample_shows(const ContourSample& s, const ContourViewpoint& view) const {
  const ContourEdge& e = edges_[static_cast<std::size_t>(s.edge)];
  return shows(e.crease, view.faces(s.point, e.normal_1), view.faces(s.point, e.normal_2));
}

}  // namespace loupe::tracking
