// Registration of one scene model in one or several camera images: see registration_scene.h.
#include "tracking/registration_scene.h"

#include <memory>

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

namespace {

RegistrationResult register_in_views(const Scene& scene, const std::vector<RegistrationView>& views,
                                     const std::string& model_name, Renderer* renderer,
                                     const SceneRegistrationOptions& o, bool one_camera_names) {
  o.check();
  if (views.empty()) throw Error("scene registration of '" + model_name + "': no camera views");
  for (std::size_t i = 0; i < views.size(); ++i) {
    scene.camera(views[i].camera);  // throws naming the cameras there are
    for (std::size_t j = 0; j < i; ++j) {
      if (views[j].camera == views[i].camera) {
        throw Error("scene registration of '" + model_name + "': camera '" + views[i].camera + "' given twice");
      }
    }
  }
  const SceneModel& target = scene.model(model_name);
  auto contour_model = std::make_shared<const ContourModel>(ContourModel::build(*target.model, o.contour_model));
  std::vector<std::unique_ptr<ContourModality>> contours;
  std::vector<RegistrationModality*> modalities;
  for (const RegistrationView& v : views) {
    const std::string name = one_camera_names ? model_name + " contour" : model_name + " contour in " + v.camera;
    contours.push_back(std::make_unique<ContourModality>(contour_model, scene.camera(v.camera), o.contour, name));
    contours.back()->set_image(v.image);
    modalities.push_back(contours.back().get());
  }
  if (o.occlusion == Occlusion::kDepthRender && renderer == nullptr)
    throw Error("scene registration: depth-render occlusion needs a renderer");
  Scene working = scene;
  std::unique_ptr<RayCaster> caster;
  std::vector<std::unique_ptr<RayCasterVisibility>> cast_visibility;
  int caster_index = -1;
  if (o.occlusion == Occlusion::kRayCast) {
    caster = std::make_unique<RayCaster>(scene);
    caster_index = caster->model_index(model_name);
    for (const auto& c : contours) {
      cast_visibility.push_back(std::make_unique<RayCasterVisibility>(*caster, c->camera(), o.ray_cast));
      c->set_visibility(cast_visibility.back()->test());
    }
  }
  Eigen::Isometry3d pose = target.world_from_model;
  RegistrationResult result;
  int iterations = 0;
  for (int round = 0; round < o.max_rounds; ++round) {
    if (caster) {
      caster->set_world_from_model(caster_index, pose);
      result = register_pose(modalities, pose, o.servo, iterations);
    } else if (o.occlusion == Occlusion::kDepthRender) {
      working.model(model_name).world_from_model = pose;
      RenderRequest req;
      req.color = false;
      req.depth = true;
      std::vector<std::unique_ptr<DepthMapVisibility>> depth_visibility;
      for (const auto& c : contours) {
        depth_visibility.push_back(std::make_unique<DepthMapVisibility>(
            c->camera(), renderer->render(working, c->camera(), req).depth_mm, o.visibility));
        c->set_visibility(depth_visibility.back()->test());
      }
      result = register_pose(modalities, pose, o.servo, iterations);
      for (const auto& c : contours) c->set_visibility({});
    } else {
      result = register_pose(modalities, pose, o.servo);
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

}  // namespace

RegistrationResult register_scene_model(const Scene& scene, const std::string& camera_name,
                                        const std::string& model_name, const cv::Mat& image,
                                        Renderer* renderer, const SceneRegistrationOptions& o) {
  return register_in_views(scene, {{camera_name, image}}, model_name, renderer, o, true);
}

RegistrationResult register_scene_model_in_views(const Scene& scene, const std::vector<RegistrationView>& views,
                                                 const std::string& model_name, Renderer* renderer,
                                                 const SceneRegistrationOptions& o) {
  return register_in_views(scene, views, model_name, renderer, o, views.size() == 1);
}

}  // namespace loupe::tracking
