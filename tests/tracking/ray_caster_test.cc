// The Embree ray caster against a brute-force double-precision Moller-Trumbore intersection of
// every triangle, on the paper-002 scene's models: random rays, instance poses changed between
// casts, pinhole (with distortion) and telecentric camera pixels, misses, batches and threads,
// visibility, and the errors.
#include "tracking/ray_caster.h"

#include <embree3/rtcore.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>
#include <thread>

#include "core/error.h"
#include "render/scene.h"
#include "tracking/embree_device.h"

namespace loupe::tracking {
namespace {

using ::testing::HasSubstr;

Scene paper002_scene() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return load_scene(std::filesystem::path(dir != nullptr ? dir : ".") / "assets/scenes/paper002.json");
}

struct WorldTriangle {
  Eigen::Vector3d a, b, c;
  int model, part, triangle;
};

std::vector<WorldTriangle> world_triangles(const RayCaster& caster) {
  std::vector<WorldTriangle> out;
  for (int m = 0; m < caster.model_count(); ++m) {
    if (!caster.is_visible(m)) continue;
    const Eigen::Isometry3d& pose = caster.world_from_model(m);
    const Model& model = caster.model(m);
    for (std::size_t p = 0; p < model.parts.size(); ++p) {
      const Part& part = model.parts[p];
      for (std::size_t t = 0; t < part.triangle_count(); ++t) {
        auto v = [&](int k) { return pose * part.positions[part.indices[3 * t + k]].cast<double>(); };
        out.push_back({v(0), v(1), v(2), m, static_cast<int>(p), static_cast<int>(t)});
      }
    }
  }
  return out;
}

struct BruteHit {
  double t;
  const WorldTriangle* triangle;
};

// The nearest hit with t in [t_min, t_max]; `grow` widens (> 0) or narrows (< 0) every triangle
// in barycentric units, to tell clear hits and misses from rays that graze an edge.
std::optional<BruteHit> brute_force(const std::vector<WorldTriangle>& tris, const Ray& ray, double t_min,
                                    double t_max, double grow) {
  std::optional<BruteHit> best;
  for (const auto& tri : tris) {
    const Eigen::Vector3d e1 = tri.b - tri.a, e2 = tri.c - tri.a;
    const Eigen::Vector3d pvec = ray.direction.cross(e2);
    const double det = e1.dot(pvec);
    if (std::abs(det) < 1e-18) continue;
    const double inv = 1.0 / det;
    const Eigen::Vector3d tvec = ray.origin - tri.a;
    const double u = tvec.dot(pvec) * inv;
    if (u < -grow || u > 1 + grow) continue;
    const Eigen::Vector3d qvec = tvec.cross(e1);
    const double v = ray.direction.dot(qvec) * inv;
    if (v < -grow || u + v > 1 + grow) continue;
    const double t = e2.dot(qvec) * inv;
    if (t < t_min || t > t_max) continue;
    if (!best || t < best->t) best = BruteHit{t, &tri};
  }
  return best;
}

// What a clear-cut ray must give: nullopt when grazing an edge (ambiguous in float).
struct Expected {
  bool hit = false;
  BruteHit nearest{};
};
std::optional<Expected> expected(const std::vector<WorldTriangle>& tris, const Ray& ray, double t_min, double t_max) {
  constexpr double kGrow = 1e-3;
  const auto wide = brute_force(tris, ray, t_min, t_max, kGrow);
  const auto narrow = brute_force(tris, ray, t_min, t_max, -kGrow);
  if (!wide && !narrow) return Expected{};
  if (wide && narrow && std::abs(wide->t - narrow->t) < 1e-9) return Expected{true, *narrow};
  return std::nullopt;
}

struct Tally {
  int hits = 0, misses = 0, ambiguous = 0;
};

// Checks one caster result against brute force; returns what it was.
void check_against_brute_force(const RayCaster& caster, const std::vector<WorldTriangle>& tris, const Ray& ray,
                               double t_min, double t_max, const RayHit& got, double tolerance_mm, Tally& tally) {
  const auto want = expected(tris, ray, t_min, t_max);
  if (!want) {
    ++tally.ambiguous;
    return;
  }
  ASSERT_EQ(got.hit, want->hit) << "ray " << ray.origin.transpose() << " -> " << ray.direction.transpose();
  if (!want->hit) {
    ++tally.misses;
    return;
  }
  ++tally.hits;
  EXPECT_NEAR(got.distance_mm, want->nearest.t, tolerance_mm);
  EXPECT_EQ(got.model, want->nearest.triangle->model);
  EXPECT_EQ(got.part, want->nearest.triangle->part);
  const Eigen::Vector3d point = ray.origin + want->nearest.t * ray.direction;
  EXPECT_LT((got.point_world - point).norm(), tolerance_mm);
  const Eigen::Isometry3d& pose = caster.world_from_model(got.model);
  EXPECT_LT((pose * got.point_model - got.point_world).norm(), 1e-9);
  EXPECT_NEAR(got.normal_world.norm(), 1.0, 1e-9);
  EXPECT_LT((pose.linear() * got.normal_model - got.normal_world).norm(), 1e-9);
  // The hit triangle's own normal (its winding), whichever triangle of the coplanar set was hit.
  const WorldTriangle& tri = *want->nearest.triangle;
  const Eigen::Vector3d n = (tri.b - tri.a).cross(tri.c - tri.a).normalized();
  EXPECT_GT(std::abs(n.dot(got.normal_world)), 1 - 1e-6);
}

Eigen::Isometry3d random_pose(std::mt19937& rng, double translation_mm) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> t(-translation_mm, translation_mm);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(t(rng), t(rng), t(rng));
  return pose;
}

