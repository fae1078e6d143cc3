// `loupe render`: one camera of a scene into image files.
#include <iostream>

#include "app/commands.h"
#include "core/error.h"
#include "core/image_io.h"
#include "render/distortion_warp.h"
#include "render/egl_context.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace loupe::app {
namespace {

struct RenderArgs {
  std::string scene, camera, out, mask_out, depth_out, ids_out, edges_out;
  std::string egl_platform = "auto";
  bool ideal = false;
};

void run_render(const RenderArgs& a) {
  const Scene scene = load_scene(a.scene);
  const Camera& camera = scene.camera(a.camera);
  auto context = EglContext::create(egl_platform_from_string(a.egl_platform));
  Renderer renderer(*context);
  RenderRequest request;
  request.color = !a.out.empty();
  request.mask = !a.mask_out.empty();
  request.depth = !a.depth_out.empty();
  request.part_ids = !a.ids_out.empty();
  request.edges = !a.edges_out.empty();
  RenderResult r = renderer.render(scene, camera, request);
  // A camera with lens distortion images the world distorted: warp every output alike.
  if (!a.ideal && camera.is_pinhole() && camera.pinhole().has_distortion()) {
    DistortionWarp(camera.pinhole(), {camera.width, camera.height}).apply_to(r, scene.background_bgr());
  }
  const std::pair<const std::string*, const cv::Mat*> outputs[] = {
      {&a.out, &r.color},     {&a.mask_out, &r.mask},   {&a.depth_out, &r.depth_mm},
      {&a.ids_out, &r.part_ids}, {&a.edges_out, &r.edges}};
  for (const auto& [path, image] : outputs) {
    if (path->empty()) continue;
    write_image_atomically(*path, *image);
    std::cout << *path << '\n';
  }
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render", "Render one camera of a scene headless into image files");
  cmd->add_option("--scene", args->scene, "Scene file (JSON, see docs/scene-format.md)")->required();
  cmd->add_option("--camera", args->camera, "Name of the scene camera to render")->required();
  cmd->add_option("--out", args->out, "Shaded colour image (PNG, 8-bit BGR)");
  cmd->add_option("--mask-out", args->mask_out, "Coverage mask (8-bit: 255 covered, 0 elsewhere)");
  cmd->add_option("--depth-out", args->depth_out, "Depth along the camera z axis in mm (32-bit float TIFF; 0 = nothing)");
  cmd->add_option("--ids-out", args->ids_out, "Part ids (16-bit PNG; 0 = background)");
  cmd->add_option("--edges-out", args->edges_out, "Silhouette and crease edges (8-bit: 255 on an edge)");
  cmd->add_option("--egl-platform", args->egl_platform, "auto, device or surfaceless")
      ->check(CLI::IsMember({"auto", "device", "surfaceless"}));
  cmd->add_flag("--ideal", args->ideal, "Skip the lens-distortion post-warp");
  cmd->callback([args, cmd] {
    if (args->out.empty() && args->mask_out.empty() && args->depth_out.empty() &&
        args->ids_out.empty() && args->edges_out.empty()) {
      throw CLI::ValidationError("render", "give at least one of --out, --mask-out, --depth-out, --ids-out, --edges-out");
    }
    (void)cmd;
    run_render(*args);
  });
}

}  // namespace loupe::app
