// The wizard's auto-capture on synthetic frames: a 9 x 6 chessboard (5 mm squares) posed in front
// of a pinhole camera (f = 3000 px, 640 x 480, 6 px per mm at 500 mm), its corners projected with
// cv::projectPoints and its image rendered with cv::warpPerspective of a board texture (plus
// cv::GaussianBlur for a known blur). Each refusal is produced once, and the blur and tilt
// estimators are checked against the sigmas and tilts that made the frames.
#include "calib/capture_rule.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::calib {
namespace {

constexpr double kDeg = CV_PI / 180;

struct Frame {
  cv::Mat grey;
  BoardDetection detection;
};

struct Pose {
  double x_mm = 0, y_mm = 0;  // board centre in the camera frame (z is the scene's distance)
  double tilt_deg = 0;        // about an axis in the board plane...
  double axis_deg = 0;        // ... at this angle from the board's x axis
  double spin_deg = 0;        // about the board's normal
  double blur_sigma_px = 0;
};

struct Scene {
  cv::Size image{640, 480};
  cv::Size pattern{9, 6};
  double square_mm = 5;
  double z_mm = 500;
  cv::Matx33d K = cv::Matx33d(3000, 0, 319.5, 0, 3000, 239.5, 0, 0, 1);
  int texels_per_square = 30;

  std::vector<cv::Point3f> board() const {
    std::vector<cv::Point3f> points;
    for (int j = 0; j < pattern.height; ++j) {
      for (int i = 0; i < pattern.width; ++i) {
        points.emplace_back(static_cast<float>(i * square_mm), static_cast<float>(j * square_mm), 0.f);
      }
    }
    return points;
  }

  void pose(const Pose& p, cv::Vec3d& rvec, cv::Vec3d& tvec) const {
    const double a = p.axis_deg * kDeg;
    cv::Matx33d tilt, spin;
    cv::Rodrigues(cv::Vec3d(std::cos(a), std::sin(a), 0) * (p.tilt_deg * kDeg), tilt);
    cv::Rodrigues(cv::Vec3d(0, 0, p.spin_deg * kDeg), spin);
    const cv::Matx33d R = tilt * spin;
    cv::Rodrigues(R, rvec);
    const cv::Vec3d centre((pattern.width - 1) * square_mm / 2, (pattern.height - 1) * square_mm / 2, 0);
    tvec = cv::Vec3d(p.x_mm, p.y_mm, z_mm) - R * centre;
  }

  // The board's squares with one white square of margin; inner corner (i, j) lies at texel
  // ((i + 2) s - 0.5, (j + 2) s - 0.5) in OpenCV's pixel convention.
  cv::Mat texture() const {
    const int s = texels_per_square;
    cv::Mat t(s * (pattern.height + 3), s * (pattern.width + 3), CV_8U, cv::Scalar(210));
    for (int b = 0; b <= pattern.height; ++b) {
      for (int a = 0; a <= pattern.width; ++a) {
        if ((a + b) % 2 == 0) t(cv::Rect((a + 1) * s, (b + 1) * s, s, s)).setTo(40);
      }
    }
    return t;
  }

