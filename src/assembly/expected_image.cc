#include "assembly/expected_image.h"

#include "core/error.h"
#include "hw/image_formation.h"
#include "render/renderer.h"

namespace loupe::assembly {

ExpectedImager::ExpectedImager(GlContext& context, const hw::BenchConfig& config)
    : config_(config), renderer_(std::make_unique<Renderer>(context)) {}

ExpectedImager::~ExpectedImager() = default;

cv::Mat ExpectedImager::image(const Scene& scene, const std::string& camera_name) {
  if (!scene.has_camera(camera_name)) throw Error("expected image: the scene has no camera '" + camera_name + "'");
  const Camera& camera = scene.camera(camera_name);
  const hw::ImagingOptions options = hw::imaging_options_for(config_, camera_name);
  RenderRequest request;
  request.color = options.illumination == hw::Illumination::kRingLight;
  request.depth = true;
  request.mask = true;
  request.coverage = true;  // as the simulated cameras render: silhouettes keep their sub-pixel place
  const RenderResult rendering = renderer_->render(scene, camera, request);
  // The former keeps the camera's vignetting and distortion maps: one per camera (a procedure's
  // believed cameras keep their intrinsics).
  auto& former = formers_[camera_name];
  if (!former) former = std::make_unique<hw::ImageFormer>(camera, options);
  return former->form(rendering, 0);
}

ExpectedImage ExpectedImager::function() {
  return [this](const Scene& scene, const std::string& camera) { return image(scene, camera); };
}

}  // namespace loupe::assembly