// Random rays from around the models towards them: hits, misses and rays from inside.
std::vector<Ray> random_rays(std::mt19937& rng, const std::vector<WorldTriangle>& tris, int count) {
  Eigen::Vector3d lo = tris.front().a, hi = tris.front().a;
  for (const auto& t : tris) {
    for (const auto* v : {&t.a, &t.b, &t.c}) {
      lo = lo.cwiseMin(*v);
      hi = hi.cwiseMax(*v);
    }
  }
  const Eigen::Vector3d centre = (lo + hi) / 2, half = (hi - lo) / 2;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Ray> rays;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d from = centre + 1.5 * half.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const Eigen::Vector3d to = centre + half.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    rays.push_back({from, (to - from).normalized()});
  }
  return rays;
}

TEST(RayCaster, MatchesBruteForceOnRandomRaysAndPoses) {
  const Scene scene = paper002_scene();
  RayCaster caster(scene);
  ASSERT_EQ(caster.model_count(), 4);
  std::mt19937 rng(7);
  Tally tally;
  for (int round = 0; round < 3; ++round) {
    if (round > 0) {  // move every instance between casts
      for (int m = 0; m < caster.model_count(); ++m) caster.set_world_from_model(m, random_pose(rng, 3.0));
    }
    const auto tris = world_triangles(caster);
    const auto rays = random_rays(rng, tris, 400);
    const auto batch = caster.cast_rays(rays, 0.0, 1e9);
    const auto batch_single = caster.cast_rays(rays, 0.0, 1e9, {.threads = 1, .packets = false});
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const RayHit one = caster.cast(rays[i], 0.0, 1e9);
      check_against_brute_force(caster, tris, rays[i], 0.0, 1e9, one, 1e-7, tally);
      EXPECT_EQ(batch[i].hit, one.hit);
      EXPECT_EQ(batch_single[i].hit, one.hit);
      if (one.hit && batch[i].hit) {
        EXPECT_NEAR(batch[i].distance_mm, one.distance_mm, 1e-9);
      }
    }
  }
  EXPECT_GT(tally.hits, 300);
  EXPECT_GT(tally.misses, 100);
  EXPECT_LT(tally.ambiguous, 12);  // of 1200
}

