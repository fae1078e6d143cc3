#pragma once
// Occlusion tests for the contour samples of the registration (a sample hidden behind another
// surface, like the rod's hole bottom or the far rim of a bore, must not look for an edge).
// The fast path is the ray caster's visibility query (RayCasterVisibility: a few hundred rays
// per iteration, no rendering); the fallback DESIGN.md allows is one depth render of the scene
// per frame, outside the timed update, looked up per sample (DepthMapVisibility).
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <span>

#include "core/camera.h"
#include "tracking/ray_caster.h"

namespace loupe::tracking {

// Sets visible[i] to 1 when world point i can be seen, else 0 (what ContourModality asks of
// the samples it is about to search, in one batch).
using VisibilityTest =
    std::function<void(std::span<const Eigen::Vector3d> points_in_world, std::span<std::uint8_t> visible)>;

struct DepthMapVisibilityOptions {
  // A point is visible when its camera-frame z is at most this far behind the nearest surface
  // in the window around its pixel. Covers the pose change between the render and the lookup.
  double tolerance_mm = 0.08;
  int window_radius_px = 2;  // (2r+1)^2 window: edges sit between two surfaces
  void check() const;        // throws loupe::Error naming a bad field
};

class DepthMapVisibility {
 public:
  // `depth_mm`: CV_32FC1, camera-frame z in mm, 0 where nothing (Renderer's depth output, ideal,
  // i.e. without the lens-distortion warp), the size of the camera's image. Throws loupe::Error
  // for a wrong type or size.
  DepthMapVisibility(const Camera& camera, cv::Mat depth_mm, DepthMapVisibilityOptions options = {});
  // Points outside the depth map or where it holds nothing are visible.
  bool visible(const Eigen::Vector3d& point_in_world) const;
  // The batch form; valid while this object lives.
  VisibilityTest test() const;

 private:
  Camera camera_;
  cv::Mat depth_;
  DepthMapVisibilityOptions options_;
};

// The ray caster's query: rays from the points towards the camera (rtcOccluded16). The caster's
// model poses are whatever it holds: set the registered model's pose to the current estimate
// (RayCaster::set_world_from_model) before each frame or round. Both must outlive the test.
class RayCasterVisibility {
 public:
  RayCasterVisibility(const RayCaster& caster, const Camera& camera, VisibilityOptions options = {});
  VisibilityTest test() const;

 private:
  const RayCaster& caster_;
  Camera camera_;
  VisibilityOptions options_;
};

}  // namespace loupe::tracking
