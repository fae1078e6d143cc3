#include "assembly/virtual_calibration_pairs.h"

#include <cmath>

#include "core/error.h"
#include "core/line2d.h"
#include "tracking/profile_edge_search.h"

namespace loupe::assembly {

std::vector<ModelEdge> peg002_model_edges(const Scene& scene, const std::string& camera, const std::string& block,
                                          const std::string& rod_name) {
  const Camera& cam = scene.camera(camera);
  const SceneModel& b = scene.model(block);
  const SceneModel& rod = scene.model(rod_name);
  auto at = [](const SceneModel& m, const std::string& d) { return Eigen::Vector3d(m.world_from_model * m.model->datum(d).point); };
  std::vector<ModelEdge> edges;
  static const std::vector<std::pair<const char*, const char*>> block_edges = {
      {"corner_1", "corner_2"}, {"corner_5", "corner_6"}, {"corner_1", "corner_5"},
      {"corner_2", "corner_6"}, {"corner_1", "corner_4"}, {"corner_2", "corner_3"}};
  for (const auto& [p, q] : block_edges) edges.push_back({block + " " + p + "-" + q, {at(b, p), at(b, q)}});
  // The rod's two contour generators seen from the camera's centre: the lines of the cylinder
  // (radius r about the model's y axis) whose tangent planes pass through it.
  const double r = rod.model->datum("edge_point_2").point.norm();
  const double length = 2.0 * rod.model->datum("centroid").point.y();
  const Eigen::Vector3d c = rod.world_from_model.inverse() * cam.cam_from_world.inverse().translation();
  const double phi = std::atan2(c.z(), c.x()), d = std::hypot(c.x(), c.z());
  if (!(d > r)) throw Error("virtual calibration pairs: " + camera + " is inside the " + rod_name + "'s cylinder");
  for (int k = 0; k < 2; ++k) {
    const double th = phi + (k == 0 ? 1.0 : -1.0) * std::acos(r / d);
    const Eigen::Vector3d p0(r * std::cos(th), 0.0, r * std::sin(th));
    edges.push_back({rod_name + " silhouette " + std::to_string(k + 1),
                     {rod.world_from_model * p0, rod.world_from_model * (p0 + Eigen::Vector3d(0, length, 0))}});
  }
  return edges;
}

void EdgePairSearchOptions::check() const {
  if (!(margin_px >= 0)) throw Error("edge pair search: margin_px must be >= 0");
  if (!(max_offset_px > 0)) throw Error("edge pair search: max_offset_px must be > 0");
  if (!(min_edge_length_px > 0)) throw Error("edge pair search: min_edge_length_px must be > 0");
  if (!(edge_blur_px >= 0)) throw Error("edge pair search: edge_blur_px must be >= 0");
  if (!(min_edge_step > 0)) throw Error("edge pair search: min_edge_step must be > 0");
  if (!(coarse_blur_px >= 0)) throw Error("edge pair search: coarse_blur_px must be >= 0");
  if (coarse_half_baseline_px < 0) throw Error("edge pair search: coarse_half_baseline_px must be >= 0");
}

std::optional<std::array<Eigen::Vector2d, 2>> edge_in_view(const Camera& cam, const ModelEdge& edge, double margin) {
  std::vector<Eigen::Vector2d> in;
  for (int k = 0; k <= 200; ++k) {
    const Eigen::Vector2d q = cam.project(edge.world[0] + (k / 200.0) * (edge.world[1] - edge.world[0]));
    if (q.allFinite() && q.x() > margin && q.y() > margin && q.x() < cam.width - 1 - margin && q.y() < cam.height - 1 - margin) {
      in.push_back(q);
    }
  }
  if (in.size() < 2) return std::nullopt;
  return std::array<Eigen::Vector2d, 2>{in.front(), in.back()};
}

std::vector<EdgePairCandidate> find_edge_pairs(const cv::Mat& grey, const Camera& cam, const std::vector<ModelEdge>& edges,
                                               const EdgePairSearchOptions& o) {
  o.check();
  const cv::Mat fine = tracking::smoothed_for_edge_search(grey, o.edge_blur_px);
  cv::Mat coarse;  // made when first needed
  std::vector<EdgePairCandidate> out;
  for (const ModelEdge& e : edges) {
    EdgePairCandidate c;
    c.edge = e;
    const auto stretch = edge_in_view(cam, e, o.margin_px);
    if (!stretch || ((*stretch)[1] - (*stretch)[0]).norm() < o.min_edge_length_px) {
      c.why = "not in view (less than " + std::to_string(static_cast<int>(o.min_edge_length_px)) + " px inside the image)";
      out.push_back(c);
      continue;
    }
    c.in_view = true;
    c.predicted = *stretch;
    auto usable = [&](const std::optional<std::array<Eigen::Vector2d, 2>>& seg, std::string& why) {
      if (seg && ((*seg)[1] - (*seg)[0]).norm() < 0.5 * o.min_edge_length_px) why = "too short";
      return seg && why.empty();
    };
    std::string why;
    auto seg = tracking::search_profile_edge(fine, c.predicted[0], c.predicted[1], o.max_offset_px, o.min_edge_step, why);
    if (!usable(seg, why) && o.coarse_half_baseline_px > 0) {
      if (coarse.empty()) coarse = tracking::smoothed_for_edge_search(grey, o.coarse_blur_px);
      std::string coarse_why;
      seg = tracking::search_profile_edge(coarse, c.predicted[0], c.predicted[1], o.max_offset_px, o.min_edge_step, coarse_why,
                                          o.coarse_half_baseline_px);
      if (usable(seg, coarse_why)) {
        c.coarse = true;
        why.clear();
      } else {
        why += "; coarse: " + coarse_why;
      }
    }
    if (!why.empty()) {
      c.why = why;
    } else {
      c.found = *seg;
      c.offset_px = Line2d::through_points(c.predicted[0], c.predicted[1]).signed_distance(0.5 * ((*seg)[0] + (*seg)[1]));
    }
    out.push_back(c);
  }
  return out;
}

calib::LinePairSet line_pairs_of(const std::vector<EdgePairCandidate>& candidates) {
  calib::LinePairSet set;
  for (const auto& c : candidates) {
    if (c.found) set.pairs.push_back({*c.found, c.edge.world});
  }
  return set;
}

}  // namespace loupe::assembly