TEST(RayCaster, DistanceRangeAndFloatPathMatchBruteForce) {
  const Scene scene = paper002_scene();
  RayCasterOptions options;
  options.refine_in_double = false;
  RayCaster caster(scene, options);
  std::mt19937 rng(11);
  const auto tris = world_triangles(caster);
  const auto rays = random_rays(rng, tris, 300);
  Tally tally;
  for (const Ray& ray : rays) {
    // A segment that starts behind the origin and ends early.
    const RayHit h = caster.cast(ray, -2.0, 6.0);
    check_against_brute_force(caster, tris, ray, -2.0, 6.0, h, 5e-5, tally);
  }
  EXPECT_GT(tally.hits, 50);
  EXPECT_GT(tally.misses, 50);
}

TEST(RayCaster, PinholePixelsMatchBruteForce) {
  const Scene scene = paper002_scene();
  RayCaster caster(scene);
  const Camera& camera = scene.camera("CCD-3");  // with lens distortion
  ASSERT_TRUE(camera.pinhole().has_distortion());
  const auto tris = world_triangles(caster);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, camera.width - 1), v(0, camera.height - 1);
  std::vector<Eigen::Vector2d> pixels;
  for (int i = 0; i < 600; ++i) pixels.emplace_back(u(rng), v(rng));
  const auto hits = caster.cast_pixels(camera, pixels);
  const auto threaded = caster.cast_pixels(camera, pixels, {.threads = 3, .packets = true});
  Tally tally;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const Ray ray = camera.unproject(pixels[i]);
    const double dz = (camera.cam_from_world.linear() * ray.direction).z();
    check_against_brute_force(caster, tris, ray, camera.near_mm / dz, camera.far_mm / dz, hits[i], 1e-7, tally);
    const RayHit one = caster.cast_pixel(camera, pixels[i]);
    EXPECT_EQ(one.hit, hits[i].hit);
    EXPECT_EQ(threaded[i].hit, hits[i].hit);
    if (one.hit && hits[i].hit) {
      EXPECT_NEAR(one.distance_mm, hits[i].distance_mm, 1e-9);
      EXPECT_NEAR(threaded[i].distance_mm, hits[i].distance_mm, 1e-12);
    }
  }
  EXPECT_GT(tally.hits, 100);
  EXPECT_GT(tally.misses, 50);
  EXPECT_LT(tally.ambiguous, 6);
}

TEST(RayCaster, TelecentricPixelsMatchBruteForceIncludingNegativeDistances) {
  const Scene scene = paper002_scene();
  RayCaster caster(scene);
  // Looking down -Z_w from a camera plane through the rod (so near < 0), 100 px/mm.
  Camera camera;
  camera.name = "tele";
  camera.width = 640;
  camera.height = 480;
  camera.intrinsics = TelecentricIntrinsics{100.0, 100.0, 319.5, 239.5};
  Eigen::Matrix3d world_from_cam_R;
  world_from_cam_R << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // z_cam = -Z_w, y_cam = -Y_w
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  world_from_cam.linear() = world_from_cam_R;
  world_from_cam.translation() = Eigen::Vector3d(0.5, -19.5, 0.0);
  camera.cam_from_world = world_from_cam.inverse();
  camera.near_mm = -20;
  camera.far_mm = 20;
  const auto tris = world_triangles(caster);
  std::vector<Eigen::Vector2d> pixels;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, camera.width - 1), v(0, camera.height - 1);
  for (int i = 0; i < 400; ++i) pixels.emplace_back(u(rng), v(rng));
  const auto hits = caster.cast_pixels(camera, pixels);
  Tally tally;
  int negative = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const Ray ray = camera.unproject(pixels[i]);
    check_against_brute_force(caster, tris, ray, camera.near_mm, camera.far_mm, hits[i], 1e-7, tally);
    if (hits[i].hit && hits[i].distance_mm < 0) ++negative;
  }
  EXPECT_GT(tally.hits, 100);
  EXPECT_GT(tally.misses, 50);
  EXPECT_GT(negative, 20);  // the rod's top lies above the camera plane
}

