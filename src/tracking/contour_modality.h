#pragma once
// The contour modality of the registration servo: the model's precomputed contour samples
// (contour_model.h) are projected at the current pose, the ones that show (facing test, then an
// optional occlusion test) are thinned to a budget, and for each a short 1D intensity profile
// is read along the projected edge normal in the real image; the edge is the gradient maximum
// (smoothed profile, averaged over a few parallel lines), located to sub-pixel by a parabola
// through the peak. The feature is the signed distance along the normal from the projected
// model edge to the found image edge: e = n . (s_o - s*), with interaction row n^T L_point.
// Nothing is rendered in the loop.
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera.h"
#include "tracking/contour_model.h"
#include "tracking/registration_servo.h"
#include "tracking/registration_visibility.h"

namespace loupe::tracking {

struct ContourModalityOptions {
  int max_features = 400;            // samples searched per iteration (thinned uniformly)
  double search_radius_px = 16.0;    // profile half-length at iteration 0
  double min_search_radius_px = 4.0; // ... shrinking by radius_shrink per iteration to this
  double radius_shrink = 0.75;
  int profile_width_px = 3;          // parallel lines averaged across the profile (odd)
  double min_gradient = 2.0;         // grey levels per px (smoothed) for an edge to count
  // Among gradient maxima at least this fraction of the strongest, the one nearest the model
  // edge is taken (keeps a weaker true edge over a strong neighbour).
  double peak_fraction = 0.5;
  void check() const;  // throws loupe::Error naming a bad field
};

// What one searched sample gave, for inspection and drawing.
struct ContourCorrespondence {
  int sample = 0;                    // index into ContourModel::samples()
  Eigen::Vector2d projected{0, 0};   // s_o (px)
  Eigen::Vector2d normal{0, 0};      // unit search direction (px)
  bool found = false;
  double offset_px = 0.0;            // s* = projected + offset_px * normal
  double gradient = 0.0;             // signed gradient at the edge (grey levels per px)
};

class ContourModality : public RegistrationModality {
 public:
  // Throws loupe::Error for a null model or invalid options.
  ContourModality(std::shared_ptr<const ContourModel> model, const Camera& camera,
                  ContourModalityOptions options = {}, std::string name = "contour");

  std::string name() const override { return name_; }
  // The frame to register: 8-bit grey (BGR and 16-bit are converted). Throws loupe::Error for
  // an empty image or one whose size is not the camera's.
  void set_image(const cv::Mat& image);
  // Occlusion test for the samples (empty: only the facing test).
  void set_visibility(VisibilityTest test) { visibility_ = std::move(test); }

  void linearize(const LinearizationPoint& at, std::vector<FeatureRow>& rows) override;

  // The searches of the last linearize().
  const std::vector<ContourCorrespondence>& correspondences() const { return correspondences_; }
  const Camera& camera() const { return camera_; }

  // The edge search on its own: along `normal` from `pixel` within +-radius_px in `grey`
  // (CV_8UC1). Returns false when no edge is strong enough or the profile leaves the image.
  static bool search_edge(const cv::Mat& grey, const Eigen::Vector2d& pixel, const Eigen::Vector2d& normal,
                          double radius_px, const ContourModalityOptions& options, double* offset_px,
                          double* gradient);

 private:
  std::shared_ptr<const ContourModel> model_;
  Camera camera_;
  ContourModalityOptions options_;
  std::string name_;
  cv::Mat grey_;
  VisibilityTest visibility_;
  std::vector<int> candidates_;
  std::vector<int> chosen_;
  std::vector<Eigen::Vector3d> chosen_world_;
  std::vector<std::uint8_t> chosen_visible_;
  std::vector<ContourCorrespondence> correspondences_;
};

}  // namespace loupe::tracking
