#pragma once
// The AR overlay: a rendering composited over a real (or simulated) microscope image, with the
// parts in their own colours, optionally edges only, and datums annotated with their coordinates
// at their projection (as paper 002, Fig. 7).
#include <Eigen/Core>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "render/scene.h"

namespace loupe {

struct OverlayAnnotation {
  std::string label;
  Eigen::Vector2d pixel;                        // where the marker goes (OpenCV pixels)
  std::optional<Eigen::Vector3d> coordinates_mm;  // printed beside the label when set
};

struct OverlayOptions {
  double opacity = 0.5;     // 0: only the real image, 1: only the rendering where covered
  bool edges_only = false;  // draw only the rendering's edge mask
  // Colour (BGR) per part id; parts not listed keep their rendered shading (or edge_color).
  std::map<int, cv::Scalar> part_colors;
  cv::Scalar edge_color{0, 255, 255};
  cv::Scalar annotation_color{0, 255, 0};
  double font_scale = 0.0;  // 0: scaled to the image height
};

// `real` is 8-bit grey or BGR of the rendering's size. The rendering must hold the outputs the
// mode needs: mask (and color unless every part has a colour) or edges, plus part_ids when
// part_colors is used. Throws loupe::Error otherwise.
cv::Mat compose_overlay(const cv::Mat& real, const RenderResult& rendering,
                        const OverlayOptions& options,
                        const std::vector<OverlayAnnotation>& annotations = {});

// Annotations for the named datums ("model/datum") of a scene as seen by `camera`: projected
// point (axis origin, segment midpoint) with world coordinates. Throws naming a missing datum.
std::vector<OverlayAnnotation> datum_annotations(const Scene& scene, const Camera& camera,
                                                 const std::vector<std::string>& names);

}  // namespace loupe
