// The wizard's coverage measure (ROS camera_calibration's X, Y, Size, Skew, its bars and the
// corner heat map), checked against values worked out by hand for boards drawn straight into the
// image and for a board projected through a pinhole camera.
#include "calib/board_coverage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "core/error.h"

namespace loupe::calib {
namespace {

// A pattern.width x pattern.height grid, row-major: corner (i, j) at origin + i * step_u + j * step_v.
std::vector<cv::Point2f> grid(cv::Size pattern, cv::Point2f origin, cv::Point2f step_u, cv::Point2f step_v) {
  std::vector<cv::Point2f> corners;
  for (int j = 0; j < pattern.height; ++j) {
    for (int i = 0; i < pattern.width; ++i) corners.push_back(origin + static_cast<float>(i) * step_u + static_cast<float>(j) * step_v);
  }
  return corners;
}

TEST(BoardCoverage, AnUprightRectangleHasTheHandWorkedParams) {
  // Outside corners (100, 100) - (300, 200): area 20000, border sqrt(20000) = 141.421.
  const auto corners = grid({3, 2}, {100, 100}, {100, 0}, {0, 100});
  const OutsideCorners o = outside_corners(corners, {3, 2});
  EXPECT_EQ(o.up_right, cv::Point2f(300, 100));
  EXPECT_EQ(o.down_left, cv::Point2f(100, 200));
  const BoardViewParams p = board_view_params(corners, {3, 2}, {1000, 500});
  const double border = std::sqrt(20000.0);
  EXPECT_NEAR(p.x, (200 - border / 2) / (1000 - border), 1e-12);  // 0.150585
  EXPECT_NEAR(p.x, 0.150585, 1e-6);
  EXPECT_NEAR(p.y, (150 - border / 2) / (500 - border), 1e-12);  // 0.221121
  EXPECT_NEAR(p.y, 0.221121, 1e-6);
  EXPECT_NEAR(p.size, 0.2, 1e-12);  // sqrt(20000 / 500000)
  EXPECT_NEAR(p.skew, 0.0, 1e-7);
}

TEST(BoardCoverage, ShearGivesSkewAndClampsAtOne) {
  // Rows shifted by 50 px: at up_right, (-200, 0) and (50, 100) make acos(-1/sqrt(5)) = 116.565 deg.
  const auto sheared = grid({3, 2}, {100, 100}, {100, 0}, {50, 100});
  const BoardViewParams p = board_view_params(sheared, {3, 2}, {1000, 500});
  EXPECT_NEAR(p.skew, 2 * (std::acos(-1 / std::sqrt(5.0)) - CV_PI / 2), 1e-6);  // 0.927295
  EXPECT_NEAR(p.skew, 0.927295, 1e-6);
  EXPECT_NEAR(p.size, 0.2, 1e-12);  // a parallelogram of the same base and height
  const auto very = grid({3, 2}, {100, 100}, {100, 0}, {150, 100});
  EXPECT_EQ(board_view_params(very, {3, 2}, {1000, 500}).skew, 1.0);
}

TEST(BoardCoverage, PositionIsClampedToTheImage) {
  // Mean u = 20 is left of border / 2 = 50: X clamps to 0; a board wider than the image is centred.
  const auto left = grid({2, 2}, {-30, 200}, {100, 0}, {0, 100});
  EXPECT_EQ(board_view_params(left, {2, 2}, {1000, 500}).x, 0.0);
  const auto right = grid({2, 2}, {1100, 200}, {100, 0}, {0, 100});
  EXPECT_EQ(board_view_params(right, {2, 2}, {1000, 500}).x, 1.0);
  const auto wide = grid({2, 2}, {0, 0}, {400, 0}, {0, 400});
  const BoardViewParams w = board_view_params(wide, {2, 2}, {300, 300});
  EXPECT_EQ(w.x, 0.5);
  EXPECT_EQ(w.y, 0.5);
}

TEST(BoardCoverage, ProjectedFrontoParallelBoardIsCentredAndSized) {
  // 9 x 6 inner corners of 25 mm squares (200 x 125 mm outside) at 1000 mm with f = 1000 px: a
  // 200 x 125 px board centred on (320, 240) of a 640 x 480 image.
  const cv::Size pattern{9, 6};
  std::vector<cv::Point3f> board;
  for (int j = 0; j < pattern.height; ++j) {
    for (int i = 0; i < pattern.width; ++i) board.emplace_back(25.f * i - 100.f, 25.f * j - 62.5f, 0.f);
  }
  const cv::Matx33d K(1000, 0, 320, 0, 1000, 240, 0, 0, 1);
  std::vector<cv::Point2f> uv;
  cv::projectPoints(board, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 1000), K, cv::noArray(), uv);
  const BoardViewParams p = board_view_params(uv, pattern, {640, 480});
  EXPECT_NEAR(p.x, 0.5, 1e-6);
  EXPECT_NEAR(p.y, 0.5, 1e-6);
  EXPECT_NEAR(p.size, std::sqrt(200.0 * 125.0 / (640 * 480)), 1e-6);  // 0.285272
  EXPECT_NEAR(p.skew, 0.0, 1e-6);
  // Turned 30 degrees about the board's x axis, the far edge is shorter: the corner angle leaves 90.
  std::vector<cv::Point2f> tilted;
  cv::projectPoints(board, cv::Vec3d(30 * CV_PI / 180, 0, 0), cv::Vec3d(0, 0, 1000), K, cv::noArray(), tilted);
  const BoardViewParams t = board_view_params(tilted, pattern, {640, 480});
  EXPECT_GT(t.skew, 0.05);
  EXPECT_LT(t.size, p.size);  // foreshortened
}

TEST(BoardCoverage, DistanceIsL1) {
  EXPECT_NEAR(params_distance({0.1, 0.2, 0.3, 0.4}, {0.2, 0.0, 0.35, 0.4}), 0.1 + 0.2 + 0.05, 1e-12);
  EXPECT_EQ(params_distance({0.5, 0.5, 0.2, 0.1}, {0.5, 0.5, 0.2, 0.1}), 0.0);
}

TEST(BoardCoverage, BarsAreSpreadOverFullRange) {
  const CoverageBars none = coverage_bars({});
  EXPECT_EQ(none.views, 0);
  EXPECT_EQ(none.x.progress, 0.0);
  EXPECT_FALSE(none.complete());
  const CoverageBars b = coverage_bars({{0.2, 0.3, 0.1, 0.0}, {0.55, 0.4, 0.2, 0.25}, {0.4, 0.35, 0.15, 0.1}});
  EXPECT_EQ(b.views, 3);
  EXPECT_NEAR(b.x.progress, 0.35 / 0.7, 1e-12);
  EXPECT_NEAR(b.x.min, 0.2, 1e-12);
  EXPECT_NEAR(b.x.max, 0.55, 1e-12);
  EXPECT_NEAR(b.y.progress, 0.1 / 0.7, 1e-12);
  // Size and Skew count from 0: a set of small boards is not a spread of sizes.
  EXPECT_NEAR(b.size.progress, 0.2 / 0.4, 1e-12);
  EXPECT_NEAR(b.size.min, 0.1, 1e-12);
  EXPECT_NEAR(b.skew.progress, 0.25 / 0.5, 1e-12);
  EXPECT_FALSE(b.complete());
  const CoverageBars full = coverage_bars({{0.0, 0.0, 0.1, 0.0}, {1.0, 0.8, 0.5, 0.6}});
  EXPECT_EQ(full.x.progress, 1.0);  // 1.0 / 0.7 clamped
  EXPECT_EQ(full.y.progress, 1.0);
  EXPECT_EQ(full.size.progress, 1.0);
  EXPECT_EQ(full.skew.progress, 1.0);
  EXPECT_TRUE(full.complete());
}

TEST(BoardCoverage, HeatMapCountsCornersPerCell) {
  // 1000 x 500 image: cells of 100 x 50 px.
  const std::vector<std::vector<cv::Point2f>> views{
      {{0, 0}, {99.4f, 49.4f}, {100, 0}, {999.4f, 499.4f}},
      {{0, 0}, {-0.6f, 10}, {550, 260}, {1000, 10}},  // the second and fourth are outside
      {{560, 270}}};                                 // a partial list counts too
  const cv::Mat heat = corner_heat_map(views, {1000, 500});
  ASSERT_EQ(heat.size(), cv::Size(10, 10));
  ASSERT_EQ(heat.type(), CV_32S);
  EXPECT_EQ(heat.at<int>(0, 0), 3);
  EXPECT_EQ(heat.at<int>(0, 1), 1);
  EXPECT_EQ(heat.at<int>(9, 9), 1);
  EXPECT_EQ(heat.at<int>(5, 5), 2);
  EXPECT_EQ(cv::sum(heat)[0], 7.0);
  EXPECT_EQ(cv::sum(corner_heat_map(views, {1000, 500}, 4))[0], 7.0);
}

TEST(BoardCoverage, ChArUcoPatternIsSquaresMinusOne) {
  BoardSpec spec;
  spec.size = {9, 6};
  EXPECT_EQ(inner_corner_pattern(spec), cv::Size(9, 6));
  spec.detector = BoardDetector::kCharuco;
  spec.size = {5, 7};
  EXPECT_EQ(inner_corner_pattern(spec), cv::Size(4, 6));
}

TEST(BoardCoverage, BadInputIsAnErrorThatSaysWhat) {
  const auto partial = grid({8, 5}, {10, 10}, {10, 0}, {0, 10});  // 40 corners
  try {
    board_view_params(partial, {9, 6}, {640, 480});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("40 corners for a 9 x 6 pattern (54 expected)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("partial"), std::string::npos) << e.what();
  }
  const auto full = grid({3, 2}, {100, 100}, {100, 0}, {0, 100});
  EXPECT_THROW(board_view_params(full, {3, 2}, {0, 480}), Error);
  EXPECT_THROW(board_view_params(full, {6, 1}, {640, 480}), Error);
  auto nan = full;
  nan[4].x = std::nanf("");
  EXPECT_THROW(board_view_params(nan, {3, 2}, {640, 480}), Error);
  const auto flat = grid({3, 2}, {100, 100}, {0, 0}, {0, 100});  // every row one point
  EXPECT_THROW(board_view_params(flat, {3, 2}, {640, 480}), Error);
  EXPECT_THROW(corner_heat_map({}, {640, 480}, 0), Error);
}

}  // namespace
}  // namespace loupe::calib
