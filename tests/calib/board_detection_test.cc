// Board detection on synthetic views with known truth: a chessboard texture warped by a known
// homography (supersampled 4x, then area-averaged, so edges are anti-aliased as in a camera) must
// give its corners where the homography puts them, with both OpenCV chessboard detectors; a
// ChArUco board likewise; a blank image is "not found" with a reason, never an exception.
#include <gtest/gtest.h>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/board_detection.h"
#include "core/error.h"

namespace loupe::calib {
namespace {

constexpr int kSquarePx = 40, kMarginPx = 40;

// A chessboard texture with `inner` inner corners; inner corner (col, row) lies at pixel
// (kMarginPx + (col + 1) * kSquarePx - 0.5, ...) (OpenCV's pixel centres).
cv::Mat chessboard_texture(cv::Size inner) {
  const cv::Size squares(inner.width + 1, inner.height + 1);
  cv::Mat img(squares.height * kSquarePx + 2 * kMarginPx, squares.width * kSquarePx + 2 * kMarginPx, CV_8U,
              cv::Scalar(255));
  for (int r = 0; r < squares.height; ++r) {
    for (int c = 0; c < squares.width; ++c) {
      if ((r + c) % 2 == 0) {
        cv::rectangle(img, cv::Rect(kMarginPx + c * kSquarePx, kMarginPx + r * kSquarePx, kSquarePx, kSquarePx),
                      cv::Scalar(0), cv::FILLED);
      }
    }
  }
  return img;
}

// Warps the texture by H (texture px -> image px) into an image of `size`, supersampled 4x.
cv::Mat warp(const cv::Mat& texture, const cv::Matx33d& H, cv::Size size) {
  constexpr int kS = 4;
  // Image pixel x corresponds to supersampled pixel kS x + (kS - 1) / 2 (area averaging).
  const cv::Matx33d up(kS, 0, (kS - 1) / 2.0, 0, kS, (kS - 1) / 2.0, 0, 0, 1);
  cv::Mat big;
  cv::warpPerspective(texture, big, up * H, size * kS, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(200));
  cv::Mat out;
  cv::resize(big, out, size, 0, 0, cv::INTER_AREA);
  return out;
}

cv::Point2d apply(const cv::Matx33d& H, cv::Point2d p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1);
  return {q[0] / q[2], q[1] / q[2]};
}

// A mild perspective view of the texture in a 640 x 480 image.
cv::Matx33d view_homography(cv::Size texture) {
  const std::vector<cv::Point2f> from = {{0, 0},
                                         {static_cast<float>(texture.width), 0},
                                         {static_cast<float>(texture.width), static_cast<float>(texture.height)},
                                         {0, static_cast<float>(texture.height)}};
  const std::vector<cv::Point2f> to = {{92, 71}, {560, 98}, {530, 420}, {70, 392}};
  return cv::Matx33d(cv::getPerspectiveTransform(from, to));
}

class ChessboardDetection : public ::testing::TestWithParam<BoardDetector> {};

TEST_P(ChessboardDetection, FindsTheCornersWhereTheHomographyPutsThem) {
  BoardSpec spec;
  spec.detector = GetParam();
  spec.size = {9, 6};
  spec.square_mm = 25;
  const cv::Mat texture = chessboard_texture(spec.size);
  const cv::Matx33d H = view_homography(texture.size());
  const cv::Mat image = warp(texture, H, {640, 480});
  const BoardDetection d = detect_board(image, spec);
  ASSERT_TRUE(d.found) << d.failure_reason;
  EXPECT_TRUE(d.failure_reason.empty());
  ASSERT_EQ(d.image_points.size(), 54u);
  ASSERT_EQ(d.object_points.size(), 54u);
  // The detector may start from either end of the board: match each corner by its object point,
  // trying both orderings (row-major from the top-left or from the bottom-right).
  double best_max = 1e9;
  for (bool reversed : {false, true}) {
    double max_err = 0;
    for (std::size_t k = 0; k < 54; ++k) {
      const cv::Point3f& X = d.object_points[reversed ? 53 - k : k];
      const int col = static_cast<int>(std::lround(X.x / 25.0)), row = static_cast<int>(std::lround(X.y / 25.0));
      const cv::Point2d truth =
          apply(H, {kMarginPx + (col + 1) * kSquarePx - 0.5, kMarginPx + (row + 1) * kSquarePx - 0.5});
      max_err = std::max(max_err, cv::norm(cv::Point2d(d.image_points[k]) - truth));
    }
    best_max = std::min(best_max, max_err);
  }
  EXPECT_LT(best_max, 0.15) << "max corner error (px)";
}

INSTANTIATE_TEST_SUITE_P(BothDetectors, ChessboardDetection,
                         ::testing::Values(BoardDetector::kClassic, BoardDetector::kSectorBased),
                         [](const auto& info) { return to_string(info.param); });

TEST(BoardDetection, ABlankImageIsNotFoundWithAReason) {
  const cv::Mat blank(480, 640, CV_8U, cv::Scalar(128));
  for (BoardDetector detector : {BoardDetector::kClassic, BoardDetector::kSectorBased}) {
    BoardSpec spec;
    spec.detector = detector;
    const BoardDetection d = detect_board(blank, spec);
    EXPECT_FALSE(d.found);
    EXPECT_NE(d.failure_reason.find("no 9 x 6 chessboard found"), std::string::npos) << d.failure_reason;
    EXPECT_TRUE(d.image_points.empty());
  }
  BoardSpec charuco;
  charuco.detector = BoardDetector::kCharuco;
  charuco.size = {5, 7};
  charuco.square_mm = 10;
  charuco.marker_mm = 7;
  const BoardDetection d = detect_board(blank, charuco);
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.failure_reason.find("no ArUco markers of DICT_4X4_50 found"), std::string::npos) << d.failure_reason;
}

