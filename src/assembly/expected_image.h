#pragma once
// The image a camera of the bench would take of a scene a procedure believes in: rendered
// (render/) and formed with the camera's imaging as the bench file declares it (optics, light,
// sensor: hw/image_formation.h), the way the simulated bench forms its frames. A procedure
// measures it with its own feature extraction to learn what the optics do to a feature at a pose
// it has not reached yet (where a defocused silhouette made of lever corners at different depths
// is found, against where it is): analysis by synthesis. On a real bench it is as good as the
// declared optics.
#include <functional>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "hw/bench_config.h"
#include "render/gl_context.h"
#include "render/scene.h"

namespace loupe {
class Renderer;
}
namespace loupe::hw {
class ImageFormer;
}

namespace loupe::assembly {

// What a procedure is given: the 8-bit grey image `camera` (a camera of `scene`, as the scene has
// it) would take of `scene`.
using ExpectedImage = std::function<cv::Mat(const Scene& scene, const std::string& camera)>;

class ExpectedImager {
 public:
  // `context` and `config` must outlive the imager; the context must be current on the thread
  // that calls image(). Throws loupe::Error if the context cannot render.
  ExpectedImager(GlContext& context, const hw::BenchConfig& config);
  ~ExpectedImager();
  ExpectedImager(const ExpectedImager&) = delete;
  ExpectedImager& operator=(const ExpectedImager&) = delete;

  // Throws loupe::Error for a camera the scene has not got.
  cv::Mat image(const Scene& scene, const std::string& camera);
  // image() bound to this imager (which must outlive it).
  ExpectedImage function();

 private:
  const hw::BenchConfig& config_;
  std::unique_ptr<Renderer> renderer_;
  std::map<std::string, std::unique_ptr<hw::ImageFormer>> formers_;  // by camera, built at first use
};

}  // namespace loupe::assembly
