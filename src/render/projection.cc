#include "render/projection.h"

namespace loupe {

Eigen::Matrix4d clip_from_cam(const Camera& camera) {
  const double w = camera.width, h = camera.height;
  const double n = camera.near_mm, f = camera.far_mm;
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  if (camera.is_pinhole()) {
    const auto& in = camera.pinhole();
    m(0, 0) = 2.0 * in.fx / w;
    m(0, 1) = 2.0 * in.s / w;
    m(0, 2) = 2.0 * (in.cx + 0.5) / w - 1.0;
    m(1, 1) = 2.0 * in.fy / h;
    m(1, 2) = 2.0 * (in.cy + 0.5) / h - 1.0;
    m(2, 2) = (f + n) / (f - n);
    m(2, 3) = -2.0 * f * n / (f - n);
    m(3, 2) = 1.0;
  } else {
    const auto& in = camera.telecentric();
    m(0, 0) = 2.0 * in.sx / w;
    m(0, 3) = 2.0 * (in.cx + 0.5) / w - 1.0;
    m(1, 1) = 2.0 * in.sy / h;
    m(1, 3) = 2.0 * (in.cy + 0.5) / h - 1.0;
    m(2, 2) = 2.0 / (f - n);
    m(2, 3) = -(f + n) / (f - n);
    m(3, 3) = 1.0;
  }
  return m;
}

Eigen::Vector2d pixel_from_clip(const Eigen::Vector4d& clip, int width, int height) {
  const double nx = clip.x() / clip.w(), ny = clip.y() / clip.w();
  return {(nx + 1.0) * 0.5 * width - 0.5, (ny + 1.0) * 0.5 * height - 0.5};
}

}  // namespace loupe
