// The prediction shift on synthetic frames: a bright rectangle (four edges in two directions)
// drawn 37 px right and 21 px up of where it is predicted, with a decoy edge beside one of its
// sides; the shift must be found from the pattern, not from the nearest edge.
#include "assembly/prediction_shift.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::assembly {
namespace {

PredictedLine predicted(const std::string& name, Eigen::Vector2d p1, Eigen::Vector2d p2, const std::string& cam = "C1") {
  return {name, cam, p1, p2, Line2d::through_points(p1, p2)};
}

// A rectangle [x0, x1] x [y0, y1] as four predicted lines, inset from its corners.
std::vector<PredictedLine> rectangle(double x0, double y0, double x1, double y1) {
  const double m = 20.0;
  return {predicted("top", {x0 + m, y0}, {x1 - m, y0}), predicted("bottom", {x1 - m, y1}, {x0 + m, y1}),
          predicted("left", {x0, y1 - m}, {x0, y0 + m}), predicted("right", {x1, y0 + m}, {x1, y1 - m})};
}

cv::Mat frame_with_rectangle(const Eigen::Vector2d& shift, bool decoy) {
  cv::Mat image(600, 800, CV_8UC1, cv::Scalar(40));
  cv::rectangle(image, cv::Point(static_cast<int>(200 + shift.x()), static_cast<int>(150 + shift.y())),
                cv::Point(static_cast<int>(500 + shift.x()), static_cast<int>(400 + shift.y())), cv::Scalar(200), cv::FILLED);
  // A dark groove 12 px right of the predicted left side: the nearest edge to it, but wrong.
  if (decoy) cv::rectangle(image, cv::Point(205, 100), cv::Point(215, 450), cv::Scalar(90), cv::FILLED);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.2);
  return image;
}

TEST(PredictionShift, FindsTheShiftThatPutsThePatternOnItsEdgesNotTheNearestEdge) {
  const Eigen::Vector2d truth(37.0, -21.0);
  const cv::Mat image = frame_with_rectangle(truth, true);
  const PredictionShift s = find_prediction_shift(image, rectangle(200, 150, 500, 400));
  ASSERT_TRUE(s.ok()) << s.failure;
  EXPECT_EQ(s.camera, "C1");
  EXPECT_EQ(s.lines_searched, 4);
  EXPECT_EQ(s.lines_agreeing, 4);
  // The drawn rectangle's edges lie at half-pixel positions of the filled pixels: within 1 px.
  EXPECT_LT((s.shift_px - truth).norm(), 1.0) << s.shift_px.transpose();
  EXPECT_LT(s.rms_px, 1.0);

  const auto moved = shift_predictions(rectangle(200, 150, 500, 400), s.shift_px);
  EXPECT_NEAR(moved[0].p1.x(), 220 + s.shift_px.x(), 1e-9);
  EXPECT_NEAR(moved[0].line.signed_distance(Eigen::Vector2d(300 + truth.x(), 150 + truth.y())), 0.0, 1.0);
}

TEST(PredictionShift, ParallelLinesFixTheShiftAcrossThemOnly) {
  const cv::Mat image = frame_with_rectangle({25.0, 0.0}, false);
  const std::vector<PredictedLine> sides = {predicted("left", {200, 380}, {200, 170}), predicted("right", {500, 170}, {500, 380})};
  const PredictionShift s = find_prediction_shift(image, sides);
  ASSERT_TRUE(s.ok()) << s.failure;
  EXPECT_NEAR(s.shift_px.x(), 25.0, 1.0);
  EXPECT_NEAR(s.shift_px.y(), 0.0, 1e-9);  // along the lines: no information, no shift
}

// A part's two silhouettes in a side camera whose scale is 0.8 % off its nominal (a bench as made:
// 2.6 sigma of the bench file's 0.3 %): 1800 px apart, imaged 14 px farther apart than predicted.
// A shift taken from either edge leaves all 14 px on the other; the shift half-way leaves 7 px on
// each, within their tolerance (3 px + 1.2 % of 900 px). Before, "1 of 2 lines agree".
TEST(PredictionShift, TwoParallelSilhouettesAgreeAtAScaleOffByMoreThanHalfItsTolerance) {
  cv::Mat image(1200, 2400, CV_8UC1, cv::Scalar(190));
  const double shift = 30.0;
  const double left = 300.0 - 7.0 + shift, right = 2100.0 + 7.0 + shift;  // the part, 0.8 % wider
  cv::rectangle(image, cv::Point(static_cast<int>(left), 0), cv::Point(static_cast<int>(right) - 1, 1199), cv::Scalar(8),
                cv::FILLED);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 2.0);
  const std::vector<PredictedLine> sides = {predicted("L_2a4", {300, 900}, {300, 300}, "C2"),
                                            predicted("L_2a5", {2100, 300}, {2100, 900}, "C2")};
  const PredictionShift s = find_prediction_shift(image, sides);
  ASSERT_TRUE(s.ok()) << s.failure;
  EXPECT_EQ(s.lines_agreeing, 2);
  EXPECT_NEAR(s.shift_px.x(), shift, 1.0);
  EXPECT_LT(s.rms_px, 8.0);
}

TEST(PredictionShift, SaysWhyWhenThePatternIsNotThere) {
  const cv::Mat blank(600, 800, CV_8UC1, cv::Scalar(40));
  const PredictionShift s = find_prediction_shift(blank, rectangle(200, 150, 500, 400));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.failure.find("no edge"), std::string::npos) << s.failure;

  // Beyond the search margin: the lines are not found where they are looked for.
  ShiftSearchOptions narrow;
  narrow.search_margin_px = 10.0;
  const PredictionShift far = find_prediction_shift(frame_with_rectangle({60.0, 45.0}, false), rectangle(200, 150, 500, 400), narrow);
  EXPECT_FALSE(far.ok());
}

TEST(PredictionShift, RejectsBadInput) {
  const cv::Mat image = frame_with_rectangle({0, 0}, false);
  std::vector<PredictedLine> mixed = rectangle(200, 150, 500, 400);
  mixed.push_back(predicted("other", {10, 10}, {100, 10}, "C2"));
  EXPECT_THROW(find_prediction_shift(image, mixed), Error);
  EXPECT_THROW(find_prediction_shift(cv::Mat(), rectangle(200, 150, 500, 400)), Error);
  ShiftSearchOptions bad;
  bad.inlier_px = 0.0;
  EXPECT_THROW(find_prediction_shift(image, rectangle(200, 150, 500, 400), bad), Error);
  EXPECT_FALSE(find_prediction_shift(image, {}).ok());
}

}  // namespace
}  // namespace loupe::assembly
