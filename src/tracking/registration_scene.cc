// Registration of one scene model in one image: see registration_scene.h.
#include "tracking/registration_scene.h"

#include "core/error.h"
#include "core/log.h"

namespace loupe::tracking {

void SceneRegistrationOptions::check() const {
  contour_model.check();
  contour.check();
  servo.check();
  visibility.check();
  ray_cast.check();
  if (max_rounds < 1) throw Error("scene registration options: max_rounds must be >= 1");
  if (!(round_tolerance_mm >= 0)) throw Error("scene registration options: round_tolerance_mm must be >= 0");
}

RegistrationResult register_scene_model(const Scene& scene, const std::string& camera_name,
                                        const std::string& model_name, const cv::Mat& image,
                                        Renderer* renderer, const SceneRegistrationOptions& o) {
  o.check();
  const Camera& camera = scene.camera(camera_name);
  const SceneModel& target = scene.model(model_name);
  auto contour_model = std::make_shared<const ContourModel>(ContourModel::build(*target.model, o.contour_model));
  ContourModality contour(contour_model, camera, o.contour, model_name + " contour");
  contour.set_image(image);
  if (o.occlusion == Occlusion::kDepthRender && renderer == nullptr)
    throw Error("scene registration: depth-render occlusion needs a renderer");
  Scene working = scene;
  std::unique_ptr<RayCaster> caster;
  std::unique_ptr<RayCasterVisibility> cast_visibility;
  int caster_index = -1;
  if (o.occlusion == Occlusion::kRayCast) {
    caster = std::make_unique<RayCaster>(scene);
    caster_index = caster->model_index(model_name);
    cast_visibility = std::make_unique<RayCasterVisibility>(*caster, camera, o.ray_cast);
    contour.set_visibility(cast_visibility->test());
  }
  Eigen::Isometry3d pose = target.world_from_model;
  RegistrationResult result;
  int iterations = 0;
  for (int round = 0; round < o.max_rounds; ++round) {
    if (caster) {
      caster->set_world_from_model(caster_index, pose);
      result = register_pose({&contour}, pose, o.servo);
    } else if (o.occlusion == Occlusion::kDepthRender) {
      working.model(model_name).world_from_model = pose;
      RenderRequest req;
      req.color = false;
      req.depth = true;
      DepthMapVisibility vis(camera, renderer->render(working, camera, req).depth_mm, o.visibility);
      contour.set_visibility(vis.test());
      result = register_pose({&contour}, pose, o.servo);
      contour.set_visibility({});
    } else {
      result = register_pose({&contour}, pose, o.servo);
    }
    iterations += result.iterations;
    const double moved = (result.world_from_model.translation() - pose.translation()).norm();
    LOUPE_LOG(kDebug, "registration round " << round << ": e_av " << result.e_av_px << " px, " << result.iterations
                                            << " iterations, moved " << moved * 1000 << " um");
    if (result.lost) break;
    pose = result.world_from_model;
    if (o.occlusion == Occlusion::kNone || moved < o.round_tolerance_mm) break;
  }
  result.iterations = iterations;  // over all rounds
  return result;
}

}  // namespace loupe::tracking
