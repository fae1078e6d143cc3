#pragma once
// Ray casting of the CAD models with Embree 3: which model, part and triangle a camera pixel (or any
// ray) sees, where (in world and in model coordinates), the face normal there and how far away;
// and which world points a camera sees unoccluded.
//
// Paper 002 (§II.D) recovers the 3D coordinates of 2D virtual image points (hole centre, block
// corners) this way; the registration servo asks which sampled model points are visible, and the
// clearance checks cast rays between parts.
//
// Each model is one Embree instance of a scene holding its parts, so a pose change is one
// transform and a re-commit of the (tiny) top-level scene, not a rebuild of the triangle BVHs.
// Embree works in single precision; with Options::refine_in_double each hit is recomputed on its
// triangle in double precision, so points and distances are exact to ~1e-12 mm rather than ~1e-5.
//
// Thread safety: the const queries may run concurrently from any number of threads (each uses its
// own Embree intersect context). Pose and visibility changes must not overlap with queries.
// Embree stays out of this header (loupe_tracking links it privately).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/camera.h"
#include "render/scene.h"

namespace loupe::tracking {

struct RayCasterOptions {
  // Recompute each hit's distance on the hit triangle in double precision (cheap: the triangle is
  // already known). Off: distances come from Embree's float arithmetic (~1e-5 mm at 100 mm).
  bool refine_in_double = true;
  // Embree device configuration ("" = Embree's defaults; e.g. "threads=1").
  std::string embree_config;

  void check() const {}
};

// The result of one ray. All lengths in mm.
struct RayHit {
  bool hit = false;
  int model = -1;     // index of the model in the caster (the scene's model order)
  int part = -1;      // index of the part in that model
  int triangle = -1;  // index of the triangle in that part
  // Along the ray from its origin (the ray's direction is unit, so this is a length). For camera
  // pixels: from the camera centre (pinhole) or from the camera's z = 0 plane (telecentric;
  // negative for a hit on the camera's side of that plane, possible when near_mm < 0).
  double distance_mm = std::numeric_limits<double>::infinity();
  Eigen::Vector3d point_world = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d point_model = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  // The hit triangle's geometric normal (unit), oriented by its winding: outward for loupe's
  // models (counter-clockwise seen from outside), whichever side the ray comes from.
  Eigen::Vector3d normal_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_model = Eigen::Vector3d::Zero();
};

// Pixels u = u0 + i * step, v = v0 + j * step for i < columns, j < rows: a region of an image,
// cast in 4 x 4 tiles (coherent packets); results are row-major (index j * columns + i).
struct PixelGrid {
  double u0 = 0, v0 = 0;
  int columns = 0, rows = 0;
  double step = 1.0;

  // The whole image of `camera`, every pixel.
  static PixelGrid full_image(const Camera& camera) { return {0, 0, camera.width, camera.height, 1.0}; }
};

struct BatchOptions {
  // Threads that share a batch (1 = the calling thread only). Results do not depend on it.
  int threads = 1;
  // Packets of 16 rays (rtcIntersect16) suit coherent rays (neighbouring pixels); incoherent rays
  // (random directions) are cast one by one (rtcIntersect1), which is faster for them.
  bool packets = true;

  void check() const;
};

struct VisibilityOptions {
  // A point counts as visible when nothing lies on the segment from it towards the camera beyond
  // this distance from it (mm): the margin for the surface the point lies on.
  double epsilon_mm = 1e-3;
  // Points that project outside the image ([-0.5, width - 0.5) x [-0.5, height - 0.5)) are not
  // visible. (Points outside the camera's depth range [near_mm, far_mm] never are; occluders are
  // looked for between the point and the near plane, as the renderer clips.)
  bool require_in_image = true;

  void check() const;
};

class RayCaster {
 public:
  // The scene's models, in scene order (RayHit::model indexes them), with their poses; models
  // with visible = false are kept but not hit until set_visible(). Throws loupe::Error naming the
  // model on a bad pose or mesh, and on any Embree error.
  explicit RayCaster(const Scene& scene, const RayCasterOptions& options = {});
  explicit RayCaster(const std::vector<SceneModel>& models, const RayCasterOptions& options = {});
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;

  int model_count() const;
  const std::string& model_name(int model) const;
  const std::string& part_name(int model, int part) const;
  // Throws loupe::Error listing the models when there is none of that name.
  int model_index(const std::string& name) const;
  const Model& model(int model) const;

  // Pose changes (cheap: one instance transform and a commit of the top-level scene).
  const Eigen::Isometry3d& world_from_model(int model) const;
  void set_world_from_model(int model, const Eigen::Isometry3d& world_from_model);
  // Takes every model's pose and visibility from `scene` (matched by name), with one commit.
  void update_from(const Scene& scene);
  bool is_visible(int model) const;
  void set_visible(int model, bool visible);

  // One ray (origin, unit direction) over the distances [t_min, t_max] (t_min finite, may be < 0).
  RayHit cast(const Ray& ray, double t_min = 0.0,
              double t_max = std::numeric_limits<double>::infinity()) const;
  // The ray of a pixel (Camera::unproject), clipped to the camera's depth range [near, far].
  RayHit cast_pixel(const Camera& camera, const Eigen::Vector2d& pixel) const;

  // Batches: one RayHit per input, in input order. Pixels are packed 16 at a time in the order
  // given, so neighbouring pixels should come together (or use cast_grid).
  std::vector<RayHit> cast_pixels(const Camera& camera, std::span<const Eigen::Vector2d> pixels,
                                  const BatchOptions& options = {}) const;
  std::vector<RayHit> cast_grid(const Camera& camera, const PixelGrid& grid,
                                const BatchOptions& options = {}) const;
  std::vector<RayHit> cast_rays(std::span<const Ray> rays, double t_min = 0.0,
                                double t_max = std::numeric_limits<double>::infinity(),
                                const BatchOptions& options = {}) const;

  // Whether `camera` sees each world point (1) or not (0): see VisibilityOptions. `out` must have
  // one entry per point. Rays go from the points towards the camera, 16 at a time (rtcOccluded16).
  void visible(const Camera& camera, std::span<const Eigen::Vector3d> points_world,
               std::span<std::uint8_t> out, const VisibilityOptions& options = {}) const;
  std::vector<std::uint8_t> visible(const Camera& camera, std::span<const Eigen::Vector3d> points_world,
                                    const VisibilityOptions& options = {}) const;
  bool visible(const Camera& camera, const Eigen::Vector3d& point_world,
               const VisibilityOptions& options = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace loupe::tracking
