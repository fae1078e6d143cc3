// The contour modality without rendering: the 1D edge search on a synthetic sub-pixel edge, the
// contour model of a box (creases kept, flat diagonals dropped, facing), and a registration of
// a plate drawn with exact sub-pixel edges.
#include "tracking/contour_modality.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.h"
#include "tracking/contour_model.h"

namespace loupe::tracking {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A blurred straight edge: grey 60 on the left of the line n . (u, v) = d, 180 on the right,
// sigma-px Gaussian edge profile, plus Gaussian noise.
cv::Mat edge_image(const Eigen::Vector2d& n, double d, double sigma_px, double noise, int seed) {
  cv::Mat img(200, 200, CV_8UC1);
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, noise);
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) {
      const double s = n.dot(Eigen::Vector2d(u, v)) - d;
      const double value = 60 + 120 * 0.5 * (1 + std::erf(s / (std::sqrt(2.0) * sigma_px))) + g(rng);
      img.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(value);
    }
  return img;
}

TEST(ContourSearch, FindsASyntheticEdgeToSubPixelPrecision) {
  const Eigen::Vector2d n = Eigen::Vector2d(std::cos(20 * kDeg), std::sin(20 * kDeg));
  const double d = 103.37;
  double worst = 0;
  for (int seed = 0; seed < 5; ++seed) {
    const cv::Mat img = edge_image(n, d, 1.2, 3.0, seed);
    for (double start : {-6.3, -2.0, 0.4, 3.7, 7.9}) {
      // Start `start` px off the edge along its normal, searching within 12 px.
      const Eigen::Vector2d p = Eigen::Vector2d(100, 40) + (d - n.dot(Eigen::Vector2d(100, 40)) + start) * n;
      double offset = 0, gradient = 0;
      ASSERT_TRUE(ContourModality::search_edge(img, p, n, 12, {}, &offset, &gradient));
      worst = std::max(worst, std::abs(offset + start));
      EXPECT_GT(gradient, 0);  // dark to bright along n
      double offset_back = 0;
      ASSERT_TRUE(ContourModality::search_edge(img, p, -n, 12, {}, &offset_back, &gradient));
      EXPECT_NEAR(offset_back, -offset, 1e-9);
      EXPECT_LT(gradient, 0);
    }
  }
  EXPECT_LT(worst, 0.1);
}

TEST(ContourSearch, ReportsNoEdgeOnAFlatImageOrAtTheBorder) {
  const cv::Mat flat(100, 100, CV_8UC1, cv::Scalar(128));
  double offset = 0, gradient = 0;
  EXPECT_FALSE(ContourModality::search_edge(flat, {50, 50}, {1, 0}, 10, {}, &offset, &gradient));
  const cv::Mat img = edge_image({1, 0}, 100, 1.0, 0.0, 0);
  EXPECT_FALSE(ContourModality::search_edge(img, {195, 50}, {1, 0}, 10, {}, &offset, &gradient));
}

TEST(ContourSearch, PrefersTheNearestOfComparableEdges) {
  // Two edges, 8 px apart, the farther one a bit stronger: the nearer one is taken.
  cv::Mat img(100, 100, CV_8UC1);
  for (int v = 0; v < 100; ++v)
    for (int u = 0; u < 100; ++u)
      img.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(u < 50 ? 50 : (u < 58 ? 120 : 200));
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.0);
  double offset = 0, gradient = 0;
  ASSERT_TRUE(ContourModality::search_edge(img, {51.0, 50}, {1, 0}, 12, {}, &offset, &gradient));
  EXPECT_NEAR(51.0 + offset, 49.5, 0.2);
}

// A box as a closed mesh (8 corners, 12 triangles), like the support block.
Model box_model(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Part p;
  p.name = "box";
  for (int i = 0; i < 8; ++i)
    p.positions.emplace_back(static_cast<float>(i & 1 ? hi.x() : lo.x()), static_cast<float>(i & 2 ? hi.y() : lo.y()),
                             static_cast<float>(i & 4 ? hi.z() : lo.z()));
  const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    for (std::uint32_t i : {q[0], q[1], q[2], q[0], q[2], q[3]}) p.indices.push_back(i);
  }
  compute_normals(p, 30 * kDeg);
  Model m;
  m.name = "box";
  m.parts.push_back(p);
  return m;
}

TEST(ContourModel, BoxHasTwelveCreasesAndNoDiagonals) {
  const Model box = box_model({-3, 1, -4}, {3, 9, -1});
  ContourModelOptions o;
  o.sample_spacing_mm = 0.5;
  const ContourModel cm = ContourModel::build(box, o);
  ASSERT_EQ(cm.edges().size(), 12u);
  int samples = 0;
  for (const auto& e : cm.edges()) {
    EXPECT_TRUE(e.crease);
    EXPECT_NEAR(e.normal_1.dot(e.normal_2), 0.0, 1e-9);
    samples += e.sample_count;
  }
  // 4 edges of 6, 4 of 8, 4 of 3 mm at 0.5 mm: 48 + 64 + 24.
  EXPECT_EQ(samples, 136);
  EXPECT_EQ(cm.samples().size(), 136u);
  // Seen from above and from +Y, tilted 30 deg: the top and +Y faces show, so their 7
  // edges (4 + 4, one shared); the back, bottom and side faces' other 5 edges do not.
  Camera cam;
  cam.name = "top";
  cam.width = 100;
  cam.height = 100;
  cam.intrinsics = TelecentricIntrinsics{10, 10, 50, 50};
  cam.cam_from_world = Eigen::Isometry3d(Eigen::AngleAxisd(std::numbers::pi + 30 * kDeg, Eigen::Vector3d::UnitX()));
  const ContourViewpoint view = ContourViewpoint::of(cam, Eigen::Isometry3d::Identity());
  int shown = 0;
  for (const auto& e : cm.edges()) shown += cm.edge_may_show(e, view) ? 1 : 0;
  EXPECT_EQ(shown, 7);
  EXPECT_GT(view.towards_camera_in_model.z(), 0.5);
  EXPECT_GT(view.towards_camera_in_model.y(), 0.3);
  EXPECT_THROW(ContourModel::build(Model{}), Error);
}