  Frame frame(const Pose& p) const {
    cv::Vec3d rvec, tvec;
    pose(p, rvec, tvec);
    Frame f;
    f.detection.found = true;
    f.detection.object_points = board();
    cv::projectPoints(f.detection.object_points, rvec, tvec, K, cv::noArray(), f.detection.image_points);
    // Image from board plane: K [r1 r2 t]; board plane from texture: the inverse of the layout above.
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    const cv::Matx33d image_from_board = K * cv::Matx33d(R(0, 0), R(0, 1), tvec[0], R(1, 0), R(1, 1), tvec[1],
                                                         R(2, 0), R(2, 1), tvec[2]);
    const double k = square_mm / texels_per_square;  // mm per texel
    const double o = 0.5 * k - 2 * square_mm;          // board x (and y) of texel 0
    const cv::Matx33d board_from_texture(k, 0, o, 0, k, o, 0, 0, 1);
    cv::warpPerspective(texture(), f.grey, cv::Mat(image_from_board * board_from_texture), image, cv::INTER_LINEAR,
                        cv::BORDER_CONSTANT, cv::Scalar(128));
    if (p.blur_sigma_px > 0) cv::GaussianBlur(f.grey, f.grey, cv::Size(0, 0), p.blur_sigma_px);
    return f;
  }
};

// Feeds the frame, and again 0.9 s later (still long enough) unless the first was kept already
// (the board was still before); returns the last decision.
CaptureDecision settle(CaptureRule& rule, double& t, const Frame& f, bool force = false) {
  CaptureDecision d = rule.feed(t, f.grey, f.detection, force);
  t += 0.9;
  if (!d.capture) d = rule.feed(t, f.grey, f.detection, force);
  t += 0.1;
  return d;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class CaptureRuleTest : public ::testing::Test {
 protected:
  Scene scene;
  CaptureRule rule{scene.pattern, scene.image};
  double t = 0;
};

TEST_F(CaptureRuleTest, TheRenderedBoardMatchesItsCorners) {
  // The corners sit where the texture's black and white squares meet: the 7 x 7 pixels around
  // each corner hold both colours.
  const Frame f = scene.frame({});
  for (const cv::Point2f& c : f.detection.image_points) {
    const cv::Rect around(cvRound(c.x) - 3, cvRound(c.y) - 3, 7, 7);
    double lo, hi;
    cv::minMaxLoc(f.grey(around), &lo, &hi);
    EXPECT_LT(lo, 60);
    EXPECT_GT(hi, 190);
  }
  EXPECT_NEAR(f.detection.image_points[0].x, 319.5 - 120, 1e-3);  // 4 squares of 30 px left of the centre
  EXPECT_EQ(f.grey.at<uchar>(cvRound(239.5 - 75 - 15), cvRound(319.5 - 120 - 15)), 40);  // the first square is black
  EXPECT_EQ(f.grey.at<uchar>(cvRound(239.5 - 75 - 15), cvRound(319.5 - 120 + 15)), 210);
}

TEST_F(CaptureRuleTest, NoBoardIsRefusedEvenWhenForced) {
  Frame f = scene.frame({});
  f.detection.found = false;
  f.detection.failure_reason = "no 9 x 6 chessboard found";
  f.detection.image_points.clear();
  f.detection.object_points.clear();
  const CaptureDecision d = rule.feed(t, f.grey, f.detection);
  EXPECT_FALSE(d.capture);
  EXPECT_EQ(d.refusal, CaptureRefusal::kNoBoard);
  EXPECT_EQ(d.message, "no board: no 9 x 6 chessboard found");
  EXPECT_EQ(rule.feed(t, f.grey, f.detection, true).refusal, CaptureRefusal::kNoBoard);
  EXPECT_TRUE(rule.kept().empty());
}

TEST_F(CaptureRuleTest, PartialBoardIsRefused) {
  Frame f = scene.frame({});
  f.detection.image_points.resize(40);
  f.detection.object_points.resize(40);
  const CaptureDecision d = rule.feed(t, f.grey, f.detection, true);
  EXPECT_EQ(d.refusal, CaptureRefusal::kPartialBoard);
  EXPECT_TRUE(contains(d.message, "40 of 54 corners seen")) << d.message;
}

TEST_F(CaptureRuleTest, MovingOrNotYetStillIsRefused) {
  const Frame centre = scene.frame({});
  CaptureDecision d = rule.feed(0.0, centre.grey, centre.detection);
  EXPECT_EQ(d.refusal, CaptureRefusal::kMoving);
  EXPECT_TRUE(std::isnan(d.motion_px));  // nothing to compare with yet
  d = rule.feed(0.5, centre.grey, centre.detection);
  EXPECT_EQ(d.refusal, CaptureRefusal::kMoving);
  EXPECT_NEAR(d.still_for_s, 0.5, 1e-12);
  EXPECT_EQ(d.message, "moving: still for 0.5 s of 0.8 s: hold the board still");
  d = rule.feed(0.85, centre.grey, centre.detection);
  EXPECT_TRUE(d.capture) << d.message;
  EXPECT_EQ(rule.kept().size(), 1u);
  // 0.5 mm at 6 px per mm: every corner moves 3 px, and the still clock starts again.
  const Frame moved = scene.frame({0.5, 0});
  d = rule.feed(0.9, moved.grey, moved.detection);
  EXPECT_EQ(d.refusal, CaptureRefusal::kMoving);
  EXPECT_NEAR(d.motion_px, 3.0, 1e-3);
  EXPECT_EQ(d.still_for_s, 0.0);
  EXPECT_TRUE(contains(d.message, "corners moved 3.0 px since the last frame (still is <= 1 px)")) << d.message;
  // A frame without the board breaks the chain: the next one starts the clock afresh.
  BoardDetection none;
  rule.feed(1.0, moved.grey, none);
  EXPECT_EQ(rule.feed(1.1, moved.grey, moved.detection).still_for_s, 0.0);
}

TEST_F(CaptureRuleTest, TooSimilarNamesTheViewAndByHowMuch) {
  ASSERT_TRUE(settle(rule, t, scene.frame({})).capture);
  // 10 mm = 60 px to the right: X moves by 60 / (640 - sqrt(240 * 150)) = 0.1332.
  const CaptureDecision d = settle(rule, t, scene.frame({10, 0}));
  EXPECT_EQ(d.refusal, CaptureRefusal::kTooSimilar);
  ASSERT_TRUE(d.nearest_view.has_value());
  EXPECT_EQ(*d.nearest_view, 0u);
  EXPECT_NEAR(d.nearest_distance, 60 / (640 - std::sqrt(240.0 * 150)), 1e-4);
  EXPECT_TRUE(contains(d.message, "distance 0.133 to kept view 1 is below 0.2 (short by 0.067)")) << d.message;
  // Twice as far is a new view.
  const CaptureDecision far = settle(rule, t, scene.frame({20, 0}));
  EXPECT_TRUE(far.capture) << far.message;
  EXPECT_EQ(far.message.rfind("kept view 2 (X 0.77", 0), 0u) << far.message;
  EXPECT_EQ(rule.kept().size(), 2u);
}

TEST_F(CaptureRuleTest, NearTheBorderIsRefused) {
  // 32.5 mm = 195 px right: the last column of corners at u = 319.5 + 120 + 195 = 634.5, 4.5 px in.
  const CaptureDecision d = settle(rule, t, scene.frame({32.5, 0}), true);
  EXPECT_EQ(d.refusal, CaptureRefusal::kNearBorder);
  EXPECT_TRUE(contains(d.message, "corner 8 at (634.5, 164.5) is 4.5 px from the right edge (keep 8 px clear)"))
      << d.message;
  // 2 mm less and the margin is kept.
  EXPECT_TRUE(settle(rule, t, scene.frame({30.5, 0})).capture);
}

TEST_F(CaptureRuleTest, TiltedTooFarIsRefused) {
  const CaptureDecision d = settle(rule, t, scene.frame({0, 0, 45, 30}), true);
  EXPECT_EQ(d.refusal, CaptureRefusal::kTilted);
  EXPECT_NEAR(d.tilt_rad / kDeg, 45, 1.0);
  EXPECT_TRUE(contains(d.message, "more than 35 deg")) << d.message;
  const CaptureDecision ok = settle(rule, t, scene.frame({0, 0, 25, 30}));
  EXPECT_TRUE(ok.capture) << ok.message;
  EXPECT_NEAR(ok.tilt_rad / kDeg, 25, 1.0);
}

TEST_F(CaptureRuleTest, BlurredIsRefused) {
  Pose blurred;
  blurred.blur_sigma_px = 4;
  const CaptureDecision d = settle(rule, t, scene.frame(blurred), true);
  EXPECT_EQ(d.refusal, CaptureRefusal::kBlurred);
  EXPECT_NEAR(d.blur_sigma_px, 4, 1.2);
  EXPECT_TRUE(contains(d.message, "more than 2.5 px")) << d.message;
  // A grey field has no edges: blurred too, with the reason.
  Frame blank = scene.frame({});
  blank.grey.setTo(128);
  const CaptureDecision none = settle(rule, t, blank, true);
  EXPECT_EQ(none.refusal, CaptureRefusal::kBlurred);
  EXPECT_TRUE(contains(none.message, "no edges to measure")) << none.message;
  Pose soft;
  soft.blur_sigma_px = 1.5;
  const CaptureDecision ok = settle(rule, t, scene.frame(soft));
  EXPECT_TRUE(ok.capture) << ok.message;
}

TEST_F(CaptureRuleTest, ForceSkipsStillnessAndSimilarityOnly) {
  const Frame centre = scene.frame({});
  CaptureDecision d = rule.feed(0.0, centre.grey, centre.detection, true);  // not still for 0.8 s
  EXPECT_TRUE(d.capture) << d.message;
  EXPECT_TRUE(contains(d.message, "(manual)"));
  d = rule.feed(0.1, centre.grey, centre.detection, true);  // same place as view 1
  EXPECT_TRUE(d.capture) << d.message;
  const Frame moving = scene.frame({2, 0});
  d = rule.feed(0.2, moving.grey, moving.detection, true);  // 12 px since the last frame
  EXPECT_TRUE(d.capture) << d.message;
  EXPECT_EQ(rule.kept().size(), 3u);
  EXPECT_EQ(rule.feed(0.3, moving.grey, moving.detection).refusal, CaptureRefusal::kMoving);
}

TEST_F(CaptureRuleTest, KeepAndDropUndo) {
  ASSERT_TRUE(settle(rule, t, scene.frame({})).capture);
  const BoardViewParams first = rule.kept()[0];
  rule.drop(0);
  EXPECT_TRUE(rule.kept().empty());
  const CaptureDecision again = settle(rule, t, scene.frame({}));  // no longer similar to anything
  EXPECT_TRUE(again.capture) << again.message;
  rule.keep({0.9, 0.9, 0.1, 0.3});
  EXPECT_EQ(rule.kept().size(), 2u);
  EXPECT_NEAR(rule.kept()[0].x, first.x, 1e-12);
  EXPECT_EQ(rule.kept()[1].skew, 0.3);
  try {
    rule.drop(5);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "capture rule: no kept view 5 to drop (2 kept)");
  }
}

TEST_F(CaptureRuleTest, BadInputIsAnError) {
  const Frame f = scene.frame({});
  rule.feed(1.0, f.grey, f.detection);
  EXPECT_THROW(rule.feed(0.5, f.grey, f.detection), Error);  // time went backwards
  cv::Mat small(100, 100, CV_8U, cv::Scalar(0));
  EXPECT_THROW(rule.feed(2.0, small, f.detection), Error);
  BoardDetection odd = f.detection;
  odd.object_points.pop_back();
  EXPECT_THROW(rule.feed(2.0, f.grey, odd), Error);
  CaptureRuleOptions bad;
  bad.still_px = -1;
  try {
    CaptureRule r(scene.pattern, scene.image, bad);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "capture rule: still_px must be > 0, got -1");
  }
  EXPECT_THROW(CaptureRule({1, 6}, scene.image), Error);
}

