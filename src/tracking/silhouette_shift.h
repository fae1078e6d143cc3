#pragma once
// A coarse search for where a model's rendered edges lie in a camera image: the image shift that
// best lines the rendered edge map up with the image's edges (normalised cross-correlation of the
// two edge maps, each slightly blurred, at a reduced resolution). Used before a registration whose
// start may lie beyond its contour search (an uncalibrated camera tens of pixels off), so that the
// servo starts near the right edges instead of locking onto the wrong ones.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>

namespace loupe::tracking {

struct SilhouetteShiftOptions {
  int max_shift_px = 200;     // searched in each direction (full-resolution pixels)
  double reduce = 0.25;       // resolution of the search
  double min_score = 0.25;    // normalised correlation below this: not found
  void check() const;         // throws loupe::Error naming a bad field
};

struct SilhouetteShift {
  Eigen::Vector2d shift_px{0, 0};  // add to the rendered edges' pixels to reach the image's
  double score = 0.0;              // the correlation at the best shift (0..1)
};

// `image`: 8-bit grey camera frame; `model_edges`: 8-bit mask (255 on the model's rendered edges) of
// the same size. Empty when the model has no edges in view or no shift scores min_score. Throws
// loupe::Error for images of different sizes or types.
std::optional<SilhouetteShift> find_silhouette_shift(const cv::Mat& image, const cv::Mat& model_edges,
                                                     const SilhouetteShiftOptions& options = {});

}  // namespace loupe::tracking