TEST(RayCaster, GridEqualsThePixelList) {
  const Scene scene = paper002_scene();
  RayCaster caster(scene);
  const Camera& camera = scene.camera("CCD-3");
  const PixelGrid grid{1000.5, 700.25, 23, 18, 7.5};  // not a multiple of the 4 x 4 tiles
  std::vector<Eigen::Vector2d> pixels;
  for (int j = 0; j < grid.rows; ++j) {
    for (int i = 0; i < grid.columns; ++i) pixels.emplace_back(grid.u0 + i * grid.step, grid.v0 + j * grid.step);
  }
  const auto a = caster.cast_grid(camera, grid);
  const auto b = caster.cast_pixels(camera, pixels, {.threads = 1, .packets = false});
  const auto c = caster.cast_grid(camera, grid, {.threads = 2, .packets = false});
  ASSERT_EQ(a.size(), pixels.size());
  int hits = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].hit, b[k].hit) << k;
    ASSERT_EQ(c[k].hit, b[k].hit) << k;
    if (!a[k].hit) continue;
    ++hits;
    EXPECT_NEAR(a[k].distance_mm, b[k].distance_mm, 1e-9);
    EXPECT_EQ(a[k].model, b[k].model);
    EXPECT_EQ(c[k].triangle, b[k].triangle);
  }
  EXPECT_GT(hits, 50);
}

TEST(RayCaster, NamesPartsAndHidesModels) {
  const Scene scene = paper002_scene();
  RayCaster caster(scene);
  const int rod = caster.model_index("rod");
  const int block = caster.model_index("block");
  EXPECT_EQ(caster.model_name(rod), "rod");
  EXPECT_EQ(caster.part_name(caster.model_index("gripper"), 2), "marker");
  // Straight down onto the block's top face beside the rod (assembly frame: top at z = -1).
  const Eigen::Isometry3d& world_from_block = caster.world_from_model(block);
  const Ray down{world_from_block * Eigen::Vector3d(2.5, 5, 10), -Eigen::Vector3d::UnitZ()};
  RayHit h = caster.cast(down);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.model, block);
  EXPECT_EQ(caster.part_name(h.model, h.part), "block");
  EXPECT_NEAR(h.distance_mm, 11.0, 1e-9);
  EXPECT_LT((h.point_model - Eigen::Vector3d(2.5, 5, -1)).norm(), 1e-9);
  EXPECT_LT((h.normal_model - Eigen::Vector3d::UnitZ()).norm(), 1e-9);
  // Onto the rod: its top at z = +1.
  const Ray onto_rod{caster.world_from_model(rod) * Eigen::Vector3d(0, 5, 10), -Eigen::Vector3d::UnitZ()};
  h = caster.cast(onto_rod);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.model, rod);
  EXPECT_NEAR(h.distance_mm, 9.0, 1e-4);  // the 128-gon's top is within 0.3 um of the circle
  caster.set_visible(rod, false);
  EXPECT_FALSE(caster.is_visible(rod));
  h = caster.cast(onto_rod);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.model, block);  // through where the rod was, onto the block
  caster.set_visible(rod, true);
  EXPECT_EQ(caster.cast(onto_rod).model, rod);
  // Away from everything.
  EXPECT_FALSE(caster.cast({down.origin, Eigen::Vector3d::UnitZ()}).hit);
  // update_from() takes poses and visibility back from a scene.
  Scene moved = scene;
  moved.model("rod").world_from_model.translation() += Eigen::Vector3d(0, 0, 3);
  moved.model("block").visible = false;
  caster.update_from(moved);
  h = caster.cast(onto_rod);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.model, rod);
  EXPECT_NEAR(h.distance_mm, 6.0, 1e-4);
  EXPECT_FALSE(caster.cast(down).hit);
}