// A 2 x 1.5 mm plate seen from 50 mm straight above, drawn 8x supersampled (exact sub-pixel
// edges), blurred and noisy: registering its contour from a pose 20 px off recovers the pose.
TEST(ContourModality, RegistersAPlateFromItsDrawnContour) {
  const Model plate = box_model({-1.0, -0.75, -0.2}, {1.0, 0.75, 0.0});
  auto cm = std::make_shared<const ContourModel>(ContourModel::build(plate));
  Camera cam;
  cam.name = "above";
  cam.width = 800;
  cam.height = 600;
  PinholeIntrinsics k;
  k.fx = k.fy = 10000;  // 5 um/px at 50 mm
  k.cx = 399.5;
  k.cy = 299.5;
  cam.intrinsics = k;
  cam.cam_from_world = Eigen::Isometry3d(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));
  cam.cam_from_world.translation() = Eigen::Vector3d(0, 0, 50);
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  truth.translation() = Eigen::Vector3d(0.05, -0.03, 0.0);
  // Draw the top face (the outline seen from above; the plate's sides are edge-on).
  const int ss = 8;
  cv::Mat big(cam.height * ss, cam.width * ss, CV_8UC1, cv::Scalar(40));
  std::vector<cv::Point> poly;
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(-1, -0.75, 0), Eigen::Vector3d(1, -0.75, 0),
                                  Eigen::Vector3d(1, 0.75, 0), Eigen::Vector3d(-1, 0.75, 0)}) {
    const Eigen::Vector2d px = cam.project(truth * c);
    // Pixel centre (u, v) covers [u - 0.5, u + 0.5): supersampled coordinates (u + 0.5) ss - 0.5.
    // 4 fractional bits (shift = 4): corners placed to 1/128 px.
    poly.emplace_back(static_cast<int>(std::lround(((px.x() + 0.5) * ss - 0.5) * 16)),
                      static_cast<int>(std::lround(((px.y() + 0.5) * ss - 0.5) * 16)));
  }
  cv::fillConvexPoly(big, poly, cv::Scalar(200), cv::LINE_8, 4);
  cv::Mat img;
  cv::resize(big, img, cv::Size(cam.width, cam.height), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.0);
  cv::Mat noise(img.size(), CV_16SC1);
  cv::randn(noise, 0, 3);
  img.convertTo(img, CV_16SC1);
  img += noise;
  img.convertTo(img, CV_8UC1);

  ContourModality contour(cm, cam);
  EXPECT_THROW(contour.set_image(cv::Mat(10, 10, CV_8UC1)), Error);
  contour.set_image(img);
  RegistrationOptions o;
  o.dof = {true, true, false, false, false, true};  // in-plane: depth is a scale we do not test here
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.translation() = Eigen::Vector3d(0.05 + 0.06, -0.03 - 0.05, 0.0);  // ~16 px off
  const RegistrationResult r = register_pose({&contour}, start, o);
  ASSERT_FALSE(r.lost) << r.lost_reason;
  EXPECT_TRUE(r.converged) << r.stop_reason;
  EXPECT_LT(r.e_av_px, 0.3);
  EXPECT_LT((r.world_from_model.translation() - truth.translation()).norm(), 0.1 * 0.005);  // 0.1 px
  EXPECT_LT(Eigen::AngleAxisd(r.world_from_model.linear() * truth.linear().transpose()).angle(), 0.02 * kDeg);
  EXPECT_GT(r.feature_count, 100);
  EXPECT_FALSE(contour.correspondences().empty());
}

TEST(ContourModality, LostWhenTheImageShowsNothing) {
  const Model plate = box_model({-1.0, -0.75, -0.2}, {1.0, 0.75, 0.0});
  auto cm = std::make_shared<const ContourModel>(ContourModel::build(plate));
  Camera cam;
  cam.name = "above";
  cam.width = 800;
  cam.height = 600;
  PinholeIntrinsics k;
  k.fx = k.fy = 10000;
  k.cx = 399.5;
  k.cy = 299.5;
  cam.intrinsics = k;
  cam.cam_from_world = Eigen::Isometry3d(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));
  cam.cam_from_world.translation() = Eigen::Vector3d(0, 0, 50);
  ContourModality contour(cm, cam);
  contour.set_image(cv::Mat(600, 800, CV_8UC1, cv::Scalar(90)));
  const RegistrationResult r = register_pose({&contour}, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(r.lost);
  EXPECT_NE(r.lost_reason.find("too few features"), std::string::npos) << r.lost_reason;
  EXPECT_THROW(ContourModality(nullptr, cam), Error);
}

}  // namespace
}  // namespace loupe::tracking