TEST(BoardDetection, FindsAChArucoBoardAndItsCornerIds) {
  BoardSpec spec;
  spec.detector = BoardDetector::kCharuco;
  spec.size = {6, 5};  // squares
  spec.square_mm = 10;
  spec.marker_mm = 7;
  const cv::Ptr<cv::aruco::CharucoBoard> board = cv::aruco::CharucoBoard::create(
      6, 5, 10.f, 7.f, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50));
  cv::Mat texture;
  board->draw({6 * 60 + 80, 5 * 60 + 80}, texture, 40, 1);
  const cv::Matx33d H = view_homography(texture.size());
  const cv::Mat image = warp(texture, H, {640, 480});
  const BoardDetection d = detect_board(image, spec);
  ASSERT_TRUE(d.found) << d.failure_reason;
  EXPECT_EQ(d.image_points.size(), 20u);  // (6 - 1) x (5 - 1) inner corners, all visible
  ASSERT_EQ(d.object_points.size(), d.image_points.size());
  // Object points (mm) and image points must be related by one homography, to well under a pixel.
  std::vector<cv::Point2f> plane;
  for (const cv::Point3f& X : d.object_points) {
    EXPECT_EQ(X.z, 0.0f);
    plane.emplace_back(X.x, X.y);
  }
  const cv::Mat G = cv::findHomography(plane, d.image_points, 0);
  ASSERT_FALSE(G.empty());
  std::vector<cv::Point2f> mapped;
  cv::perspectiveTransform(plane, mapped, G);
  double max_err = 0;
  for (std::size_t k = 0; k < mapped.size(); ++k) max_err = std::max(max_err, cv::norm(mapped[k] - d.image_points[k]));
  EXPECT_LT(max_err, 0.2);
  // And each corner sits on the warped texture's corner (60 px squares from a 40 px margin, in
  // OpenCV's pixel convention: this catches the aruco module's +0.5 px shift, board_detection.cc).
  double max_truth = 0;
  cv::Point2d mean_offset(0, 0);
  for (std::size_t k = 0; k < d.image_points.size(); ++k) {
    const cv::Point3f& X = d.object_points[k];
    const cv::Point2d truth = apply(H, {40 + X.x / 10.0 * 60 - 0.5, 40 + X.y / 10.0 * 60 - 0.5});
    const cv::Point2d e = cv::Point2d(d.image_points[k]) - truth;
    max_truth = std::max(max_truth, cv::norm(e));
    mean_offset += e / static_cast<double>(d.image_points.size());
  }
  EXPECT_LT(max_truth, 0.3);
  EXPECT_LT(cv::norm(mean_offset), 0.1) << mean_offset;
}

TEST(BoardDetection, ObjectPointsAreRowMajorInMillimetres) {
  BoardSpec spec;
  spec.size = {4, 3};
  spec.square_mm = 2.5;
  const std::vector<cv::Point3f> p = spec.object_points();
  ASSERT_EQ(p.size(), 12u);
  EXPECT_EQ(p[0], cv::Point3f(0, 0, 0));
  EXPECT_EQ(p[1], cv::Point3f(2.5f, 0, 0));
  EXPECT_EQ(p[4], cv::Point3f(0, 2.5f, 0));
  EXPECT_EQ(p[11], cv::Point3f(7.5f, 5.0f, 0));
}

TEST(BoardDetection, BadSpecsAreErrorsThatNameThem) {
  BoardSpec spec;
  spec.square_mm = 0;
  EXPECT_THROW(spec.check(), Error);
  spec.square_mm = 10;
  spec.size = {1, 6};
  EXPECT_THROW(spec.check(), Error);
  spec.detector = BoardDetector::kCharuco;
  spec.size = {5, 7};
  spec.marker_mm = 12;  // larger than the square
  EXPECT_THROW(spec.check(), Error);
  spec.marker_mm = 7;
  spec.dictionary = "DICT_9X9_1";
  try {
    spec.check();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("DICT_9X9_1"), std::string::npos) << e.what();
  }
  spec.dictionary = "4X4_50";  // the prefix is optional
  EXPECT_NO_THROW(spec.check());
  spec.size = {20, 20};  // 200 markers, more than DICT_4X4_50 holds
  EXPECT_THROW(spec.check(), Error);
  EXPECT_THROW(parse_board_detector("harris"), Error);
  EXPECT_EQ(parse_board_detector("sb"), BoardDetector::kSectorBased);
  EXPECT_THROW(detect_board(cv::Mat(), BoardSpec{}), Error);
}

}  // namespace
}  // namespace loupe::calib
