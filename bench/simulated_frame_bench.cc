// A simulated frame as the procedures get it: every camera of the two example benches
// (assets/benches, their imaging settings, coverage for sub-pixel silhouettes), one OpenCV thread.
// BM_Grab is render + image formation (SimulatedCamera::grab); BM_Form is the formation of one
// fixed rendering; BM_Stage/<stage> splits the formation into its stages, so that a figure can be
// told from where its time goes.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "hw/bench_config.h"
#include "hw/image_formation.h"
#include "hw/simulated_bench.h"
#include "render/egl_context.h"
#include "render/renderer.h"

namespace loupe::hw {
namespace {

struct BenchCase {
  std::unique_ptr<SimulatedBench> bench;
  std::map<std::string, ImagingOptions> options;
};

struct Fixture {
  std::unique_ptr<EglContext> context = EglContext::create();
  std::unique_ptr<Renderer> renderer = std::make_unique<Renderer>(*context);
  std::map<std::string, BenchCase> benches;

  BenchCase& bench(const std::string& name) {
    BenchCase& b = benches[name];
    if (b.bench) return b;
    const BenchConfig config =
        load_bench_config(std::string(LOUPE_SOURCE_DIR) + "/assets/benches/" + name + ".json");
    b.bench = std::make_unique<SimulatedBench>(config, context.get());
    for (const Camera& cam : config.nominal.cameras) b.options[cam.name] = imaging_options_for(config, cam.name);
    return b;
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

class OneOpenCvThread {
 public:
  OneOpenCvThread() : saved_(cv::getNumThreads()) { cv::setNumThreads(1); }
  ~OneOpenCvThread() { cv::setNumThreads(saved_); }

 private:
  int saved_;
};

RenderResult rendering_of(BenchCase& b, const std::string& camera, const ImagingOptions& o) {
  const Scene scene = b.bench->world().true_scene();
  RenderRequest request;
  request.color = o.illumination == Illumination::kRingLight;
  request.depth = request.mask = request.coverage = true;
  RenderResult r;
  fixture().renderer->render_into(scene, scene.camera(camera), request, r);
  return r;
}

void grab(benchmark::State& state, std::string bench, std::string camera) {
  BenchCase& b = fixture().bench(bench);
  CameraDevice& device = b.bench->camera(camera);
  OneOpenCvThread t;
  benchmark::DoNotOptimize(device.grab().image.data);  // warm-up: maps, buffers
  for (auto _ : state) benchmark::DoNotOptimize(device.grab().image.data);
}

void form(benchmark::State& state, std::string bench, std::string camera) {
  BenchCase& b = fixture().bench(bench);
  const ImagingOptions& o = b.options.at(camera);
  const RenderResult r = rendering_of(b, camera, o);
  const ImageFormer former(b.bench->world().true_camera(camera), o);
  OneOpenCvThread t;
  benchmark::DoNotOptimize(former.form(r, 0).data);
  std::uint64_t frame = 1;
  for (auto _ : state) benchmark::DoNotOptimize(former.form(r, frame++).data);
}

// The stages of ImageFormer::form on their own (the blur without the coverage extension, which
// is part of "radiance" here).
void stage(benchmark::State& state, std::string bench, std::string camera, std::string which) {
  BenchCase& b = fixture().bench(bench);
  const ImagingOptions& o = b.options.at(camera);
  const RenderResult r = rendering_of(b, camera, o);
  const Camera truth = b.bench->world().true_camera(camera);
  const ImageFormer former(truth, o);
  OneOpenCvThread t;
  if (which == "radiance") {
    for (auto _ : state) benchmark::DoNotOptimize(former.radiance(r).data);
  } else if (which == "autofocus") {
    ImagingOptions autofocus = o;
    autofocus.focus_distance_mm.reset();
    const ImageFormer af(truth, autofocus);
    for (auto _ : state) benchmark::DoNotOptimize(af.focus_mm(r));
  } else if (which == "blur" || which == "blur_same_surface") {
    const cv::Mat light = former.radiance(r);
    const DefocusModel model = defocus_model(truth, o, former.focus_mm(r));
    cv::Mat coc(light.size(), CV_32FC1, cv::Scalar(0));
    for (int y = 0; y < coc.rows; ++y)
      for (int x = 0; x < coc.cols; ++x)
        if (r.mask.at<std::uint8_t>(y, x)) coc.at<float>(y, x) = static_cast<float>(model.signed_coc_px(r.depth_mm.at<float>(y, x)));
    DefocusBlurOptions blur = o.blur;
    blur.in_focus_sigma_px = model.in_focus_sigma_px;
    if (which == "blur_same_surface") blur.same_surface_levels = 3;  // silhouettes where a thin lens puts them
    const float background = static_cast<float>(
        o.illumination == Illumination::kBackLight ? o.back_light_level : o.background_level);
    // Into one image kept between frames, as ImageFormer::form does: a fresh 20 MB image per
    // call cost 40 ms of page faults here (C1), which the formation never pays.
    cv::Mat blurred;
    defocus_blur(light, coc, r.mask, background, blur, r.coverage, blurred);
    for (auto _ : state) {
      defocus_blur(light, coc, r.mask, background, blur, r.coverage, blurred);
      benchmark::DoNotOptimize(blurred.data);
    }
  } else if (which == "sensor") {
    cv::Mat electrons(r.depth_mm.size(), CV_32FC1, cv::Scalar(0.5 * o.exposure * o.sensor.full_well_e));
    std::uint64_t frame = 0;
    for (auto _ : state) benchmark::DoNotOptimize(expose_sensor(electrons, o.sensor, o.seed, frame++).data);
  }
}

void register_all() {
  const std::map<std::string, std::vector<std::string>> cameras = {{"paper000", {"C1", "C2", "C3"}},
                                                                   {"paper002", {"CCD-1", "CCD-2", "CCD-3"}}};
  for (const auto& [bench, names] : cameras) {
    for (const std::string& camera : names) {
      const std::string id = bench + "/" + camera;
      benchmark::RegisterBenchmark(("BM_Grab/" + id).c_str(), grab, bench, camera)
          ->Unit(benchmark::kMillisecond)->UseRealTime();
      benchmark::RegisterBenchmark(("BM_Form/" + id).c_str(), form, bench, camera)
          ->Unit(benchmark::kMillisecond)->UseRealTime();
      for (const char* s : {"radiance", "autofocus", "blur", "blur_same_surface", "sensor"})
        benchmark::RegisterBenchmark(("BM_Stage/" + std::string(s) + "/" + id).c_str(), stage, bench, camera, s)
            ->Unit(benchmark::kMillisecond)->UseRealTime();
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
