// The registration servo's cost on a 2448 x 2050 CCD-3 frame of the simulated paper-002 bench:
// one update (project the rod's contour samples, test their occlusion with the ray caster,
// search the 1D profiles, solve eq 18, apply), at the first iteration (16 px search) and in
// steady-state tracking (4 px); the same with the depth-map occlusion fallback (its depth render,
// once per frame outside the update, timed separately); a whole frame's registration.
#include <benchmark/benchmark.h>

#include <memory>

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
    converged = register_pose({contour.get()}, start).world_from_model;
    caster->set_world_from_model(caster->model_index("rod"), converged);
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

// A whole frame: the servo from the nominal pose until it stops.
void BM_RegisterFrame(benchmark::State& state) {
  Fixture& f = fixture();
  f.contour->set_visibility(f.cast_visibility->test());
  RegistrationResult r;
  for (auto _ : state) {
    r = register_pose({f.contour.get()}, f.start);
    benchmark::DoNotOptimize(r);
  }
  state.counters["iterations"] = r.iterations;
  state.counters["e_av_px"] = r.e_av_px;
}
BENCHMARK(BM_RegisterFrame)->Unit(benchmark::kMillisecond);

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
