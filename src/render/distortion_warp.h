#pragma once
// Lens distortion as a post-warp of an ideal (undistorted) rendering: output pixel p shows the
// ideal image at undistort(p), found with PinholeIntrinsics::undistort. The maps are computed once
// per camera and reused. Pixels whose source falls outside the ideal frame get the border value
// (render with a margin if that matters). cv::remap interpolates at 1/32 px steps, so a warped
// image is exact to about 0.02 px; the maps themselves (source()) are exact to float precision.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/pinhole_camera.h"

namespace loupe {

struct RenderResult;

class DistortionWarp {
 public:
  DistortionWarp(const PinholeIntrinsics& intrinsics, cv::Size size);

  // Distorts an ideal image of the warp's size. Use INTER_LINEAR for colour and grey images,
  // INTER_NEAREST for ids, masks, edges and depth (values must not be blended).
  cv::Mat apply(const cv::Mat& ideal, int interpolation = cv::INTER_LINEAR,
                const cv::Scalar& border = cv::Scalar::all(0)) const;
  // The same into `out` (not `ideal`), reusing its memory where the size and type match.
  void apply(const cv::Mat& ideal, cv::Mat& out, int interpolation, const cv::Scalar& border) const;

  // Warps every output a rendering holds: colour bilinearly (background outside the ideal frame),
  // depth, ids, mask and edges by nearest neighbour.
  void apply_to(RenderResult& rendering, const cv::Scalar& background_bgr) const;

  cv::Size size() const { return size_; }
  // The ideal-image position that distorted pixel (u, v) samples.
  cv::Point2f source(int u, int v) const { return {map_x_.at<float>(v, u), map_y_.at<float>(v, u)}; }

 private:
  cv::Size size_;
  cv::Mat map_x_, map_y_;  // CV_32FC1: where each distorted pixel samples the ideal image
};

}  // namespace loupe