TEST(RayCaster, VisibilityMatchesBruteForce) {
  const Scene scene = paper002_scene();
  RayCaster caster(scene);
  const Camera& camera = scene.camera("CCD-3");
  const auto tris = world_triangles(caster);
  // Points on the models' surfaces (random points of random triangles) and in the air around them.
  std::mt19937 rng(13);
  std::uniform_int_distribution<std::size_t> pick(0, tris.size() - 1);
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 500; ++i) {
    const WorldTriangle& t = tris[pick(rng)];
    double a = unit(rng), b = unit(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    points.push_back(t.a + a * (t.b - t.a) + b * (t.c - t.a));
  }
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d& p = points[static_cast<std::size_t>(i)];
    points.push_back(p + Eigen::Vector3d(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5));
  }
  const VisibilityOptions options;  // epsilon 1 um, inside the image
  const auto seen = caster.visible(camera, points, options);
  const Eigen::Vector3d centre = camera.cam_from_world.inverse().translation();
  int visible = 0, hidden = 0, outside = 0, ambiguous = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    const Eigen::Vector2d uv = camera.project(p);
    const double depth = (camera.cam_from_world * p).z();
    if (!(uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < camera.width - 0.5 && uv.y() < camera.height - 0.5)) {
      EXPECT_EQ(seen[i], 0) << i;
      ++outside;
      continue;
    }
    const Ray towards{p, (centre - p).normalized()};
    const double length = (centre - p).norm() * (1 - camera.near_mm / depth);
    const auto want = expected(tris, towards, options.epsilon_mm, length);
    if (!want || (want->hit && want->nearest.t < options.epsilon_mm + 1e-4)) {
      ++ambiguous;
      continue;
    }
    EXPECT_EQ(seen[i] != 0, !want->hit) << "point " << i << " " << p.transpose();
    (want->hit ? hidden : visible)++;
    EXPECT_EQ(caster.visible(camera, p, options), seen[i] != 0);
  }
  EXPECT_GT(visible, 30);
  EXPECT_GT(hidden, 30);
  EXPECT_GT(outside, 30);
  EXPECT_LT(ambiguous, 30);
  // Without the image bounds, points outside the image may count as visible.
  const auto anywhere = caster.visible(camera, points, {.epsilon_mm = 1e-3, .require_in_image = false});
  int more = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_GE(anywhere[i], seen[i]);
    more += anywhere[i] > seen[i];
  }
  EXPECT_GT(more, 0);
}

TEST(RayCaster, BadInputIsAnErrorThatNamesIt) {
  const Scene scene = paper002_scene();
  RayCaster caster(scene);
  const Camera& camera = scene.camera("CCD-3");
  try {
    caster.model_index("lever");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no model named 'lever' (available: rod, block, gripper, peg)"));
  }
  Eigen::Isometry3d sheared = Eigen::Isometry3d::Identity();
  sheared.linear()(0, 1) = 0.2;
  try {
    caster.set_world_from_model(1, sheared);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("model 'block': world_from_model is not a rigid transform"));
  }
  EXPECT_THROW(caster.set_world_from_model(7, Eigen::Isometry3d::Identity()), Error);
  const std::vector<Eigen::Vector2d> pixels{{10, 10}, {std::nan(""), 3}};
  try {
    caster.cast_pixels(camera, pixels);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("pixel 1 (nan, 3.000000) is not finite"));
  }
  EXPECT_THROW(caster.cast({Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 2)}), Error);
  EXPECT_THROW(caster.cast({Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()}, 5.0, 1.0), Error);
  EXPECT_THROW(caster.cast_pixels(camera, pixels, {.threads = 0, .packets = true}), Error);
  std::vector<std::uint8_t> too_few(1);
  const std::vector<Eigen::Vector3d> points{{0, 0, 0}, {1, 1, 1}};
  EXPECT_THROW(caster.visible(camera, points, too_few), Error);
  EXPECT_THROW(caster.visible(camera, points, {.epsilon_mm = -1, .require_in_image = true}), Error);
  // Finite but beyond Embree's float range: Debian's Embree asserts on such a ray and aborts the
  // process (`loupe raycast --pixels 1e25,0` did).
  try {
    caster.cast({Eigen::Vector3d(1e30, 0, 0), Eigen::Vector3d::UnitZ()});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("beyond the ray caster's range"));
  }
  EXPECT_THROW(caster.cast({Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()}, 1e30), Error);
  const std::vector<Eigen::Vector2d> far_pixels{{10, 10}, {1e25, 0}};
  try {
    caster.cast_pixels(camera, far_pixels);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("pixel 1 ("));
    EXPECT_THAT(e.what(), HasSubstr("beyond the ray caster's range"));
  }
  EXPECT_THROW(caster.cast_pixel(camera, far_pixels[1]), Error);
  try {
    caster.cast_grid(camera, {.u0 = -1e25, .v0 = 0, .columns = 2, .rows = 2, .step = 1});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("the grid's corner 0"));
  }
  const std::vector<Eigen::Vector3d> far_points{{0, 0, 0}, {0, 1e30, 0}};
  try {
    caster.visible(camera, far_points, {.epsilon_mm = 1e-3, .require_in_image = false});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("point 1 "));
    EXPECT_THAT(e.what(), HasSubstr("beyond the ray caster's range"));
  }
  std::vector<SceneModel> no_mesh(1);
  no_mesh[0].name = "ghost";
  try {
    RayCaster bad(no_mesh);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("model 'ghost' has no mesh"));
  }
}

