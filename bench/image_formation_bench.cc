// Simulated frame time of every camera of the two example scenes at their 2448 x 2050: image
// formation alone (defocus blur, illumination, vignetting, distortion, noise, 8 bits) and render +
// image formation, each with OpenCV on one thread and on all of them.
#include <benchmark/benchmark.h>

#include <memory>
#include <opencv2/core.hpp>
#include <string>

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

void register_all() {
  Fixture& f = fixture();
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
