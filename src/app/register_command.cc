// `loupe register`: registers one model of a scene in a camera image, or in several cameras'
// images at once (the registration servo of paper 002 with the contour modality), starting from
// the model's pose in the scene.
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "app/commands.h"
#include "core/error.h"
#include "core/json_reader.h"
#include "core/log.h"
#include "render/egl_context.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "tracking/registration_scene.h"

namespace loupe::app {
namespace {

struct RegisterArgs {
  std::string scene, model, out;
  std::vector<std::string> cameras, images;  // pairs, in order
  std::string egl_platform = "auto";
  int max_iterations = 30;
  double e_av_bound_px = 0.05;
  double search_radius_px = 16.0;
  std::string occlusion = "raycast";
};

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

void run_register(const RegisterArgs& a) {
  const Scene scene = load_scene(a.scene);
  if (a.cameras.size() != a.images.size()) {
    throw Error("--camera given " + std::to_string(a.cameras.size()) + " times, --image " +
                std::to_string(a.images.size()) + " times: give one --image per --camera, in the same order");
  }
  for (const std::string& c : a.cameras) scene.camera(c);  // throws naming the cameras there are
  scene.model(a.model);                                      // likewise for the model
  std::vector<tracking::RegistrationView> views;
  for (std::size_t i = 0; i < a.cameras.size(); ++i) {
    const Camera& camera = scene.camera(a.cameras[i]);
    const std::string& file = a.images[i];
    if (!std::filesystem::exists(file)) throw Error("--image " + file + ": no such file");
    const cv::Mat image = cv::imread(file, cv::IMREAD_UNCHANGED);
    if (image.empty()) throw Error("--image " + file + ": not an image OpenCV can read");
    if (image.cols != camera.width || image.rows != camera.height) {
      throw Error("--image " + file + ": " + std::to_string(image.cols) + " x " + std::to_string(image.rows) +
                  ", camera " + camera.name + " is " + std::to_string(camera.width) + " x " +
                  std::to_string(camera.height));
    }
    views.push_back({a.cameras[i], image});
  }
  tracking::SceneRegistrationOptions o;
  o.servo.max_iterations = a.max_iterations;
  o.servo.e_av_bound_px = a.e_av_bound_px;
  o.contour.search_radius_px = a.search_radius_px;
  o.contour.min_search_radius_px = std::min(o.contour.min_search_radius_px, a.search_radius_px);
  o.occlusion = a.occlusion == "raycast" ? tracking::Occlusion::kRayCast
                : a.occlusion == "depth" ? tracking::Occlusion::kDepthRender
                                         : tracking::Occlusion::kNone;
  std::unique_ptr<EglContext> context;
  std::unique_ptr<Renderer> renderer;
  if (o.occlusion == tracking::Occlusion::kDepthRender) {
    context = EglContext::create(egl_platform_from_string(a.egl_platform));
    renderer = std::make_unique<Renderer>(*context);
  }
  const tracking::RegistrationResult r =
      tracking::register_scene_model_in_views(scene, views, a.model, renderer.get(), o);
  nlohmann::json j;
  j["model"] = a.model;
  if (a.cameras.size() == 1) j["camera"] = a.cameras[0];
  j["cameras"] = a.cameras;
  j["world_from_model"] = matrix_json(r.world_from_model.matrix());
  j["e_av_px"] = r.e_av_px;
  j["iterations"] = r.iterations;
  j["converged"] = r.converged;
  j["stop_reason"] = r.stop_reason;
  j["lost"] = r.lost;
  j["lost_reason"] = r.lost_reason;
  j["features"] = r.feature_count;
  j["inliers"] = r.inlier_count;
  j["observable_dofs"] = r.rank;
  j["covariance_twist"] = matrix_json(r.covariance);
  j["covariance_note"] = "twist (v_x, v_y, v_z mm, w_x, w_y, w_z rad) about the model origin, world frame";
  nlohmann::json res = nlohmann::json::array();
  nlohmann::json inliers_per_camera = nlohmann::json::object();
  for (const std::string& c : a.cameras) inliers_per_camera[c] = 0;
  for (const auto& f : r.residuals) {
    res.push_back({{"modality", f.modality}, {"feature", f.feature}, {"residual_px", f.residual_px}, {"weight", f.weight}});
    if (f.weight <= 0) continue;
    for (const std::string& c : a.cameras) {
      if (a.cameras.size() == 1 || f.modality == a.model + " contour in " + c) inliers_per_camera[c] = inliers_per_camera[c].get<int>() + 1;
    }
  }
  j["inliers_per_camera"] = inliers_per_camera;
  j["residuals"] = res;
  write_file_atomically(a.out, j.dump(1) + "\n");
  std::cout << a.out << '\n';
  if (r.lost) LOUPE_LOG(kWarn, "registration of " << a.model << " lost: " << r.lost_reason);
}

}  // namespace

void add_register_command(CLI::App& app) {
  auto a = std::make_shared<RegisterArgs>();
  CLI::App* cmd = app.add_subcommand(
      "register", "Register a scene model in a camera image (contour modality), from its pose in the scene");
  cmd->add_option("--scene", a->scene, "Scene file (JSON, see docs/scene-format.md)")->required();
  cmd->add_option("--camera", a->cameras,
                  "Name of the scene camera that took the image; repeat --camera and --image to register in "
                  "several cameras at once (one pose from all their features)")
      ->required();
  cmd->add_option("--image", a->images, "The camera image (8-bit grey or BGR, or 16-bit grey), one per --camera")
      ->required();
  cmd->add_option("--model", a->model, "Name of the scene model to register")->required();
  cmd->add_option("--out", a->out, "Result (JSON): world_from_model, e_av_px, iterations, converged, ...")->required();
  cmd->add_option("--max-iterations", a->max_iterations, "Servo iterations per round")->check(CLI::Range(1, 1000));
  cmd->add_option("--e-av-bound-px", a->e_av_bound_px, "Stop when e_av (eq 19) falls below this")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--search-radius-px", a->search_radius_px, "Edge search half-length at the first iteration")
      ->check(CLI::Range(1.0, 64.0));
  cmd->add_option("--occlusion", a->occlusion,
                  "Hidden contour samples: raycast (Embree, default), depth (one OpenGL depth render per round) or none")
      ->check(CLI::IsMember({"raycast", "depth", "none"}));
  cmd->add_option("--egl-platform", a->egl_platform, "auto, device or surfaceless (with --occlusion depth)")
      ->check(CLI::IsMember({"auto", "device", "surfaceless"}));
  cmd->callback([a] { run_register(*a); });
}

}  // namespace loupe::app
