#pragma once
// The line pairs of paper 002's virtual calibration (eqs 9-12) on a bench: the model edges a camera
// should see, where the current camera predicts them, and the image edge found near each prediction
// (tracking/profile_edge_search.h). Used by the procedure's calibration stage and by the wizard's
// step 2, which lets the operator accept, drop or make pairs before solving.
#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/line_pairs.h"
#include "core/camera.h"
#include "render/scene.h"

namespace loupe::assembly {

// A straight model edge (world, mm) with the name the operator sees ("block corner_1-corner_2").
struct ModelEdge {
  std::string name;
  std::array<Eigen::Vector3d, 2> world;
};

// Paper 002's edges for the eye-in-hand camera: the support block's edges (corner datums; its back
// edge is outside CCD-3's frame) and the mating rod's two contour generators as seen from
// `camera`'s centre. Throws loupe::Error naming a camera, model or datum the scene has not got.
std::vector<ModelEdge> peg002_model_edges(const Scene& scene, const std::string& camera, const std::string& block = "block",
                                          const std::string& rod = "rod");

struct EdgePairSearchOptions {
  double margin_px = 25.0;            // the stretch of an edge used stays this far inside the image
  double max_offset_px = 80.0;        // search across the prediction (the nominal pose's error)
  double min_edge_length_px = 120.0;  // shorter predicted stretches are not searched
  double edge_blur_px = 2.0;          // smoothing before the profiles
  double min_edge_step = 0.6;         // grey levels over 2 px
  // Where that finds nothing, the edge spread over tens of px by the depth of field (the block's
  // dark front against the dark background: 7 grey levels over 60 px, 0.25 over 2 px): smoothed
  // by coarse_blur_px and measured over 2 * coarse_half_baseline_px. 0: no second look.
  double coarse_blur_px = 6.0;
  int coarse_half_baseline_px = 6;
  void check() const;                 // throws loupe::Error naming the bad option
};

struct EdgePairCandidate {
  ModelEdge edge;
  bool in_view = false;                      // a stretch of min_edge_length_px inside the margin
  std::array<Eigen::Vector2d, 2> predicted;  // that stretch's ends (px), when in view
  std::optional<std::array<Eigen::Vector2d, 2>> found;  // the image edge (px)
  std::string why;                           // why none was found
  bool coarse = false;                       // found at the coarse scale
  double offset_px = 0.0;  // the found edge's midpoint from the predicted line (signed)
};

// Searches every edge near its prediction through `cam` in `grey` (CV_8UC1).
std::vector<EdgePairCandidate> find_edge_pairs(const cv::Mat& grey, const Camera& cam, const std::vector<ModelEdge>& edges,
                                               const EdgePairSearchOptions& options = {});
// The stretch of a model edge inside the image (margin px in), through `cam`; nothing when it is
// shorter than 2 samples.
std::optional<std::array<Eigen::Vector2d, 2>> edge_in_view(const Camera& cam, const ModelEdge& edge, double margin_px);

// The pairs of the found candidates.
calib::LinePairSet line_pairs_of(const std::vector<EdgePairCandidate>& candidates);

}  // namespace loupe::assembly
