// A rendered vertex must land where cv::projectPoints (pinhole) or the telecentric formula puts
// it. Measured on the coverage mask of large triangles at many random sub-pixel placements: every
// pixel whose centre lies farther than 0.05 px inside the reference triangle must be covered and
// every pixel farther than 0.05 px outside must not. The largest distance of a disagreeing pixel
// centre from the reference edges bounds the geometric error.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "core/pose.h"
#include "gl_test_support.h"
#include "render/projection.h"

namespace loupe {
namespace {

using testing::shared_renderer;

struct Disagreement {
  double max_error_px = 0;     // largest |distance| of a pixel centre that disagrees
  int disagreeing = 0;
  int near_edge = 0;           // pixel centres within 0.05 px of an edge (test sensitivity)
};

// Signed distance of p from the triangle boundary: positive inside.
double inside_distance(const Eigen::Vector2d& p, const std::array<Eigen::Vector2d, 3>& t) {
  const double orientation = (t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x();
  double d = 1e300;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d a = t[i], b = t[(i + 1) % 3];
    const Eigen::Vector2d e = (b - a).normalized();
    const double cross = e.x() * (p - a).y() - e.y() * (p - a).x();
    d = std::min(d, orientation > 0 ? cross : -cross);
  }
  return d;
}

Disagreement compare(const cv::Mat& mask, const std::array<Eigen::Vector2d, 3>& reference,
                     const Eigen::Vector2d& shift = {0, 0}) {
  Disagreement out;
  for (int v = 0; v < mask.rows; ++v) {
    for (int u = 0; u < mask.cols; ++u) {
      const double d = inside_distance(Eigen::Vector2d(u, v) - shift, reference);
      const bool covered = mask.at<std::uint8_t>(v, u) != 0;
      if (std::abs(d) < 0.05) ++out.near_edge;
      if (covered != (d > 0)) {
        ++out.disagreeing;
        out.max_error_px = std::max(out.max_error_px, std::abs(d));
      }
    }
  }
  return out;
}

// The coverage mask of one world-frame triangle seen by `cam`.
cv::Mat render_triangle_mask(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                             const Camera& cam) {
  Scene scene;
  scene.models.push_back({"tri", testing::triangle_model(a, b, c), Eigen::Isometry3d::Identity()});
  RenderRequest req;
  req.color = false;
  req.mask = true;
  return shared_renderer().render(scene, cam, req).mask;
}

Camera pinhole_camera(double fx, double fy, double s, double cx, double cy) {
  Camera cam;
  cam.name = "pinhole";
  cam.width = 320;
  cam.height = 240;
  cam.intrinsics = PinholeIntrinsics{fx, fy, s, cx, cy, {0, 0, 0, 0, 0}};
  cam.cam_from_world = make_isometry(rotation_from_euler_zyx(0.1, -0.2, 0.15), {0.3, -0.2, 5.0});
  cam.near_mm = 0.5;
  cam.far_mm = 100;
  return cam;
}

TEST(ProjectionExactness, PinholeMatchesProjectPointsAtManySubpixelOffsets) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> frac(0.0, 1.0);
  double worst = 0;
  int near_edge = 0;
  for (int trial = 0; trial < 24; ++trial) {
    Camera cam = pinhole_camera(410.0 + 37 * frac(rng), 395.0 + 41 * frac(rng), 0.0,
                                150.0 + frac(rng) * 20, 115.0 + frac(rng) * 10);
    // A triangle in world, tilted, covering much of the image.
    const Eigen::Vector3f a(-1.6f + 0.1f * float(frac(rng)), -1.1f, 0.3f);
    const Eigen::Vector3f b(1.7f, -0.9f + 0.1f * float(frac(rng)), -0.4f);
    const Eigen::Vector3f c(0.2f, 1.3f, 0.6f * float(frac(rng)));
    const cv::Mat mask = render_triangle_mask(a, b, c, cam);

    // Reference: cv::projectPoints on the same world points.
    std::vector<cv::Point3d> obj = {{a.x(), a.y(), a.z()}, {b.x(), b.y(), b.z()}, {c.x(), c.y(), c.z()}};
    Eigen::AngleAxisd aa(cam.cam_from_world.linear());
    const Eigen::Vector3d rv = aa.angle() * aa.axis();
    const Eigen::Vector3d t = cam.cam_from_world.translation();
    const auto& in = cam.pinhole();
    cv::Mat K = (cv::Mat_<double>(3, 3) << in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(rv.x(), rv.y(), rv.z()), cv::Vec3d(t.x(), t.y(), t.z()), K,
                      cv::Mat(), img);
    std::array<Eigen::Vector2d, 3> tri;
    for (int i = 0; i < 3; ++i) tri[i] = {img[i].x, img[i].y};
    const Disagreement d = compare(mask, tri);
    worst = std::max(worst, d.max_error_px);
    near_edge += d.near_edge;
    if (trial == 0) {
      // The test can see a half-pixel mistake: the same mask against a reference moved 0.5 px.
      EXPECT_GT(compare(mask, tri, {0.5, 0.0}).max_error_px, 0.3);
      EXPECT_GT(compare(mask, tri, {0.0, 0.5}).max_error_px, 0.3);
    }
  }
  RecordProperty("max_error_px", std::to_string(worst));
  std::cout << "pinhole: largest disagreement " << worst << " px over 24 renders (" << near_edge
            << " pixel centres within 0.05 px of an edge)\n";
  EXPECT_LE(worst, 0.05);
  EXPECT_GT(near_edge, 100);  // enough pixel centres close to the edges to measure anything
}

TEST(ProjectionExactness, PinholeWithSkewMatchesCameraProject) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> frac(0.0, 1.0);
  double worst = 0;
  for (int trial = 0; trial < 12; ++trial) {
    Camera cam = pinhole_camera(420, 400, 15.0 + 10 * frac(rng), 160.3 + frac(rng), 118.7 + frac(rng));
    const Eigen::Vector3f a(-1.5f, -1.0f, 0.2f), b(1.6f, -0.8f, -0.3f),
        c(0.1f + 0.2f * float(frac(rng)), 1.2f, 0.5f);
    const cv::Mat mask = render_triangle_mask(a, b, c, cam);
    std::array<Eigen::Vector2d, 3> tri = {cam.project(a.cast<double>()), cam.project(b.cast<double>()),
                                          cam.project(c.cast<double>())};
    worst = std::max(worst, compare(mask, tri).max_error_px);
  }
  std::cout << "pinhole with skew: largest disagreement " << worst << " px\n";
  EXPECT_LE(worst, 0.05);
}

