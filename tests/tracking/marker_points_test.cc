// The marker's T1, T2, T3 back in 3D from their CCD-3 pixels (paper 002, §V.A), then T' and the
// gripper tip, against the gripper model's datums placed by the paper-002 scene.
#include "tracking/marker_points.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "render/scene.h"

namespace loupe::tracking {
namespace {

using ::testing::HasSubstr;

Scene paper002_scene() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return load_scene(std::filesystem::path(dir != nullptr ? dir : ".") / "assets/scenes/paper002.json");
}

struct Fixture {
  Scene scene = paper002_scene();
  RayCaster caster{scene};
  int gripper = caster.model_index("gripper");
  const Camera& camera = scene.camera("CCD-3");

  Eigen::Vector3d datum_world(const std::string& name) const {
    return caster.world_from_model(gripper) * caster.model(gripper).datum(name).point;
  }
  std::array<Eigen::Vector2d, 3> pixels() const {
    return {camera.project(datum_world("T1")), camera.project(datum_world("T2")), camera.project(datum_world("T3"))};
  }
};

// In CCD-3's view the gripper's upper jaw hides the apex T2 (the corners T1, T3 stick out beside
// the sleeve and are seen); T2 is taken on the plate's plane, as from a detector that intersects
// the triangle's edge lines.
MarkerPointsOptions through_the_jaw() {
  MarkerPointsOptions options;
  options.require_visible = false;
  return options;
}

void expect_recovers_datums(const Fixture& f) {
  const MarkerPoints m = recover_marker_points(f.caster, f.gripper, f.camera, f.pixels(), through_the_jaw());
  // The T points are the plate's corners: their rays graze its edges, and may meet the plate's
  // plane just outside it (source kPlatePlane, within a fraction of a micrometre).
  const char* names[3] = {"T1", "T2", "T3"};
  for (int k = 0; k < 3; ++k) {
    const double error_um = 1000.0 * (m.t[k].point_world - f.datum_world(names[k])).norm();
    ::testing::Test::RecordProperty(std::string(names[k]) + "_error_um", std::to_string(error_um));
    EXPECT_LT(error_um, 0.1) << names[k];
    EXPECT_LE(m.t[k].edge_distance_mm, 0.001) << names[k];
  }
  const double t_prime_um = 1000.0 * (m.t_prime_world - f.datum_world("T_prime")).norm();
  const double tip_um = 1000.0 * (m.tip_world - f.datum_world("tip")).norm();
  ::testing::Test::RecordProperty("T_prime_error_um", std::to_string(t_prime_um));
  ::testing::Test::RecordProperty("tip_error_um", std::to_string(tip_um));
  EXPECT_LT(t_prime_um, 0.1);
  EXPECT_LT(tip_um, 0.1);
}

TEST(MarkerPoints, RecoversTheDatumsSeenByCcd3) {
  Fixture f;
  // The scene's pose: the erratum's T' = (0.903677, -26.33871, -1.136224), tip at the translation.
  EXPECT_LT((f.datum_world("T_prime") - Eigen::Vector3d(0.903677, -26.33871, -1.136224)).norm(), 1e-9);
  expect_recovers_datums(f);
  const MarkerPoints m = recover_marker_points(f.caster, f.gripper, f.camera, f.pixels(), through_the_jaw());
  EXPECT_LT((m.tip_world - Eigen::Vector3d(0.903677, -22.73871, -0.136224)).norm(), 1e-4);
}

TEST(MarkerPoints, FollowsTheGripperPose) {
  Fixture f;
  Eigen::Isometry3d pose = f.caster.world_from_model(f.gripper);
  pose.translation() += Eigen::Vector3d(0.12, -0.3, 0.05);  // translated only: the tip formula holds
  f.caster.set_world_from_model(f.gripper, pose);
  expect_recovers_datums(f);
}

TEST(MarkerPoints, ARayJustOffTheEdgeMeetsThePlatePlane) {
  Fixture f;
  auto px = f.pixels();
  // Half a pixel outwards from T1 (away from the plate's centroid, in the image).
  const Eigen::Vector2d centroid = (px[0] + px[1] + px[2]) / 3;
  px[0] += 0.5 * (px[0] - centroid).normalized();
  const MarkerPoints m = recover_marker_points(f.caster, f.gripper, f.camera, px, through_the_jaw());
  EXPECT_EQ(m.t[0].source, MarkerPoint::Source::kPlatePlane);
  EXPECT_GT(m.t[0].edge_distance_mm, 0.0);
  EXPECT_LT(m.t[0].edge_distance_mm, 0.005);  // 0.5 px at about 4 um/px
  // On the plate's plane (z = -1 in the model, parallel to the world), near T1.
  EXPECT_NEAR(m.t[0].point_world.z(), f.datum_world("T1").z(), 1e-9);
  EXPECT_LT((m.t[0].point_world - f.datum_world("T1")).norm(), 0.005);
  // Pixels inside the plate (here 0.3 mm in from T1, beside the sleeve) are ray-cast hits on it.
  const Eigen::Vector2d inside = f.camera.project(f.datum_world("T1") + Eigen::Vector3d(0.3, 0.1, 0));
  const MarkerPoints c =
      recover_marker_points(f.caster, f.gripper, f.camera, {inside, px[1], px[2]}, through_the_jaw());
  EXPECT_EQ(c.t[0].source, MarkerPoint::Source::kRayCast);
  EXPECT_NEAR(c.t[0].point_world.z(), f.datum_world("T1").z(), 1e-6);
}

TEST(MarkerPoints, BadInputIsAnErrorThatNamesIt) {
  Fixture f;
  auto px = f.pixels();
  px[1] += Eigen::Vector2d(0, -400);  // far off the plate
  try {
    recover_marker_points(f.caster, f.gripper, f.camera, px, through_the_jaw());
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("marker points of model 'gripper': T2 at pixel"));
    EXPECT_THAT(e.what(), HasSubstr("misses the marker plate"));
  }
  // By default a hidden point is an error naming what hides it.
  EXPECT_THAT([&] { recover_marker_points(f.caster, f.gripper, f.camera, f.pixels()); },
              ::testing::ThrowsMessage<Error>(HasSubstr("T2 at pixel")));
  EXPECT_THAT([&] { recover_marker_points(f.caster, f.gripper, f.camera, f.pixels()); },
              ::testing::ThrowsMessage<Error>(HasSubstr("the marker is hidden there by gripper/jaws")));
  MarkerPointsOptions options;
  options.marker_part = "plate";
  EXPECT_THAT([&] { recover_marker_points(f.caster, f.gripper, f.camera, f.pixels(), options); },
              ::testing::ThrowsMessage<Error>(HasSubstr("no part named 'plate'")));
  options = {};
  options.edge_tolerance_mm = -1;
  EXPECT_THROW(recover_marker_points(f.caster, f.gripper, f.camera, f.pixels(), options), Error);
  EXPECT_THROW(recover_marker_points(f.caster, f.caster.model_index("rod"), f.camera, f.pixels()), Error);
}

}  // namespace
}  // namespace loupe::tracking
