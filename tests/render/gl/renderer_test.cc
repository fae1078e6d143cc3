// What the renderer reads back: metric depth, part ids, coverage mask, edges, colour and
// background, at sizes up to the microscope cameras' 2448 x 2050.
#include <gtest/gtest.h>

#include <iostream>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/pose.h"
#include "core/units.h"
#include "gl_test_support.h"

namespace loupe {
namespace {

using testing::box_model;
using testing::shared_renderer;

Camera looking_down_z(int width, int height, double distance_mm) {
  Camera cam;
  cam.name = "cam";
  cam.width = width;
  cam.height = height;
  cam.intrinsics = PinholeIntrinsics{800, 800, 0, (width - 1) / 2.0, (height - 1) / 2.0, {}};
  // World origin straight ahead at `distance_mm`.
  cam.cam_from_world = make_isometry(Eigen::Matrix3d::Identity(), {0, 0, distance_mm});
  cam.near_mm = 1;
  cam.far_mm = 1000;
  return cam;
}

// A telecentric camera at 1 um per px, centred on the world's Z axis, 10 mm above the origin.
Camera telecentric_looking_down_z(int width, int height) {
  Camera cam;
  cam.name = "C";
  cam.width = width;
  cam.height = height;
  cam.intrinsics = TelecentricIntrinsics{1000, 1000, (width - 1) / 2.0, (height - 1) / 2.0};
  cam.cam_from_world = make_isometry(Eigen::Matrix3d::Identity(), {0, 0, 10});
  cam.near_mm = 0;
  cam.far_mm = 20;
  return cam;
}

RenderRequest everything() {
  RenderRequest r;
  r.color = r.depth = r.part_ids = r.mask = r.edges = true;
  return r;
}

TEST(Renderer, DepthIsCameraZInMillimetres) {
  Scene scene;
  // A box whose front face (towards the camera, z = -1 in world) is 9 mm from the camera.
  scene.models.push_back({"box", box_model({1, 1, 2}), Eigen::Isometry3d::Identity()});
  const Camera cam = looking_down_z(200, 160, 10.0);
  const RenderResult r = shared_renderer().render(scene, cam, everything());
  ASSERT_EQ(r.depth_mm.type(), CV_32FC1);
  EXPECT_NEAR(r.depth_mm.at<float>(80, 100), 9.0f, 1e-5);
  EXPECT_EQ(r.depth_mm.at<float>(0, 0), 0.0f);  // background
}

TEST(Renderer, TiltedPlaneDepthMatchesRayIntersection) {
  Scene scene;
  Eigen::Isometry3d world_from_box = make_isometry(rot_x(0.4) * rot_y(-0.3), {0, 0, 0});
  scene.models.push_back({"box", box_model({6, 6, 0.5}), world_from_box});
  const Camera cam = looking_down_z(160, 120, 20.0);
  const RenderResult r = shared_renderer().render(scene, cam, everything());
  // The front face plane: n . x = 0.25 in box coordinates (z = -0.25 face, normal -z).
  const Eigen::Vector3d n_world = world_from_box.linear() * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d p_world = world_from_box * Eigen::Vector3d(0, 0, -0.25);
  double worst = 0;
  for (int v = 30; v < 90; v += 7) {
    for (int u = 40; u < 120; u += 9) {
      const Ray ray = cam.unproject({u, v});
      const double t = n_world.dot(p_world - ray.origin) / n_world.dot(ray.direction);
      const Eigen::Vector3d hit_cam = cam.cam_from_world * (ray.origin + t * ray.direction);
      worst = std::max(worst, std::abs(hit_cam.z() - r.depth_mm.at<float>(v, u)));
    }
  }
  EXPECT_LT(worst, 2e-4);  // float depth at 20 mm
}

TEST(Renderer, PartIdsMaskAndNamesAgree) {
  Scene scene;
  scene.models.push_back({"left", box_model({2, 2, 2}), make_isometry(Eigen::Matrix3d::Identity(), {-2, 0, 0})});
  scene.models.push_back({"right", box_model({2, 2, 2}), make_isometry(Eigen::Matrix3d::Identity(), {2, 0, 0})});
  const Camera cam = looking_down_z(240, 160, 30.0);
  const RenderResult r = shared_renderer().render(scene, cam, everything());
  ASSERT_EQ(r.part_names.size(), 3u);
  EXPECT_EQ(r.part_names[1], "left/body");
  EXPECT_EQ(r.part_names[2], "right/body");
  const Eigen::Vector2d left_px = cam.project({-2, 0, -1}), right_px = cam.project({2, 0, -1});
  EXPECT_EQ(r.part_ids.at<std::uint16_t>(int(left_px.y()), int(left_px.x())), 1);
  EXPECT_EQ(r.part_ids.at<std::uint16_t>(int(right_px.y()), int(right_px.x())), 2);
  cv::Mat ids_nonzero;
  cv::compare(r.part_ids, 0, ids_nonzero, cv::CMP_NE);
  EXPECT_EQ(cv::countNonZero(ids_nonzero != r.mask), 0);
  // Covered pixels = pixel centres inside the two boxes' projected convex hulls.
  int expected = 0;
  for (double x : {-2.0, 2.0}) {
    std::vector<cv::Point2f> corners, hull;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector2d p = cam.project({x + (k & 1 ? 1.0 : -1.0), k & 2 ? 1.0 : -1.0, k & 4 ? 1.0 : -1.0});
      corners.emplace_back(float(p.x()), float(p.y()));
    }
    cv::convexHull(corners, hull);
    for (int v = 0; v < cam.height; ++v) {
      for (int u = 0; u < cam.width; ++u) expected += cv::pointPolygonTest(hull, cv::Point2f(u, v), false) > 0;
    }
  }
  EXPECT_NEAR(cv::countNonZero(r.mask), expected, 6);  // float ties on the boundary
}

TEST(Renderer, EdgesFollowSilhouettesAndCreases) {
  Scene scene;
  // Turned so three faces show: a silhouette hexagon with three creases inside.
  scene.models.push_back({"box", box_model({3, 3, 3}), make_isometry(rot_x(0.6) * rot_y(0.7), {0, 0, 0})});
  const Camera cam = looking_down_z(200, 200, 15.0);
  const RenderResult r = shared_renderer().render(scene, cam, everything());
  // Silhouette: every covered pixel with an uncovered 4-neighbour is an edge pixel.
  cv::Mat eroded;
  cv::erode(r.mask, eroded, cv::getStructuringElement(cv::MORPH_CROSS, {3, 3}));
  const cv::Mat boundary = r.mask & ~eroded;
  EXPECT_EQ(cv::countNonZero(boundary & ~r.edges), 0);
  // Creases: edge pixels strictly inside the silhouette.
  cv::Mat deep;
  cv::erode(r.mask, deep, cv::getStructuringElement(cv::MORPH_RECT, {7, 7}));
  const int crease_pixels = cv::countNonZero(r.edges & deep);
  EXPECT_GT(crease_pixels, 100);
  // ...and not a filled area: edges are thin lines.
  EXPECT_LT(cv::countNonZero(r.edges), cv::countNonZero(r.mask) / 5);
}

TEST(Renderer, BackgroundAndShadingColours) {
  Scene scene;
  scene.background = {0.0f, 0.0f, 1.0f};  // blue: BGR (255, 0, 0)
  scene.lights = {{Eigen::Vector3d(0, 0, 1), {1, 1, 1}}};  // travelling away from the camera
  scene.ambient = {0, 0, 0};
  scene.models.push_back({"box", box_model({0.5, 0.5, 0.5}), Eigen::Isometry3d::Identity(), Eigen::Vector3f(1, 0, 0)});
  const Camera cam = looking_down_z(100, 100, 10.0);
  const RenderResult r = shared_renderer().render(scene, cam);
  EXPECT_EQ(r.color.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 0, 0));
  const cv::Vec3b centre = r.color.at<cv::Vec3b>(50, 50);  // red face lit head-on
  EXPECT_GT(centre[2], 240);
  EXPECT_LT(centre[1], 70);
}

