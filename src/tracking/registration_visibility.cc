// Depth-map occlusion test: see registration_visibility.h.
#include "tracking/registration_visibility.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace loupe::tracking {

void DepthMapVisibilityOptions::check() const {
  if (!(tolerance_mm > 0)) throw Error("depth map visibility: tolerance_mm must be > 0");
  if (window_radius_px < 0) throw Error("depth map visibility: window_radius_px must be >= 0");
}

DepthMapVisibility::DepthMapVisibility(const Camera& camera, cv::Mat depth_mm, DepthMapVisibilityOptions options)
    : camera_(camera), depth_(std::move(depth_mm)), options_(options) {
  options_.check();
  if (depth_.type() != CV_32FC1) throw Error("depth map visibility: depth map must be CV_32FC1 (mm)");
  if (depth_.cols != camera.width || depth_.rows != camera.height) {
    std::ostringstream m;
    m << "depth map visibility: depth map is " << depth_.cols << " x " << depth_.rows << ", camera "
      << camera.name << " is " << camera.width << " x " << camera.height;
    throw Error(m.str());
  }
}

bool DepthMapVisibility::visible(const Eigen::Vector3d& x) const {
  const Eigen::Vector3d p = camera_.cam_from_world * x;
  Eigen::Vector2d px;
  if (camera_.is_pinhole()) {
    if (!(p.z() > 0)) return false;
    const PinholeIntrinsics& k = camera_.pinhole();  // ideal projection: the render is undistorted
    const double xn = p.x() / p.z(), yn = p.y() / p.z();
    px = {k.fx * xn + k.s * yn + k.cx, k.fy * yn + k.cy};
  } else {
    px = camera_.telecentric().project(p);
  }
  const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
  const int r = options_.window_radius_px;
  float nearest = 0.0f;
  for (int y = std::max(0, v - r); y <= std::min(depth_.rows - 1, v + r); ++y) {
    const float* row = depth_.ptr<float>(y);
    for (int xx = std::max(0, u - r); xx <= std::min(depth_.cols - 1, u + r); ++xx) {
      const float d = row[xx];
      if (d != 0.0f && (nearest == 0.0f || d < nearest)) nearest = d;
    }
  }
  if (nearest == 0.0f) return true;
  return p.z() <= nearest + options_.tolerance_mm;
}

VisibilityTest DepthMapVisibility::test() const {
  return [this](std::span<const Eigen::Vector3d> points, std::span<std::uint8_t> out) {
    for (std::size_t i = 0; i < points.size(); ++i) out[i] = visible(points[i]) ? 1 : 0;
  };
}

RayCasterVisibility::RayCasterVisibility(const RayCaster& caster, const Camera& camera, VisibilityOptions options)
    : caster_(caster), camera_(camera), options_(options) {
  options_.check();
}

VisibilityTest RayCasterVisibility::test() const {
  return [this](std::span<const Eigen::Vector3d> points, std::span<std::uint8_t> out) {
    caster_.visible(camera_, points, out, options_);
  };
}

}  // namespace loupe::tracking
