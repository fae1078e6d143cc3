#pragma once
// The circular edge of the mating rod (paper 002: the hole's rim on the rod's end face, and the
// end face's own rim), seen as an ellipse: sub-pixel edge points along rays from the predicted
// centre, then a direct least-squares ellipse fit (Fitzgibbon's, cv::fitEllipseDirect) with
// robust rejection of points off the ellipse.
//
// Each ray's edge point is the peak of the gradient component along the ray (of the expected
// polarity) within the predicted rim +- search_px, located to sub-pixel by a parabola through
// the three samples around the peak (samples 0.5 px apart, the Sobel gradient bilinearly
// interpolated). The predicted ellipse comes from the model (the rim projected with the predicted
// pose); it sets where to look, and the result does not depend on it beyond that.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

namespace loupe::tracking {

struct EllipseSearch {
  Eigen::Vector2d centre{0, 0};   // predicted centre (px)
  double semi_major_px = 0;       // predicted semi-axes (px), > 0
  double semi_minor_px = 0;
  double angle_rad = 0;           // direction of the major axis from +u (towards +v)
  double search_px = 6.0;         // look this far either side of the predicted rim along each ray
  // +1: brighter outside the rim (a dark hole in a bright face); -1: darker outside; 0: either.
  int polarity = 0;
};

struct CircleEdgeOptions {
  int rays = 180;
  double min_gradient = 20.0;     // a ray's peak below this (Sobel units) finds no edge
  double outlier_threshold = 3.0; // in robust sigmas of the radial residuals
  double min_outlier_px = 0.3;
  double min_coverage = 0.5;      // fewer rays than this fraction with an inlier edge: failure
  void check() const;             // throws loupe::Error naming the bad field
};

struct CircleEdge {
  Eigen::Vector2d centre{0, 0};
  double semi_major_px = 0, semi_minor_px = 0, angle_rad = 0;
  double rms_residual_px = 0;  // radial residuals of the inlier points
  double coverage = 0;         // rays with an inlier edge point / rays
  double confidence = 0;       // coverage discounted for a scattered fit
  int points = 0;
  std::string failure;
  bool ok() const { return failure.empty(); }
};

// Throws loupe::Error for a bad image, non-positive or non-finite predicted axes, or bad options;
// a rim not found is reported in failure.
CircleEdge extract_circle_edge(const cv::Mat& image, const EllipseSearch& search,
                               const CircleEdgeOptions& options = {});

}  // namespace loupe::tracking