TEST(Renderer, TelecentricFullMicroscopeFrame) {
  Scene scene;
  scene.models.push_back({"box", box_model({2, 1, 1}), Eigen::Isometry3d::Identity()});
  const Camera cam = telecentric_looking_down_z(2448, 2050);
  RenderRequest req;
  req.color = false;
  req.mask = true;
  const RenderResult r = shared_renderer().render(scene, cam, req);
  ASSERT_EQ(r.mask.size(), cv::Size(2448, 2050));
  EXPECT_EQ(cv::countNonZero(r.mask), 2000 * 1000);  // 2 x 1 mm at 1000 px/mm, pixel-centre rule
}

// The coverage pass: a box edge tilted 0.1 deg from a pixel column. The pixel-centre mask keeps
// it on one column for 570 rows at a time, so a line through the mask's per-row edge is far off;
// the covered fraction of each pixel carries the edge's sub-pixel position: per row, the edge lies
// at the column where the covered fractions sum to it, and a line through those recovers the tilt
// and offset.
TEST(Renderer, CoverageKeepsASilhouetteSubPixelPosition) {
  Scene scene;
  const double tilt = deg_to_rad(0.1);
  scene.models.push_back({"box", box_model({1, 3, 1}),
                          make_isometry(Eigen::Matrix3d(Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitZ())), {0.3003, 0, 0})});
  const Camera cam = telecentric_looking_down_z(800, 1400);
  RenderRequest req;
  req.color = false;
  req.mask = true;
  req.coverage = true;
  const RenderResult r = shared_renderer().render(scene, cam, req);
  ASSERT_EQ(r.coverage.type(), CV_32FC1);
  ASSERT_EQ(r.coverage.size(), cv::Size(cam.width, cam.height));
  // The box's left face (x = -0.5 in its frame) turned by t, at world y: x = x0 - 0.5 / cos t - y tan t.
  auto true_u = [&](double v) {
    const double y = (v - 699.5) / 1000.0;
    return 399.5 + 1000.0 * (0.3003 - 0.5 / std::cos(tilt) - y * std::tan(tilt));
  };
  double max_cov_err = 0, max_mask_err = 0;
  for (int v = 300; v < 1100; v += 10) {
    // Pixels are covered right of the edge: the edge lies at (last column + 0.5) - covered sum.
    double covered = 0, masked = 0;
    for (int u = 0; u < 400; ++u) {
      covered += r.coverage.at<float>(v, u);
      masked += r.mask.at<std::uint8_t>(v, u) ? 1.0 : 0.0;
    }
    const double edge_cov = 399.5 - covered, edge_mask = 399.5 - masked;
    max_cov_err = std::max(max_cov_err, std::abs(edge_cov - true_u(v)));
    max_mask_err = std::max(max_mask_err, std::abs(edge_mask - true_u(v)));
  }
  std::cout << "[ coverage ] edge position error: coverage " << max_cov_err << " px, pixel-centre mask " << max_mask_err
            << " px\n";
  EXPECT_LT(max_cov_err, 0.2);  // 4 samples per pixel on llvmpipe: within an eighth of a pixel, plus rounding
  EXPECT_GT(max_mask_err, 0.3);
  // Fully inside and outside.
  EXPECT_FLOAT_EQ(r.coverage.at<float>(700, 600), 1.0f);
  EXPECT_FLOAT_EQ(r.coverage.at<float>(700, 20), 0.0f);
  // Not asked for: not returned.
  req.coverage = false;
  EXPECT_TRUE(shared_renderer().render(scene, cam, req).coverage.empty());
}

TEST(Renderer, RejectsImpossibleCameras) {
  Scene scene;
  Camera cam = looking_down_z(100, 100, 10);
  cam.width = 1 << 20;
  EXPECT_THROW(shared_renderer().render(scene, cam), Error);
  cam = looking_down_z(100, 100, 10);
  cam.near_mm = 0;
  EXPECT_THROW(shared_renderer().render(scene, cam), Error);
}

TEST(Renderer, ContextCanBeRequestedByPlatform) {
  // The device platform needs a GPU driver: either it works or it says why, never a crash.
  try {
    auto ctx = EglContext::create(EglPlatform::kDevice);
    EXPECT_NE(ctx->description().find("EGL device"), std::string::npos);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no OpenGL context"), std::string::npos) << e.what();
  }
  EXPECT_THROW(egl_platform_from_string("x11"), Error);
}

}  // namespace
}  // namespace loupe
