#pragma once
// The triangular plate marker of the microgripper (paper 002, §V.A) in an image: its corners T1,
// T2 (the apex) and T3, from which tracking/gripper_tip.h gives the tip once they are in 3D.
//
// The plate (white, assets/models/README.md) is found from its predicted image corners (the
// gripper model projected with the predicted pose): its three sides are extracted as sub-pixel
// lines near the predicted sides (corner_features.h) and intersected. The base T1-T3 is partly
// hidden under the sleeve; the line extractor joins its visible pieces. The plate must be
// brighter than its surroundings (or darker, per the options): the contrast across the sides
// is checked on the image, and enters the confidence.
#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <string>

#include "tracking/corner_features.h"

namespace loupe::tracking {

struct MarkerSearch {
  std::array<Eigen::Vector2d, 3> predicted;  // T1, T2, T3 in the image (px)
};

struct MarkerDetectionOptions {
  bool plate_is_bright = true;
  double min_contrast = 10.0;  // grey levels, inside minus outside (for a bright plate)
  PolygonCornerOptions corners;
  void check() const;  // throws loupe::Error naming the bad field
};

struct MarkerDetection {
  std::array<Eigen::Vector2d, 3> t{};  // T1, T2, T3 (px)
  double contrast = 0;                 // mean grey inside minus outside, near the sides
  double confidence = 0;               // min of the corners' confidences, 0 when the contrast is wrong
  PolygonCorners corners;              // the sides and corners as found
  std::string failure;
  bool ok() const { return failure.empty(); }
};

MarkerDetection detect_triangle_marker(const cv::Mat& image, const MarkerSearch& search,
                                       const MarkerDetectionOptions& options = {});

}  // namespace loupe::tracking
