#pragma once
// A model's contour candidates, precomputed once per model so that the registration loop never
// renders (DESIGN.md, "Where the time goes"): the mesh edges that can appear as image edges,
// sampled into 3D points with their 3D edge direction and the normals of the two faces meeting
// there.
//   - crease edges (dihedral angle above a threshold: the block's box edges, the rod's end-face
//     rim and hole rim) show whenever one of their faces is seen;
//   - smooth edges (a tessellated cylinder's facets) show only on the silhouette, where one face
//     turns towards the camera and the other away.
// Coplanar edges (the diagonals of flat quads) are dropped. Vertices are welded by position,
// since the models split them at creases for their normals.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "core/camera.h"
#include "render/model.h"

namespace loupe::tracking {

struct ContourModelOptions {
  double crease_angle_deg = 30.0;     // dihedral angle above which an edge is a crease
  double coplanar_angle_deg = 0.5;    // edges flatter than this are never contours
  double sample_spacing_mm = 0.02;    // along each edge
  int max_samples_per_edge = 400;
  void check() const;  // throws loupe::Error naming a bad field
};

struct ContourEdge {
  Eigen::Vector3d a, b;          // end points (model frame, mm)
  Eigen::Vector3d normal_1, normal_2;  // unit outward normals of the two faces
  bool crease = false;
  int first_sample = 0, sample_count = 0;  // its samples in ContourModel::samples()
};

struct ContourSample {
  Eigen::Vector3d point;      // model frame, mm
  Eigen::Vector3d direction;  // unit edge direction, model frame
  int edge = 0;
};

// The camera as seen from the model frame, for the facing tests (one per pose and camera).
struct ContourViewpoint {
  bool telecentric = false;
  Eigen::Vector3d centre_in_model = Eigen::Vector3d::Zero();       // pinhole: the camera centre
  Eigen::Vector3d towards_camera_in_model = Eigen::Vector3d::UnitZ();  // telecentric: -z_cam
  static ContourViewpoint of(const Camera& camera, const Eigen::Isometry3d& world_from_model);
  bool faces(const Eigen::Vector3d& point_in_model, const Eigen::Vector3d& normal_in_model) const {
    return normal_in_model.dot(telecentric ? towards_camera_in_model : centre_in_model - point_in_model) > 0;
  }
};

class ContourModel {
 public:
  // Throws loupe::Error (naming the model) for invalid options or a model without contour edges.
  static ContourModel build(const Model& model, const ContourModelOptions& options = {});

  const std::vector<ContourEdge>& edges() const { return edges_; }
  const std::vector<ContourSample>& samples() const { return samples_; }
  const std::string& model_name() const { return model_name_; }

  // Whether an edge can show from `view`, tested at the edge's two ends (its faces' facing
  // towards the camera centre, or along the view direction of a telecentric camera). Occlusion
  // by other surfaces is not tested here (see registration_visibility.h).
  bool edge_may_show(const ContourEdge& edge, const ContourViewpoint& view) const;
  // The same test at one sample's point.
  bool sample_shows(const ContourSample& sample, const ContourViewpoint& view) const;

 private:
  std::string model_name_;
  std::vector<ContourEdge> edges_;
  std::vector<ContourSample> samples_;
};

}  // namespace loupe::tracking
