// Embree ray casting throughput (Mrays/s, one thread) on a 100k-triangle model: a finely
// tessellated sphere of radius 1 mm filling most of a 512 x 512 pinhole image.
//   Coherent:   every pixel of the image in 4 x 4 tiles (cast_grid), packets of 16 (rtcIntersect16)
//               or one by one (rtcIntersect1).
//   Incoherent: rays between random points around the sphere (cast_rays).
//   Visibility: 300 random points of the sphere's surface seen by the camera (rtcOccluded16).
// Each benchmark counts all rays, hits and misses (the hit ratio is reported); "Mrays" is a rate
// per CPU second of the calling thread (the only one casting), shown as Mrays=N/s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <random>

#include "render/model.h"
#include "render/scene.h"
#include "tracking/ray_caster.h"

namespace {

using loupe::Camera;
using loupe::Model;
using loupe::Part;
using loupe::PinholeIntrinsics;
using loupe::Ray;
using loupe::SceneModel;
using loupe::tracking::BatchOptions;
using loupe::tracking::PixelGrid;
using loupe::tracking::RayCaster;
using loupe::tracking::RayCasterOptions;
using loupe::tracking::RayHit;

// A UV sphere: `slices` around, `stacks` from pole to pole; 2 * slices * (stacks - 1) triangles.
std::shared_ptr<Model> make_sphere(int slices, int stacks) {
  Part part;
  part.name = "sphere";
  for (int j = 0; j <= stacks; ++j) {
    const double theta = std::numbers::pi * j / stacks;
    for (int i = 0; i < slices; ++i) {
      const double phi = 2 * std::numbers::pi * i / slices;
      const Eigen::Vector3f p(static_cast<float>(std::sin(theta) * std::cos(phi)),
                              static_cast<float>(std::sin(theta) * std::sin(phi)),
                              static_cast<float>(std::cos(theta)));
      part.positions.push_back(p);
      part.normals.push_back(p);
    }
  }
  auto at = [&](int j, int i) { return static_cast<std::uint32_t>(j * slices + (i % slices)); };
  for (int j = 0; j < stacks; ++j) {
    for (int i = 0; i < slices; ++i) {
      if (j > 0) part.indices.insert(part.indices.end(), {at(j, i), at(j + 1, i), at(j, i + 1)});
      if (j < stacks - 1) part.indices.insert(part.indices.end(), {at(j, i + 1), at(j + 1, i), at(j + 1, i + 1)});
    }
  }
  auto model = std::make_shared<Model>();
  model->name = "sphere";
  model->parts.push_back(std::move(part));
  return model;
}

struct Fixture {
  std::shared_ptr<Model> sphere = make_sphere(224, 225);  // 100 352 triangles
  Camera camera;
  std::unique_ptr<RayCaster> caster;
  std::unique_ptr<RayCaster> caster_float;

  Fixture() {
    camera.name = "bench";
    camera.width = 512;
    camera.height = 512;
    // 10 mm in front of the sphere, its disc 90 % of the image height across.
    const double f = 0.9 * 512 / 2 * std::sqrt(10.0 * 10.0 - 1.0);
    camera.intrinsics = PinholeIntrinsics{f, f, 0.0, 255.5, 255.5, {0, 0, 0, 0, 0}};
    camera.cam_from_world = Eigen::Isometry3d::Identity();
    camera.cam_from_world.translation() = Eigen::Vector3d(0, 0, 10);
    camera.near_mm = 1;
    camera.far_mm = 100;
    SceneModel sm;
    sm.name = "sphere";
    sm.model = sphere;
    caster = std::make_unique<RayCaster>(std::vector<SceneModel>{sm});
    RayCasterOptions no_refine;
    no_refine.refine_in_double = false;
    caster_float = std::make_unique<RayCaster>(std::vector<SceneModel>{sm}, no_refine);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void report(benchmark::State& state, std::size_t rays_per_iteration, const std::vector<RayHit>& last) {
  state.counters["Mrays"] = benchmark::Counter(static_cast<double>(rays_per_iteration) * 1e-6,
                                                 benchmark::Counter::kIsIterationInvariantRate);
  std::size_t hits = 0;
  for (const auto& h : last) hits += h.hit ? 1 : 0;
  state.counters["hit_ratio"] = static_cast<double>(hits) / static_cast<double>(last.size());
  state.counters["triangles"] = static_cast<double>(fixture().sphere->triangle_count());
}

void BM_CoherentImage(benchmark::State& state) {
  Fixture& f = fixture();
  const bool packets = state.range(0) != 0;
  const bool refine = state.range(1) != 0;
  const RayCaster& caster = refine ? *f.caster : *f.caster_float;
  const PixelGrid grid = PixelGrid::full_image(f.camera);
  BatchOptions options;
  options.packets = packets;
  std::vector<RayHit> hits;
  for (auto _ : state) {
    hits = caster.cast_grid(f.camera, grid, options);
    benchmark::DoNotOptimize(hits.data());
  }
  report(state, hits.size(), hits);
  state.SetLabel(std::string(packets ? "rtcIntersect16 4x4 tiles" : "rtcIntersect1") +
                 (refine ? ", double refine" : ", float"));
}
BENCHMARK(BM_CoherentImage)->ArgsProduct({{1, 0}, {1, 0}})->Unit(benchmark::kMillisecond);

std::vector<Ray> random_rays(int count) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Ray> rays;
  rays.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d from = 3.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d to = 0.8 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    rays.push_back({from, (to - from).normalized()});
  }
  return rays;
}

void BM_IncoherentRays(benchmark::State& state) {
  Fixture& f = fixture();
  const bool packets = state.range(0) != 0;
  const auto rays = random_rays(1 << 16);
  BatchOptions options;
  options.packets = packets;
  std::vector<RayHit> hits;
  for (auto _ : state) {
    hits = f.caster->cast_rays(rays, 0.0, 1e3, options);
    benchmark::DoNotOptimize(hits.data());
  }
  report(state, hits.size(), hits);
  state.SetLabel(packets ? "rtcIntersect16" : "rtcIntersect1");
}
BENCHMARK(BM_IncoherentRays)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Visibility300Points(benchmark::State& state) {
  Fixture& f = fixture();
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 300; ++i) points.push_back(Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
  std::vector<std::uint8_t> out(points.size());
  for (auto _ : state) {
    f.caster->visible(f.camera, points, out);
    benchmark::DoNotOptimize(out.data());
  }
  std::size_t seen = 0;
  for (auto v : out) seen += v;
  state.counters["visible_ratio"] = static_cast<double>(seen) / static_cast<double>(out.size());
  state.SetLabel("rtcOccluded16, 300 points on the sphere");
}
BENCHMARK(BM_Visibility300Points)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
