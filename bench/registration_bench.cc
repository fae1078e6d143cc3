// The registration servo's cost on a 2448 x 2050 CCD-3 frame of the simulated paper-002 bench:
// one update (project the rod's contour samples, test their occlusion with the ray caster,
// search the 1D profiles, solve eq 18, apply), at the first iteration (16 px search) and in
// steady-state tracking (4 px); the same with the depth-map occlusion fallback (its depth render,
// once per frame outside the update, timed separately); a whole frame's registration, in CCD-3
// alone and in CCD-3, CCD-2 and CCD-1 together (one pose, every camera's features stacked). Each
// whole registration reports its error against the bench's truth beside its time: the hole
// centre's image in CCD-3 (true camera, true pose) and, with three cameras, the hole centre's 3D
// error along CCD-3's view ray and across it.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hw/simulated_bench.h"
#include "render/egl_context.h"
#include "render/renderer.h"
#include "tracking/ray_caster.h"
#include "tracking/contour_modality.h"
#include "tracking/registration_servo.h"

namespace loupe::tracking {
namespace {

struct Fixture {
  std::unique_ptr<EglContext> context;
  std::unique_ptr<hw::SimulatedBench> bench;
  std::unique_ptr<Renderer> renderer;
  Scene nominal;
  Camera camera;
  hw::Frame frame;
  std::shared_ptr<const ContourModel> model;
  std::unique_ptr<ContourModality> contour;
  std::unique_ptr<DepthMapVisibility> depth_visibility;
  std::unique_ptr<RayCaster> caster;
  std::unique_ptr<RayCasterVisibility> cast_visibility;
  Eigen::Isometry3d start, converged;
  Eigen::Vector3d hole_in_model, true_hole;  // the hole centre datum; where it truly is (world)
  // CCD-2 and CCD-1 (the eye-to-hand cameras) beside CCD-3 for the joint registration.
  std::vector<Camera> side_cameras;
  std::vector<std::unique_ptr<ContourModality>> side_contours;
  std::vector<std::unique_ptr<RayCasterVisibility>> side_visibility;

