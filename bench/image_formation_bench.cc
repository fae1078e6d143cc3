// Simulated frame time of every camera of the two example scenes at their 2448 x 2050: image
// formation alone (defocus blur, illumination, vignetting, distortion, noise, 8 bits) and render +
// image formation, each with OpenCV on one thread and on all of them; and each scene's cameras
// formed in turn, as a procedure grabs them.
#include <benchmark/benchmark.h>

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hw/image_formation.h"
#include "render/egl_context.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace loupe::hw {
namespace {

struct Fixture {
  std::unique_ptr<EglContext> context = EglContext::create();
  Renderer renderer{*context};
  Scene paper000 = load_scene(std::string(LOUPE_SOURCE_DIR) + "/assets/scenes/paper000.json");
  Scene paper002 = load_scene(std::string(LOUPE_SOURCE_DIR) + "/assets/scenes/paper002.json");
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// The side views of paper 000 are back-lit; its top view and paper 002's cameras ring-lit.
ImagingOptions options_for(const std::string& camera) {
  ImagingOptions o;
  if (camera == "C2" || camera == "C3") o.illumination = Illumination::kBackLight;
  return o;
}

RenderRequest request() {
  RenderRequest r;
  r.color = r.depth = r.mask = true;
  return r;
}

class OpenCvThreads {
 public:
  explicit OpenCvThreads(int n) : saved_(cv::getNumThreads()) { cv::setNumThreads(n); }
  ~OpenCvThreads() { cv::setNumThreads(saved_); }

 private:
  int saved_;
};

void form_only(benchmark::State& state, const Scene* scene, std::string name, int threads) {
  Fixture& f = fixture();
  const Camera& camera = scene->camera(name);
  RenderResult r;
  f.renderer.render_into(*scene, camera, request(), r);
  const ImageFormer former(camera, options_for(name));
  OpenCvThreads t(threads);
  // Warm-up: the blur's work buffers are allocated (and page-faulted in) on the first frame.
  benchmark::DoNotOptimize(former.form(r, 0).data);
  std::uint64_t frame = 1;
  for (auto _ : state) benchmark::DoNotOptimize(former.form(r, frame++).data);
  state.SetLabel(f.context->description());
}

void render_and_form(benchmark::State& state, const Scene* scene, std::string name, int threads) {
  Fixture& f = fixture();
  const Camera& camera = scene->camera(name);
  RenderResult r;
  f.renderer.render_into(*scene, camera, request(), r);  // warm-up
  const ImageFormer former(camera, options_for(name));
  OpenCvThreads t(threads);
  benchmark::DoNotOptimize(former.form(r, 0).data);  // warm-up, as above
  std::uint64_t frame = 1;
  for (auto _ : state) {
    f.renderer.render_into(*scene, camera, request(), r);
    benchmark::DoNotOptimize(former.form(r, frame++).data);
  }
  state.SetLabel(f.context->description());
}

// A procedure's pattern: each camera of the scene in turn (paper 000: C1, C2, C3), so that the
// work images of one camera's layers are not those of the next. Time per frame.
void cameras_in_turn(benchmark::State& state, const Scene* scene) {
  Fixture& f = fixture();
  std::vector<RenderResult> renders(scene->cameras.size());
  std::vector<ImageFormer> formers;
  for (std::size_t i = 0; i < scene->cameras.size(); ++i) {
    const Camera& camera = scene->cameras[i];
    RenderRequest r = request();
    r.coverage = true;  // as SimulatedCamera::grab asks
    f.renderer.render_into(*scene, camera, r, renders[i]);
    formers.emplace_back(camera, options_for(camera.name));
  }
  OpenCvThreads t(1);
  for (std::size_t i = 0; i < formers.size(); ++i) benchmark::DoNotOptimize(formers[i].form(renders[i], 0).data);
  std::uint64_t frame = 1;
  for (auto _ : state) {
    const std::size_t i = frame % formers.size();
    benchmark::DoNotOptimize(formers[i].form(renders[i], frame++).data);
  }
  state.SetLabel(std::to_string(formers.size()) + " cameras in turn, ms per frame");
}

void register_all() {
  Fixture& f = fixture();
  benchmark::RegisterBenchmark("BM_ImageFormationCamerasInTurn/paper000/1thread", cameras_in_turn, &f.paper000)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_ImageFormationCamerasInTurn/paper002/1thread", cameras_in_turn, &f.paper002)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  for (const Scene* scene : {&f.paper000, &f.paper002}) {
    for (const Camera& camera : scene->cameras) {
      for (int threads : {1, 0}) {
        const std::string suffix = camera.name + (threads == 1 ? "/1thread" : "/all_threads");
        benchmark::RegisterBenchmark(("BM_ImageFormation/" + suffix).c_str(), form_only, scene, camera.name,
                                     threads == 1 ? 1 : cv::getNumberOfCPUs())
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
        benchmark::RegisterBenchmark(("BM_RenderAndForm/" + suffix).c_str(), render_and_form, scene,
                                     camera.name, threads == 1 ? 1 : cv::getNumberOfCPUs())
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      }
    }
  }
}

}  // namespace
}  // namespace loupe::hw

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  loupe::hw::register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