TEST(BoardBlurEstimate, RecoversKnownGaussianSigmas) {
  Scene scene;
  const Frame sharp = scene.frame({});
  const BlurEstimate s = estimate_board_blur(sharp.grey, sharp.detection.image_points, scene.pattern);
  EXPECT_LT(s.sigma_px, 0.8);  // the pixels' own blur
  EXPECT_NEAR(s.contrast, 170, 5);
  for (const double sigma : {1.0, 2.0, 3.0}) {
    for (const Pose& base : {Pose{}, Pose{-5, 3, 25, 60, 30}}) {
      Pose p = base;
      p.blur_sigma_px = sigma;
      const Frame f = scene.frame(p);
      const BlurEstimate e = estimate_board_blur(f.grey, f.detection.image_points, scene.pattern);
      // Seen: within 15 % at 1 px (the pixels' own blur adds in quadrature), 5 % from 2 px.
      EXPECT_NEAR(e.sigma_px, sigma, (sigma < 2 ? 0.3 : 0.1) * sigma) << "sigma " << sigma << ", tilt " << p.tilt_deg;
      EXPECT_GT(e.ridge_pixels, 100);
    }
  }
  cv::Mat colour(480, 640, CV_8UC3);
  EXPECT_THROW(estimate_board_blur(colour, sharp.detection.image_points, scene.pattern), Error);
}