// The registration servo's pattern: a caster made per registration, the rod moved between rounds,
// batches of every size (partial packets go ray by ray), from two threads at once. Each batch must
// equal the points asked one at a time, and no thread may stall (the watchdog names it instead of
// leaving ctest to time out). The hang peg002 saw needed an earlier registration in the process:
// RegistrationOnTheSimulatedBench.RodInThreeCamerasFixesTheDepthAlongCcd3 keeps that one.
TEST(RayCaster, ConcurrentCastersAnswerBatchesOfAnySizeAsPointByPoint) {
  const Scene scene = paper002_scene();
  const Camera& camera = scene.camera("CCD-3");
  constexpr int kThreads = 2, kCasters = 20, kRounds = 3;
  std::atomic<int> done{0}, mismatches{0}, batches{0}, seen_count{0}, hidden_count{0};
  auto work = [&](int t) {
    std::mt19937 rng(100 + t);
    std::normal_distribution<double> n(0, 1);
    for (int c = 0; c < kCasters; ++c) {
      RayCaster caster(scene);
      const int rod = caster.model_index("rod");
      const Part& part = caster.model(rod).parts[0];
      for (int round = 0; round < kRounds; ++round) {
        Eigen::Isometry3d pose = scene.model("rod").world_from_model;
        pose.translation() += 0.02 * Eigen::Vector3d(n(rng), n(rng), n(rng));
        caster.set_world_from_model(rod, pose);
        for (int size = 1; size <= 40; size += 3) {
          std::vector<Eigen::Vector3d> points;
          for (int i = 0; i < size; ++i) {
            const Eigen::Vector3d v = part.positions[rng() % part.positions.size()].cast<double>();
            points.push_back(pose * v + 0.005 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
          }
          const auto seen = caster.visible(camera, points);
          for (int i = 0; i < size; ++i) {
            const bool one = caster.visible(camera, points[static_cast<std::size_t>(i)]);
            if ((seen[static_cast<std::size_t>(i)] != 0) != one) ++mismatches;
            ++(one ? seen_count : hidden_count);
          }
          ++batches;
        }
      }
    }
    ++done;
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) threads.emplace_back(work, t);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (done < kThreads) {
    if (std::chrono::steady_clock::now() > deadline) {
      std::fprintf(stderr, "ray caster stalled: %d of %d threads done after 120 s, %d batches\n", done.load(), kThreads,
                   batches.load());
      std::abort();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(batches.load(), kThreads * kCasters * kRounds * 14);
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_GT(seen_count.load(), 100);  // the rod's near side
  EXPECT_GT(hidden_count.load(), 100);  // its far side
}

TEST(EmbreeDevice, EmbreeErrorsBecomeLoupeErrors) {
  EmbreeDevice device;
  EXPECT_FALSE(device.has_error());
  RTCGeometry g = rtcNewGeometry(device.get(), static_cast<RTCGeometryType>(12345));
  EXPECT_EQ(g, nullptr);
  EXPECT_TRUE(device.has_error());
  try {
    device.check("making a geometry");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("Embree: making a geometry: RTC_ERROR_"));
  }
  EXPECT_NO_THROW(device.check("after the error was reported"));
}

}  // namespace
}  // namespace loupe::tracking
