#include "render/distortion_warp.h"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "render/renderer.h"

namespace loupe {

DistortionWarp::DistortionWarp(const PinholeIntrinsics& in, cv::Size size) : size_(size) {
  if (size.width <= 0 || size.height <= 0) throw Error("DistortionWarp: empty image size");
  map_x_.create(size, CV_32FC1);
  map_y_.create(size, CV_32FC1);
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      auto* mx = map_x_.ptr<float>(v);
      auto* my = map_y_.ptr<float>(v);
      for (int u = 0; u < size.width; ++u) {
        // Distorted pixel -> distorted normalised -> ideal normalised -> ideal pixel.
        const double yd = (v - in.cy) / in.fy;
        const double xd = (u - in.cx - in.s * yd) / in.fx;
        const Eigen::Vector2d xy = in.undistort({xd, yd});
        mx[u] = static_cast<float>(in.fx * xy.x() + in.s * xy.y() + in.cx);
        my[u] = static_cast<float>(in.fy * xy.y() + in.cy);
      }
    }
  });
}

cv::Mat DistortionWarp::apply(const cv::Mat& ideal, int interpolation,
                              const cv::Scalar& border) const {
  cv::Mat out;
  apply(ideal, out, interpolation, border);
  return out;
}

void DistortionWarp::apply(const cv::Mat& ideal, cv::Mat& out, int interpolation, const cv::Scalar& border) const {
  if (ideal.size() != size_) {
    throw Error("DistortionWarp: image is " + std::to_string(ideal.cols) + "x" +
                std::to_string(ideal.rows) + ", the warp was made for " +
                std::to_string(size_.width) + "x" + std::to_string(size_.height));
  }
  LOUPE_CHECK(out.data != ideal.data, "DistortionWarp::apply: out must not be the input");
  cv::remap(ideal, out, map_x_, map_y_, interpolation, cv::BORDER_CONSTANT, border);
}

void DistortionWarp::apply_to(RenderResult& r, const cv::Scalar& background_bgr) const {
  if (!r.color.empty()) r.color = apply(r.color, cv::INTER_LINEAR, background_bgr);
  for (cv::Mat* m : {&r.depth_mm, &r.part_ids, &r.mask, &r.edges}) {
    if (!m->empty()) *m = apply(*m, cv::INTER_NEAREST);
  }
}

}  // namespace loupe
