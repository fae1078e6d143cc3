#pragma once
// The gripper's triangular plate marker in 3D (paper 002, §V.A): from the image pixels of its
// corners T1, T2, T3 in a calibrated camera and the gripper model's pose, their world coordinates
// by ray casting onto the marker plate, then T' = (T1 + T3) / 2 and the gripper tip.
//
// The T points are corners of the plate, so a pixel ray through one can graze the edge and miss
// the plate (or hit its thin side face). Such a ray is intersected with the plane of the plate's
// face that carries the T points (the plane through the model's T1, T2, T3 datums) instead, as long
// as that point lies within edge_tolerance_mm of the marker part.
#include <Eigen/Core>
#include <array>
#include <string>

#include "core/camera.h"
#include "tracking/gripper_tip.h"
#include "tracking/ray_caster.h"

namespace loupe::tracking {

struct MarkerPointsOptions {
  std::string marker_part = "marker";                           // part of the gripper model
  std::array<std::string, 3> datum_names{"T1", "T2", "T3"};     // on the plate's marked face
  // How far (mm) a plane point may lie from the marker part when the ray misses the plate.
  double edge_tolerance_mm = 0.01;
  // A hit counts as on the marked face if its normal is within this angle of the face's normal.
  double face_angle_tolerance_deg = 1.0;
  // When another part or model hides the plate at a point's pixel: true throws, false takes the
  // point on the plate's plane anyway (a detector that finds a corner from the triangle's edge
  // lines reports it even where a jaw hides it).
  bool require_visible = true;
  GripperTipGeometry tip_geometry;

  // Throws loupe::Error naming the bad option.
  void check() const;
};

struct MarkerPoint {
  enum class Source { kRayCast, kPlatePlane };
  Eigen::Vector3d point_world{0, 0, 0};
  Source source = Source::kRayCast;
  // Distance from the marker part (0 for a ray-cast hit on the face).
  double edge_distance_mm = 0;
};

struct MarkerPoints {
  std::array<MarkerPoint, 3> t;  // T1, T2, T3
  Eigen::Vector3d t_prime_world{0, 0, 0};
  Eigen::Vector3d tip_world{0, 0, 0};
};

// `caster` holds the scene with the gripper model (index `gripper_model`) at its current pose;
// `pixels` are T1, T2, T3 in `camera` (OpenCV convention, distorted pixels as imaged).
// Throws loupe::Error naming the point when its ray neither meets the plate nor passes within
// the tolerance of it, or (with require_visible) when another part or model hides the plate there.
MarkerPoints recover_marker_points(const RayCaster& caster, int gripper_model, const Camera& camera,
                                   const std::array<Eigen::Vector2d, 3>& pixels,
                                   const MarkerPointsOptions& options = {});

}  // namespace loupe::tracking
