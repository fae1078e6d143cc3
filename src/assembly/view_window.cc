#include "assembly/view_window.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::assembly {

ViewWindow ViewWindow::whole(cv::Size image_size, cv::Size max_view) {
  const double s = std::min(double(max_view.width) / image_size.width, double(max_view.height) / image_size.height);
  return {cv::Rect(0, 0, image_size.width, image_size.height),
          cv::Size(std::max(1, int(std::lround(image_size.width * s))), std::max(1, int(std::lround(image_size.height * s))))};
}

// Pixel edges scale, pixel centres sit half a pixel inside them: u_view + 0.5 = s (u + 0.5 - x0).
Eigen::Vector2d ViewWindow::to_view(const Eigen::Vector2d& p) const {
  return {scale_x() * (p.x() + 0.5 - image_rect.x) - 0.5, scale_y() * (p.y() + 0.5 - image_rect.y) - 0.5};
}

Eigen::Vector2d ViewWindow::to_image(const Eigen::Vector2d& p) const {
  return {(p.x() + 0.5) / scale_x() + image_rect.x - 0.5, (p.y() + 0.5) / scale_y() + image_rect.y - 0.5};
}

ViewWindow clamp_view_window(const ViewWindow& w, cv::Size image_size) {
  ViewWindow out = w;
  out.view_size.width = std::max(1, w.view_size.width);
  out.view_size.height = std::max(1, w.view_size.height);
  cv::Rect r = w.image_rect;
  r.width = std::clamp(r.width, 1, image_size.width);
  r.height = std::clamp(r.height, 1, image_size.height);
  r.x = std::clamp(r.x, 0, image_size.width - r.width);
  r.y = std::clamp(r.y, 0, image_size.height - r.height);
  out.image_rect = r;
  return out;
}

cv::Mat reduce_to_view(const cv::Mat& image, const ViewWindow& window) {
  if (image.empty()) throw Error("reduce_to_view: empty image");
  const ViewWindow w = clamp_view_window(window, image.size());
  const cv::Mat crop = image(w.image_rect);
  const bool shrinks = w.view_size.width <= crop.cols && w.view_size.height <= crop.rows;
  cv::Mat out;
  cv::resize(crop, out, w.view_size, 0, 0, shrinks ? cv::INTER_AREA : cv::INTER_NEAREST);
  return out;
}

Camera camera_in_view(const Camera& camera, const ViewWindow& w) {
  Camera c = camera;
  c.width = w.view_size.width;
  c.height = w.view_size.height;
  const double sx = w.scale_x(), sy = w.scale_y();
  const double ox = sx * (0.5 - w.image_rect.x) - 0.5, oy = sy * (0.5 - w.image_rect.y) - 0.5;
  if (camera.is_pinhole()) {
    PinholeIntrinsics k = camera.pinhole();
    k.fx *= sx;
    k.s *= sx;
    k.fy *= sy;
    k.cx = sx * k.cx + ox;
    k.cy = sy * k.cy + oy;
    c.intrinsics = k;
  } else {
    TelecentricIntrinsics t = camera.telecentric();
    t.sx *= sx;
    t.sy *= sy;
    t.cx = sx * t.cx + ox;
    t.cy = sy * t.cy + oy;
    c.intrinsics = t;
  }
  return c;
}

}  // namespace loupe::assembly