TEST(BoardTiltEstimate, ExactForAnAffineView) {
  // image = s R(phi) diag(1, cos theta) R(psi) board + t: tilt theta whatever phi, psi, s and t.
  std::vector<cv::Point3f> board;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 9; ++i) board.emplace_back(5.f * i, 5.f * j, 0.f);
  }
  const auto rot = [](double a) { return cv::Matx22d(std::cos(a), -std::sin(a), std::sin(a), std::cos(a)); };
  for (const double theta_deg : {0.0, 10.0, 35.0, 60.0}) {
    const cv::Matx22d A = 6.5 * rot(0.7) * cv::Matx22d(1, 0, 0, std::cos(theta_deg * kDeg)) * rot(-1.2);
    std::vector<cv::Point2f> uv;
    for (const cv::Point3f& b : board) {
      const cv::Vec2d u = A * cv::Vec2d(b.x, b.y) + cv::Vec2d(300, 200);
      uv.emplace_back(static_cast<float>(u[0]), static_cast<float>(u[1]));
    }
    EXPECT_NEAR(estimate_board_tilt_rad(uv, board) / kDeg, theta_deg, 0.05) << theta_deg;
  }
}

TEST(BoardTiltEstimate, CloseForAPinholeFarAway) {
  Scene far;  // microscope-like: a 40 x 25 mm board 20 m away at f = 120000 px
  far.z_mm = 20000;
  far.K = cv::Matx33d(120000, 0, 319.5, 0, 120000, 239.5, 0, 0, 1);
  Scene near;  // the capture tests' camera, 500 mm away
  for (const double tilt : {10.0, 30.0, 50.0}) {
    const Pose p{1, -2, tilt, 75, 20};
    const Frame f = far.frame(p);
    EXPECT_NEAR(estimate_board_tilt_rad(f.detection.image_points, f.detection.object_points) / kDeg, tilt, 0.1);
    const Frame g = near.frame(p);
    EXPECT_NEAR(estimate_board_tilt_rad(g.detection.image_points, g.detection.object_points) / kDeg, tilt, 1.0);
  }
  std::vector<cv::Point3f> line{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  std::vector<cv::Point2f> uv{{0, 0}, {1, 0}, {2, 0}};
  EXPECT_THROW(estimate_board_tilt_rad(uv, line), Error);
  std::vector<cv::Point3f> off{{0, 0, 0}, {1, 0, 0}, {0, 1, 3}};
  EXPECT_THROW(estimate_board_tilt_rad(uv, off), Error);
}

}  // namespace
}  // namespace loupe::calib