  Fixture() {
    context = EglContext::create();
    bench = std::make_unique<hw::SimulatedBench>(
        hw::load_bench_config(std::filesystem::path(LOUPE_SOURCE_DIR) / "assets/benches/paper002.json"), context.get());
    renderer = std::make_unique<Renderer>(*context);
    nominal = bench->world().nominal_scene();
    camera = bench->world().true_camera("CCD-3");
    frame = bench->camera("CCD-3").grab();
    model = std::make_shared<const ContourModel>(ContourModel::build(*nominal.model("rod").model));
    contour = std::make_unique<ContourModality>(model, camera);
    contour->set_image(frame.image);
    start = nominal.model("rod").world_from_model;
    depth_visibility = std::make_unique<DepthMapVisibility>(camera, depth(start));
    caster = std::make_unique<RayCaster>(nominal);
    cast_visibility = std::make_unique<RayCasterVisibility>(*caster, camera);
    contour->set_visibility(cast_visibility->test());
    // The occluders' pose for every timed registration, the same whichever stop rule is timed
    // (the servo run to its iteration limit).
    RegistrationOptions thorough;
    thorough.min_image_step_px = 0.0;
    converged = register_pose({contour.get()}, start, thorough).world_from_model;
    caster->set_world_from_model(caster->model_index("rod"), converged);
    hole_in_model = nominal.model("rod").model->datum("hole_centre").point;
    true_hole = bench->world().true_scene().model("rod").world_from_model * hole_in_model;
    for (const char* name : {"CCD-2", "CCD-1"}) {
      side_cameras.push_back(bench->world().true_camera(name));
      side_contours.push_back(std::make_unique<ContourModality>(model, side_cameras.back(), ContourModalityOptions{},
                                                                std::string("rod contour in ") + name));
      side_contours.back()->set_image(bench->camera(name).grab().image);
      side_visibility.push_back(std::make_unique<RayCasterVisibility>(*caster, side_cameras.back()));
      side_contours.back()->set_visibility(side_visibility.back()->test());
    }
  }
  // How far the registered hole centre's image in CCD-3 lies from the true one (px).
  double hole_image_error_px(const Eigen::Isometry3d& registered) const {
    return (camera.project(registered * hole_in_model) - camera.project(true_hole)).norm();
  }
  cv::Mat depth(const Eigen::Isometry3d& rod) {
    Scene s = nominal;
    s.model("rod").world_from_model = rod;
    RenderRequest req;
    req.color = false;
    req.depth = true;
    return renderer->render(s, camera, req).depth_mm;
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// One update: sample, occlusion, search, solve. range(0) is the servo iteration (0: 16 px
// profiles; 10: the 4 px of steady-state tracking); range(1): 0 ray caster, 1 depth map.
void BM_RegistrationUpdate(benchmark::State& state) {
  Fixture& f = fixture();
  if (state.range(1) == 0) f.contour->set_visibility(f.cast_visibility->test());
  else f.contour->set_visibility(f.depth_visibility->test());
  const int iteration = static_cast<int>(state.range(0));
  const Eigen::Isometry3d pose = iteration == 0 ? f.start : f.converged;
  RegistrationUpdate u;
  for (auto _ : state) {
    u = registration_update({f.contour.get()}, pose, iteration);
    benchmark::DoNotOptimize(u);
  }
  state.counters["features"] = u.feature_count;
  state.counters["e_av_px"] = u.e_av_px;
}
BENCHMARK(BM_RegistrationUpdate)
    ->ArgNames({"iteration", "depth_map"})
    ->Args({0, 0})
    ->Args({10, 0})
    ->Args({0, 1})
    ->Args({10, 1})
    ->Unit(benchmark::kMicrosecond);

// The servo's options: range(0) 1 as by default, 0 without the stop on the image step (the
// servo before it, which ran to the iteration limit here).
RegistrationOptions servo_options(const benchmark::State& state) {
  RegistrationOptions o;
  if (state.range(0) == 0) o.min_image_step_px = 0.0;
  return o;
}

// A whole frame: the servo from the nominal pose until it stops.
void BM_RegisterFrame(benchmark::State& state) {
  Fixture& f = fixture();
  f.contour->set_visibility(f.cast_visibility->test());
  const RegistrationOptions o = servo_options(state);
  RegistrationResult r;
  for (auto _ : state) {
    r = register_pose({f.contour.get()}, f.start, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["iterations"] = r.iterations;
  state.counters["e_av_px"] = r.e_av_px;
  state.counters["features"] = r.inlier_count;
  state.counters["hole_error_px"] = f.hole_image_error_px(r.world_from_model);
}
BENCHMARK(BM_RegisterFrame)->ArgName("image_step_stop")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The three cameras' frames registered together from the nominal pose, until the servo stops.
void BM_RegisterFrameInThreeCameras(benchmark::State& state) {
  Fixture& f = fixture();
  f.contour->set_visibility(f.cast_visibility->test());
  const std::vector<RegistrationModality*> modalities{f.contour.get(), f.side_contours[0].get(),
                                                      f.side_contours[1].get()};
  const RegistrationOptions o = servo_options(state);
  RegistrationResult r;
  for (auto _ : state) {
    r = register_pose(modalities, f.start, o);
    benchmark::DoNotOptimize(r);
  }
  std::map<std::string, int> per_camera;
  for (const FeatureResidual& x : r.residuals) per_camera[x.modality] += x.weight > 0;
  const Eigen::Vector3d err = r.world_from_model * f.hole_in_model - f.true_hole;
  const Eigen::Vector3d ray = (f.true_hole - f.camera.cam_from_world.inverse().translation()).normalized();
  state.counters["iterations"] = r.iterations;
  state.counters["e_av_px"] = r.e_av_px;
  state.counters["ccd3_features"] = per_camera["contour"];
  state.counters["ccd2_features"] = per_camera["rod contour in CCD-2"];
  state.counters["ccd1_features"] = per_camera["rod contour in CCD-1"];
  state.counters["along_ccd3_um"] = 1000 * err.dot(ray);
  state.counters["across_ccd3_um"] = 1000 * (err - err.dot(ray) * ray).norm();
}
BENCHMARK(BM_RegisterFrameInThreeCameras)->ArgName("image_step_stop")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The occlusion fallback's depth render (once per frame, outside the update).
void BM_DepthRenderForVisibility(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) {
    cv::Mat d = f.depth(f.converged);
    benchmark::DoNotOptimize(d.data);
  }
}
BENCHMARK(BM_DepthRenderForVisibility)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace
}  // namespace loupe::tracking

BENCHMARK_MAIN();