TEST(ProjectionExactness, TelecentricMatchesAffineFormula) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> frac(0.0, 1.0);
  double worst = 0;
  int near_edge = 0;
  for (int trial = 0; trial < 24; ++trial) {
    Camera cam;
    cam.name = "telecentric";
    cam.width = 320;
    cam.height = 240;
    cam.intrinsics = TelecentricIntrinsics{95.0 + 10 * frac(rng), 93.0 + 10 * frac(rng),
                                           155.0 + 10 * frac(rng), 117.0 + 6 * frac(rng)};
    cam.cam_from_world = make_isometry(rotation_from_euler_zyx(0.3, 0.2, -0.1), {0.1, 0.05, 3.0});
    cam.near_mm = -50;
    cam.far_mm = 50;
    const Eigen::Vector3f a(-1.4f + 0.05f * float(frac(rng)), -1.0f, 0.2f), b(1.5f, -0.9f, -0.5f),
        c(0.3f, 1.1f + 0.05f * float(frac(rng)), 0.4f);
    const cv::Mat mask = render_triangle_mask(a, b, c, cam);
    std::array<Eigen::Vector2d, 3> tri;
    const auto& in = cam.telecentric();
    const Eigen::Vector3f pts[3] = {a, b, c};
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d p = cam.cam_from_world * pts[i].cast<double>();
      tri[i] = {in.sx * p.x() + in.cx, in.sy * p.y() + in.cy};
    }
    const Disagreement d = compare(mask, tri);
    worst = std::max(worst, d.max_error_px);
    near_edge += d.near_edge;
  }
  std::cout << "telecentric: largest disagreement " << worst << " px over 24 renders (" << near_edge
            << " pixel centres within 0.05 px of an edge)\n";
  EXPECT_LE(worst, 0.05);
  EXPECT_GT(near_edge, 100);
}

TEST(ProjectionExactness, PixelFromClipInvertsTheHalfPixelConvention) {
  Camera cam = pinhole_camera(500, 480, 0, 159.5, 119.5);
  const Eigen::Vector3d p_cam(0.2, -0.1, 4.0);
  const Eigen::Vector4d clip = clip_from_cam(cam) * p_cam.homogeneous();
  const Eigen::Vector2d px = pixel_from_clip(clip, cam.width, cam.height);
  const Eigen::Vector2d expected = cam.pinhole().project(p_cam);
  EXPECT_NEAR(px.x(), expected.x(), 1e-9);
  EXPECT_NEAR(px.y(), expected.y(), 1e-9);
  // The principal point lands in the middle of the 320 x 240 framebuffer: ndc (0, 0).
  const Eigen::Vector4d centre = clip_from_cam(cam) * Eigen::Vector4d(0, 0, 1, 1);
  EXPECT_NEAR(centre.x() / centre.w(), 0.0, 1e-12);
  EXPECT_NEAR(centre.y() / centre.w(), 0.0, 1e-12);
}

}  // namespace
}  // namespace loupe
