#pragma once
// Renders a scene through a pinhole or telecentric camera into an offscreen framebuffer and reads
// the outputs back as cv::Mat in OpenCV's pixel convention (row 0 at the top, pixel centres at
// integer coordinates). Works on any GlContext (EGL headless or a GLFW window).
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera.h"
#include "render/gl_context.h"
#include "render/scene.h"

namespace loupe {

struct RenderRequest {
  bool color = true;
  bool depth = false;
  bool part_ids = false;
  bool mask = false;
  bool edges = false;
  // The fraction of each pixel that parts cover, from a multisampled pass (as many samples as
  // the context allows, up to 16; llvmpipe: 4): a silhouette's position within the pixel, which
  // the other outputs, sampled at pixel centres, lose. Image formation needs it for edges that
  // move by sub-pixel amounts (hw/image_formation.h).
  bool coverage = false;
  double crease_angle_deg = 30.0;
  // Neighbours on one part whose points lie more than this many pixel footprints off each
  // other's tangent planes are on two sides of an occlusion (a silhouette within the part).
  double silhouette_gap_px = 2.0;
};

struct RenderResult {
  cv::Mat color;     // CV_8UC3, BGR, shaded
  cv::Mat depth_mm;  // CV_32FC1, camera-frame z in mm; 0 where no surface
  cv::Mat part_ids;  // CV_16UC1, 0 = background, see part_names
  cv::Mat mask;      // CV_8UC1, 255 where a pixel centre is inside a silhouette, else 0
  cv::Mat edges;     // CV_8UC1, 255 on silhouette and crease edges, else 0
  cv::Mat coverage;  // CV_32FC1 in [0, 1]: the fraction of the pixel covered by parts
  std::vector<std::string> part_names;  // part_names[id] = "model/part"
};

// A triangle seen exactly edge-on (a vertical wall under a telecentric top camera) can give a
// pixel on its silhouette a depth extrapolated far outside the triangle: the rasteriser snaps
// vertices to sub-pixel steps, the interpolation does not. Such values (outside [near, far])
// are replaced by the median of their valid neighbours. Used by Renderer on every depth read.
void repair_depth_outliers(cv::Mat& depth_mm, double near_mm, double far_mm);

class Renderer {
 public:
  // Compiles the shaders on `context`, which must outlive the renderer and be current whenever
  // the renderer is used. Throws loupe::Error if the context cannot run them.
  explicit Renderer(GlContext& context);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Throws loupe::Error for an invalid camera or a size beyond max_image_size().
  RenderResult render(const Scene& scene, const Camera& camera, const RenderRequest& request = {});
  // The same into an existing result, reusing its images' memory where sizes match (for loops
  // that render every frame). Outputs not requested are released.
  void render_into(const Scene& scene, const Camera& camera, const RenderRequest& request,
                   RenderResult& result);

  // The largest width/height the context's framebuffers allow.
  int max_image_size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace loupe
