// Headless render and read-back of the paper-002 scene at the cameras' 2448 x 2050, per output,
// on whatever EGL gives this machine (llvmpipe without a GPU). The label names the renderer.
#include <benchmark/benchmark.h>

#include <memory>

#include "render/distortion_warp.h"
#include "render/egl_context.h"
#include "render/gl.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace loupe {
namespace {

struct Fixture {
  std::unique_ptr<EglContext> context = EglContext::create();
  Renderer renderer{*context};
  Scene scene = load_scene(std::string(LOUPE_SOURCE_DIR) + "/assets/scenes/paper002.json");
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void run(benchmark::State& state, const std::string& camera_name, RenderRequest request) {
  Fixture& f = fixture();
  const Camera& camera = f.scene.camera(camera_name);
  RenderResult r;
  f.renderer.render_into(f.scene, camera, request, r);  // warm-up: meshes, framebuffers, images
  for (auto _ : state) {
    f.renderer.render_into(f.scene, camera, request, r);
    glFinish();  // count the drawing even when nothing is read back
    benchmark::DoNotOptimize(r.color.data);
  }
  state.SetLabel(f.context->description());
  state.counters["Mpx/s"] = benchmark::Counter(static_cast<double>(camera.width) * camera.height * 1e-6,
                                               benchmark::Counter::kIsIterationInvariantRate);
}

RenderRequest only(bool color, bool depth, bool mask, bool ids, bool edges) {
  RenderRequest r;
  r.color = color;
  r.depth = depth;
  r.mask = mask;
  r.part_ids = ids;
  r.edges = edges;
  return r;
}

void BM_DrawOnly(benchmark::State& s) { run(s, "CCD-3", only(false, false, false, false, false)); }
void BM_Color(benchmark::State& s) { run(s, "CCD-3", only(true, false, false, false, false)); }
void BM_Depth(benchmark::State& s) { run(s, "CCD-3", only(false, true, false, false, false)); }
void BM_Mask(benchmark::State& s) { run(s, "CCD-3", only(false, false, true, false, false)); }
void BM_Edges(benchmark::State& s) { run(s, "CCD-3", only(false, false, false, false, true)); }
void BM_ColorDepthMask(benchmark::State& s) { run(s, "CCD-3", only(true, true, true, false, false)); }
void BM_Everything(benchmark::State& s) { run(s, "CCD-3", only(true, true, true, true, true)); }
void BM_ColorDepthMask_TopCamera(benchmark::State& s) { run(s, "CCD-1", only(true, true, true, false, false)); }

void BM_DistortionWarpColor(benchmark::State& state) {
  Fixture& f = fixture();
  const Camera& camera = f.scene.camera("CCD-3");
  const DistortionWarp warp(camera.pinhole(), {camera.width, camera.height});
  const RenderResult r = f.renderer.render(f.scene, camera);
  for (auto _ : state) benchmark::DoNotOptimize(warp.apply(r.color));
}

void BM_DistortionWarpMaps(benchmark::State& state) {
  const Camera& camera = fixture().scene.camera("CCD-3");
  for (auto _ : state) {
    DistortionWarp warp(camera.pinhole(), {camera.width, camera.height});
    benchmark::DoNotOptimize(warp);
  }
}

BENCHMARK(BM_DrawOnly)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Color)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Depth)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Mask)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Edges)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ColorDepthMask)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Everything)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ColorDepthMask_TopCamera)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistortionWarpColor)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DistortionWarpMaps)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace loupe


BENCHMARK_MAIN();
