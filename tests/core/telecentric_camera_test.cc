#include "core/telecentric_camera.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/camera.h"
#include "core/pose.h"
#include "core/units.h"

namespace loupe {
namespace {

TEST(TelecentricCameraTest, ProjectIsAffineAndIgnoresDepth) {
  const TelecentricIntrinsics t{200.0, -250.0, 1224.0, 1025.0};  // px/mm, px
  EXPECT_EQ(t.project({1.0, 2.0, 5.0}), Eigen::Vector2d(1424.0, 525.0));
  EXPECT_EQ(t.project({1.0, 2.0, -30.0}), t.project({1.0, 2.0, 5.0}));
  EXPECT_EQ(t.project({0, 0, 0}), Eigen::Vector2d(1224.0, 1025.0));
}

TEST(TelecentricCameraTest, UnprojectInvertsProjectOnThePlaneZZero) {
  const TelecentricIntrinsics t{333.3, 333.3, 100.5, -20.25};
  for (double x : {-2.0, 0.0, 0.75}) {
    for (double y : {-1.5, 0.3}) {
      const Eigen::Vector3d p = t.unproject(t.project({x, y, 7.0}));
      EXPECT_NEAR(p.x(), x, 1e-14);
      EXPECT_NEAR(p.y(), y, 1e-14);
      EXPECT_EQ(p.z(), 0.0);
    }
  }
}

TEST(CameraTest, PinholeProjectAndUnprojectWithPose) {
  Camera cam;
  cam.name = "c1";
  cam.width = 2448;
  cam.height = 2050;
  PinholeIntrinsics k;
  k.fx = 5000;
  k.fy = 5010;
  k.cx = 1224;
  k.cy = 1025;
  k.distortion = {-0.05, 0.1, 1e-4, -2e-4, 0};
  cam.intrinsics = k;
  const Eigen::Isometry3d world_from_cam =
      make_isometry(rotation_from_euler_zyx(0.3, -0.2, 2.9), {10, -20, 150});
  cam.cam_from_world = world_from_cam.inverse();
  EXPECT_NO_THROW(cam.validate());

  const Eigen::Vector3d p_cam(1.5, -2.0, 140);
  const Eigen::Vector3d p_world = world_from_cam * p_cam;
  EXPECT_LT((cam.project(p_world) - k.project(p_cam)).norm(), 1e-9);
  const Ray ray = cam.unproject(cam.project(p_world));
  EXPECT_LT((ray.origin - world_from_cam.translation()).norm(), 1e-12);
  EXPECT_NEAR(ray.direction.norm(), 1.0, 1e-14);
  EXPECT_LT(ray.direction.cross((p_world - ray.origin).normalized()).norm(), 1e-9);
  EXPECT_GT(ray.direction.dot(p_world - ray.origin), 0.0);
}

TEST(CameraTest, TelecentricProjectAndUnprojectWithPose) {
  Camera cam;
  cam.name = "c2";
  cam.width = 1000;
  cam.height = 800;
  cam.near_mm = -50;
  cam.far_mm = 50;
  const TelecentricIntrinsics t{400, 400, 500, 400};
  cam.intrinsics = t;
  const Eigen::Isometry3d world_from_cam =
      make_isometry(rotation_from_euler_zyx(deg_to_rad(90), 0, deg_to_rad(-90)), {0, 30, 5});
  cam.cam_from_world = world_from_cam.inverse();
  EXPECT_NO_THROW(cam.validate());
  const Eigen::Vector3d p_world(0.4, 10, 5.2);
  const Eigen::Vector2d px = cam.project(p_world);
  EXPECT_LT((px - t.project(cam.cam_from_world * p_world)).norm(), 1e-12);
  const Ray ray = cam.unproject(px);
  // The ray is the camera's z axis through a point on the plane z_cam = 0, and it hits p.
  EXPECT_LT((ray.direction - world_from_cam.linear().col(2)).norm(), 1e-15);
  EXPECT_NEAR((cam.cam_from_world * ray.origin).z(), 0.0, 1e-12);
  const Eigen::Vector3d to_p = p_world - ray.origin;
  EXPECT_LT((to_p - to_p.dot(ray.direction) * ray.direction).norm(), 1e-12);
}

TEST(CameraTest, ValidateNamesTheCamera) {
  Camera cam;
  cam.name = "side";
  cam.width = 0;
  cam.height = 10;
  try {
    cam.validate();
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'side'"), std::string::npos);
  }
  cam.width = 10;
  cam.near_mm = -1;  // a pinhole camera needs near > 0
  EXPECT_ANY_THROW(cam.validate());
  cam.near_mm = 1;
  EXPECT_NO_THROW(cam.validate());
  cam.intrinsics = TelecentricIntrinsics{0, 1, 0, 0};
  EXPECT_ANY_THROW(cam.validate());
}

}  // namespace
}  // namespace loupe
