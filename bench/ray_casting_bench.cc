// Embree ray casting throughput (Mrays/s, one thread) on a 100k-triangle model: a finely
// tessellated sphere of radius 1 mm filling most of a 512 x 512 pinhole image.
//   Coherent:   every pixel of the image in 4 x 4 tiles (cast_grid), packets of 16 (rtcIntersect16)
//               or one by one (rtcIntersect1).
//   Incoherent: rays between random points around the sphere (cast_rays).
//   Visibility: 300 random points of the sphere's surface seen by the camera (rtcOccluded16).
//   Raw Embree: the same image's rays, made before timing, through Embree's own API in 4 x 4 tiles
//               (rtcIntersect16, coherent), on the sphere as a plain scene and as an instance
//               like the ray caster's: the bound for cast_grid, in the same run.
// Each benchmark counts all rays, hits and misses (the hit ratio is reported); "Mrays" is a rate
// per CPU second of the calling thread (the only one casting), shown as Mrays=N/s.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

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

// The image's rays in 4 x 4 tiles, as cast_grid orders them (unit directions from the centre).
struct TiledRays {
  std::vector<Eigen::Vector3f> directions;
  Eigen::Vector3f origin;
};

TiledRays tiled_rays(const Camera& camera) {
  TiledRays t;
  const Eigen::Isometry3d world_from_cam = camera.cam_from_world.inverse();
  t.origin = world_from_cam.translation().cast<float>();
  for (int ty = 0; ty < camera.height; ty += 4) {
    for (int tx = 0; tx < camera.width; tx += 4) {
      for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
          const Eigen::Vector3d d = camera.pinhole().unproject(Eigen::Vector2d(tx + i, ty + j));
          t.directions.push_back((world_from_cam.linear() * d).normalized().cast<float>());
        }
      }
    }
  }
  return t;
}

// Embree directly: one device, the sphere's triangles, as a plain scene (instanced = false) or
// placed in a top-level scene as one instance, as the ray caster builds it.
struct RawScene {
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene mesh = nullptr, top = nullptr;

  RawScene(const Part& part, bool instanced) {
    mesh = rtcNewScene(device);
    rtcSetSceneBuildQuality(mesh, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), part.positions.size()));
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), part.triangle_count()));
    for (std::size_t k = 0; k < part.positions.size(); ++k) {
      for (int c = 0; c < 3; ++c) v[3 * k + static_cast<std::size_t>(c)] = part.positions[k][c];
    }
    std::copy(part.indices.begin(), part.indices.end(), idx);
    rtcCommitGeometry(g);
    rtcAttachGeometry(mesh, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(mesh);
    if (!instanced) return;
    top = rtcNewScene(device);
    rtcSetSceneFlags(top, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_LOW);
    RTCGeometry inst = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, mesh);
    const float identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity);
    rtcCommitGeometry(inst);
    rtcAttachGeometry(top, inst);
    rtcReleaseGeometry(inst);
    rtcCommitScene(top);
  }
  ~RawScene() {
    if (top != nullptr) rtcReleaseScene(top);
    rtcReleaseScene(mesh);
    rtcReleaseDevice(device);
  }
  RTCScene scene() const { return top != nullptr ? top : mesh; }
};

void BM_RawEmbreeCoherentImage(benchmark::State& state) {
  Fixture& f = fixture();
  const bool instanced = state.range(0) != 0;
  const RawScene raw(f.sphere->parts[0], instanced);
  const TiledRays rays = tiled_rays(f.camera);
  const std::size_t n = rays.directions.size();
  std::size_t hits = 0;
  alignas(64) int valid[16];
  std::fill(std::begin(valid), std::end(valid), -1);
  for (auto _ : state) {
    hits = 0;
    for (std::size_t base = 0; base < n; base += 16) {
      alignas(64) RTCRayHit16 p;
      for (int k = 0; k < 16; ++k) {
        const Eigen::Vector3f& d = rays.directions[base + static_cast<std::size_t>(k)];
        p.ray.org_x[k] = rays.origin.x();
        p.ray.org_y[k] = rays.origin.y();
        p.ray.org_z[k] = rays.origin.z();
        p.ray.dir_x[k] = d.x();
        p.ray.dir_y[k] = d.y();
        p.ray.dir_z[k] = d.z();
        p.ray.tnear[k] = 0.0f;
        p.ray.tfar[k] = 1e3f;
        p.ray.time[k] = 0.0f;
        p.ray.mask[k] = 0xFFFFFFFFu;
        p.ray.id[k] = static_cast<unsigned>(k);
        p.ray.flags[k] = 0;
        p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        p.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      }
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      rtcIntersect16(valid, raw.scene(), &context, &p);
      for (int k = 0; k < 16; ++k) hits += p.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID ? 1 : 0;
    }
    benchmark::DoNotOptimize(hits);
  }
  state.counters["Mrays"] =
      benchmark::Counter(static_cast<double>(n) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit_ratio"] = static_cast<double>(hits) / static_cast<double>(n);
  state.SetLabel(instanced ? "raw rtcIntersect16 4x4 tiles, one instance" : "raw rtcIntersect16 4x4 tiles, plain scene");
}
BENCHMARK(BM_RawEmbreeCoherentImage)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
