// The registration servo (paper 002, eqs 16-19) on synthetic point and line features: it
// converges, reports e_av, covariance and per-feature residuals, registers jointly over two
// cameras, follows a moving object over frames, and flags a lost registration with its reason.
#include "tracking/registration_servo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/error.h"
#include "core/pose.h"
#include "core/virtual_camera.h"
#include "tracking/line_modality.h"

namespace loupe::tracking {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// CCD-3 of the paper-002 scene, without distortion: 45 deg down, about 60 mm from the hole.
Camera ccd3() {
  Camera c;
  c.name = "CCD-3";
  c.width = 2448;
  c.height = 2050;
  PinholeIntrinsics k;
  k.fx = 15000;
  k.fy = 15010;
  k.cx = 1231.7;
  k.cy = 1018.2;
  c.intrinsics = k;
  Eigen::Matrix4d m;
  m << 1, 0, 0, -0.4518385, 0, -0.707106781, -0.707106781, -14.86011205, 0, 0.707106781, -0.707106781,
      74.795034185, 0, 0, 0, 1;
  c.cam_from_world.matrix() = m;
  return c;
}

// Points of the rod's end face and the block's corners (model frame, mm; assets/models/README.md).
std::vector<Eigen::Vector3d> rod_points() {
  return {{0, 0, 0}, {-1, 0, 0}, {1, 0, 0}, {0, 0, 1}, {0, 0, -1}, {-3, 1, -1}, {3, 1, -1}, {-3, 1, -4}, {3, 1, -4},
          {0.7071, 0, 0.7071}};
}

Eigen::Isometry3d nominal_rod() { return Eigen::Isometry3d(Eigen::Translation3d(0, -20, 0.04419)); }

std::vector<Eigen::Vector2d> project(const Camera& c, const Eigen::Isometry3d& pose,
                                     const std::vector<Eigen::Vector3d>& pts) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : pts) out.push_back(c.project(pose * p));
  return out;
}

Eigen::Isometry3d perturbed(const Eigen::Isometry3d& pose, const Eigen::Vector3d& dt_mm, const Eigen::Vector3d& dr_rad) {
  Vector6d t;
  t << dt_mm, dr_rad;
  return apply_twist(pose, t, pose.translation());
}

TEST(RegistrationServo, ConvergesOnSyntheticPointFeatures) {
  const Camera cam = ccd3();
  const Eigen::Isometry3d truth = perturbed(nominal_rod(), {0.03, -0.02, 0.015}, {0.2 * kDeg, -0.3 * kDeg, 0.1 * kDeg});
  PointModality points(cam, rod_points(), project(cam, truth, rod_points()));
  RegistrationOptions o;
  o.e_av_bound_px = 1e-4;
  const RegistrationResult r = register_pose({&points}, nominal_rod(), o);
  EXPECT_TRUE(r.converged) << r.stop_reason << " " << r.lost_reason;
  EXPECT_FALSE(r.lost);
  EXPECT_LT(r.e_av_px, 1e-4);
  EXPECT_LT((r.world_from_model.translation() - truth.translation()).norm(), 1e-6);
  EXPECT_LT(Eigen::AngleAxisd(r.world_from_model.linear() * truth.linear().transpose()).angle(), 1e-7);
  EXPECT_EQ(r.rank, 6);
  EXPECT_EQ(r.feature_count, 10);
  EXPECT_EQ(r.residuals.size(), 10u);
  // Gauss-Newton with lambda = 1: a handful of steps, e_av falling at every one.
  EXPECT_LE(r.iterations, 6);
  for (std::size_t i = 1; i < r.e_av_history.size(); ++i) EXPECT_LT(r.e_av_history[i], r.e_av_history[i - 1]);
  EXPECT_GT(r.e_av_history.front(), 5.0);
}

TEST(RegistrationServo, PapersCaseMovesTheRodAlongZOnly) {
  // Eq (15)'s case: the rod translates along Z_w only; two feature points (the paper's two
  // horizontal points of the circular edge); V = -pinv(L) e with lambda = 1 (eq 18).
  const Camera cam = ccd3();
  const std::vector<Eigen::Vector3d> pts{{-1, 0, 0}, {1, 0, 0}};
  const Eigen::Isometry3d truth = perturbed(nominal_rod(), {0, 0, 0.05}, {0, 0, 0});
  PointModality points(cam, pts, project(cam, truth, pts));
  RegistrationOptions o;
  o.dof = {false, false, true, false, false, false};
  o.e_av_bound_px = 1e-3;
  o.min_features = 2;
  const RegistrationResult r = register_pose({&points}, nominal_rod(), o);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.rank, 1);
  EXPECT_NEAR(r.world_from_model.translation().z(), truth.translation().z(), 1e-7);
  EXPECT_NEAR(r.world_from_model.translation().x(), 0.0, 1e-12);  // untouched DOFs stay
  EXPECT_NEAR(r.world_from_model.translation().y(), -20.0, 1e-12);
  EXPECT_EQ(r.covariance(0, 0), 0.0);
}

TEST(RegistrationServo, GainBelowOneConvergesGeometrically) {
  const Camera cam = ccd3();
  const Eigen::Isometry3d truth = perturbed(nominal_rod(), {0.01, 0.0, 0.0}, {0, 0, 0});
  PointModality points(cam, rod_points(), project(cam, truth, rod_points()));
  RegistrationOptions o;
  o.gain = 0.5;
  o.e_av_bound_px = 1e-3;
  o.max_iterations = 60;
  const RegistrationResult r = register_pose({&points}, nominal_rod(), o);
  EXPECT_TRUE(r.converged);
  ASSERT_GE(r.e_av_history.size(), 3u);
  EXPECT_NEAR(r.e_av_history[2] / r.e_av_history[1], 0.5, 0.02);  // e(k+1) = (1 - lambda) e(k)
}

TEST(RegistrationServo, CovarianceReflectsTheNoise) {
  const Camera cam = ccd3();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<Eigen::Vector2d> obs = project(cam, nominal_rod(), rod_points());
  for (auto& p : obs) p += Eigen::Vector2d(noise(rng), noise(rng));
  PointModality points(cam, rod_points(), obs);
  RegistrationOptions o;
  o.loss = RobustLoss::kNone;
  const RegistrationResult r = register_pose({&points}, nominal_rod(), o);
  ASSERT_TRUE(r.converged) << r.stop_reason;
  // A 0.5 px error at 4 um/px is ~2 um laterally: the covariance's x variance is of that order.
  EXPECT_GT(std::sqrt(r.covariance(0, 0)), 0.2e-3);
  EXPECT_LT(std::sqrt(r.covariance(0, 0)), 10e-3);
  EXPECT_GT(r.e_av_px, 0.1);
  EXPECT_LT(r.e_av_px, 1.0);
  EXPECT_TRUE(r.covariance.isApprox(r.covariance.transpose()));
}

TEST(RegistrationServo, RobustWeightsRejectAnOutlier) {
  const Camera cam = ccd3();
  const Eigen::Isometry3d truth = perturbed(nominal_rod(), {0.02, 0.0, 0.01}, {0, 0.1 * kDeg, 0});
  std::vector<Eigen::Vector2d> obs = project(cam, truth, rod_points());
  obs[3] += Eigen::Vector2d(40, -25);
  PointModality points(cam, rod_points(), obs);
  RegistrationOptions o;
  o.e_av_bound_px = 1e-4;
  const RegistrationResult r = register_pose({&points}, nominal_rod(), o);
  EXPECT_FALSE(r.lost);
  EXPECT_LT((r.world_from_model.translation() - truth.translation()).norm(), 1e-4);
  EXPECT_EQ(r.residuals[3].weight, 0.0);
  EXPECT_GT(r.residuals[3].residual_px, 40.0);
  EXPECT_EQ(r.inlier_count, 9);
}

TEST(RegistrationServo, JointRegistrationOverTwoCamerasObservesWhatOneCannot) {
  // Two points in one camera leave 2 of 6 DOFs unseen; a second camera at 90 deg fixes them.
  const Camera a = ccd3();
  Camera b = ccd3();
  b.name = "side";
  // Place b so that it looks at the rod: from -X towards +X, 45 deg down.
  {
    Eigen::Matrix3d r;
    r.col(2) = Eigen::Vector3d(0.7071068, 0, -0.7071068);  // z: view direction
    r.col(0) = Eigen::Vector3d(0, -1, 0);
    r.col(1) = r.col(2).cross(r.col(0));
    const Eigen::Vector3d centre = Eigen::Vector3d(0, -20, 0) - 60 * r.col(2);
    Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
    world_from_cam.linear() = r;
    world_from_cam.translation() = centre;
    b.cam_from_world = world_from_cam.inverse();
  }
  const std::vector<Eigen::Vector3d> pa{{-1, 0, 0}, {1, 0, 0}, {0, 0, 1}}, pb{{0, 0, 1}, {0, 5, 1}, {0, 0, -1}};
  const Eigen::Isometry3d truth = perturbed(nominal_rod(), {0.02, -0.03, 0.01}, {0.1 * kDeg, 0.2 * kDeg, -0.15 * kDeg});
  PointModality ma(a, pa, project(a, truth, pa), "CCD-3 points");
  PointModality mb(b, pb, project(b, truth, pb), "side points");
  RegistrationOptions o;
  o.min_features = 3;
  o.e_av_bound_px = 1e-5;
  const RegistrationResult joint = register_pose({&ma, &mb}, nominal_rod(), o);
  EXPECT_TRUE(joint.converged) << joint.stop_reason;
  EXPECT_EQ(joint.rank, 6);
  EXPECT_LT((joint.world_from_model.translation() - truth.translation()).norm(), 1e-6);
  EXPECT_EQ(joint.feature_count, 6);
  EXPECT_EQ(joint.residuals[3].modality, "side points");
  const std::vector<Eigen::Vector3d> two{{-1, 0, 0}, {1, 0, 0}};
  PointModality only(a, two, project(a, truth, two));
  o.min_features = 2;
  const RegistrationResult single = register_pose({&only}, nominal_rod(), o);
  EXPECT_EQ(single.rank, 4);
}

TEST(RegistrationServo, LineFeaturesRegisterTheBlock) {
  const Camera cam = ccd3();
  // The block's visible box edges (model frame), observed as image lines at the true pose.
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> edges{
      {{-3, 1, -1}, {3, 1, -1}}, {{-3, 1, -4}, {3, 1, -4}}, {{-3, 1, -1}, {-3, 1, -4}},
      {{3, 1, -1}, {3, 1, -4}},  {{-3, 1, -1}, {-3, 9, -1}}, {{3, 1, -1}, {3, 9, -1}}};
  const Eigen::Isometry3d truth = perturbed(nominal_rod(), {-0.02, 0.03, 0.01}, {0.1 * kDeg, 0, 0.2 * kDeg});
  std::vector<LinePairing> pairs;
  for (const auto& [a, b] : edges)
    pairs.push_back({a, b, Line2d::through_points(cam.project(truth * a), cam.project(truth * b)), 1.0});
  LineModality lines(cam, pairs);
  RegistrationOptions o;
  o.e_av_bound_px = 1e-5;
  const RegistrationResult r = register_pose({&lines}, nominal_rod(), o);
  EXPECT_TRUE(r.converged) << r.stop_reason;
  EXPECT_LT((r.world_from_model.translation() - truth.translation()).norm(), 1e-6);
  EXPECT_EQ(r.feature_count, 30);  // 5 points on each of 6 lines
}

TEST(RegistrationServo, TrackerFollowsAMovingRodOverFrames) {
  const Camera cam = ccd3();
  PointModality points(cam, rod_points(), project(cam, nominal_rod(), rod_points()));
  RegistrationTracker tracker(nominal_rod());
  Eigen::Isometry3d truth = nominal_rod();
  for (int frame = 0; frame < 10; ++frame) {
    truth = perturbed(truth, {0.0, 0.0, 0.010}, {0, 0, 0.05 * kDeg});  // the stage lifts 10 um a frame
    points.set_observed(project(cam, truth, rod_points()));
    const RegistrationResult& r = tracker.track({&points});
    ASSERT_FALSE(r.lost) << r.lost_reason;
    // Each frame stops at the default e_av bound (0.05 px, 0.2 um at 4 um/px).
    EXPECT_LT((tracker.world_from_model().translation() - truth.translation()).norm(), 1e-4);
  }
  EXPECT_EQ(tracker.frames(), 10);
  EXPECT_EQ(tracker.lost_frames(), 0);
}

// Points whose observations move by up to `jitter_px` from one iteration to the next, as the
// edges a contour search finds do when the pose moves by a fraction of a pixel.
class JitteringPoints : public RegistrationModality {
 public:
  JitteringPoints(const Camera& cam, std::vector<Eigen::Vector3d> pts, const Eigen::Isometry3d& truth, double jitter_px)
      : truth_(project(cam, truth, pts)), points_(cam, std::move(pts), truth_), jitter_px_(jitter_px) {}
  std::string name() const override { return "jittering points"; }
  void linearize(const LinearizationPoint& at, std::vector<FeatureRow>& rows) override {
    std::mt19937 rng(static_cast<unsigned>(at.iteration) + 1);
    std::uniform_real_distribution<double> u(-jitter_px_, jitter_px_);
    std::vector<Eigen::Vector2d> observed = truth_;
    for (auto& p : observed) p += Eigen::Vector2d(u(rng), u(rng));
    points_.set_observed(observed);
    points_.linearize(at, rows);
  }

 private:
  std::vector<Eigen::Vector2d> truth_;
  PointModality points_;
  double jitter_px_;
};

TEST(RegistrationServo, StopsWhenItsStepsNoLongerMoveTheImage) {
  // A rod seen along its length with two points 0.2 mm off its axis: its roll is seen, barely, so
  // 0.02 px of jitter turns it by tenths of a milliradian per step, far above min_step_rad, while
  // the image moves by hundredths of a pixel. The servo stops on the image step instead of
  // running to the iteration limit, as good as after it.
  const Camera cam = ccd3();
  const std::vector<Eigen::Vector3d> pts{{-3, 0, 0}, {-1.5, 0, 0}, {0, 0, 0}, {1.5, 0, 0}, {3, 0, 0},
                                         {-3, 0, 0.2}, {3, 0.2, 0}};
  const Eigen::Isometry3d truth = perturbed(nominal_rod(), {0.02, -0.01, 0.015}, {0.1 * kDeg, -0.2 * kDeg, 0.1 * kDeg});
  JitteringPoints points(cam, pts, truth, 0.02);
  RegistrationOptions o;
  o.e_av_bound_px = 1e-3;  // below the jitter, as image noise is below real features' e_av
  RegistrationOptions to_the_limit = o;
  to_the_limit.min_image_step_px = 0.0;
  const RegistrationResult limit = register_pose({&points}, nominal_rod(), to_the_limit);
  ASSERT_EQ(limit.rank, 6);
  EXPECT_EQ(limit.stop_reason, "iteration limit");
  const RegistrationResult r = register_pose({&points}, nominal_rod(), o);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.stop_reason, "step below tolerance");
  EXPECT_LE(r.iterations, 8);
  const auto image_error = [&](const RegistrationResult& x) {
    double worst = 0.0;
    for (const Eigen::Vector3d& p : pts)
      worst = std::max(worst, (cam.project(x.world_from_model * p) - cam.project(truth * p)).norm());
    return worst;
  };
  EXPECT_LE(image_error(r), 0.05);
  EXPECT_LE(image_error(r), image_error(limit) + 0.02);
  // A negative bound is refused, naming it.
  RegistrationOptions bad;
  bad.min_image_step_px = -1;
  try {
    register_pose({&points}, nominal_rod(), bad);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("min_image_step_px"), std::string::npos) << e.what();
  }
}

// Records the iteration each linearisation is told, around real point features.
class IterationRecorder : public RegistrationModality {
 public:
  explicit IterationRecorder(PointModality& points) : points_(points) {}
  std::string name() const override { return "recorder"; }
  void linearize(const LinearizationPoint& at, std::vector<FeatureRow>& rows) override {
    told.push_back(at.iteration);
    points_.linearize(at, rows);
  }
  std::vector<int> told;

 private:
  PointModality& points_;
};

TEST(RegistrationServo, ARunThatContinuesAnotherTellsTheModalitiesWhereItGoesOn) {
  // A second round (after the occluders moved) goes on from the first's iteration count, so a
  // contour search that narrows with the iteration stays narrow; max_iterations counts its own.
  const Camera cam = ccd3();
  const Eigen::Isometry3d truth = perturbed(nominal_rod(), {0.01, 0.0, 0.005}, {0, 0.05 * kDeg, 0});
  PointModality points(cam, rod_points(), project(cam, truth, rod_points()));
  IterationRecorder recorder(points);
  RegistrationOptions o;
  o.max_iterations = 3;
  o.e_av_bound_px = 0.0;
  o.min_step_mm = o.min_step_rad = o.min_image_step_px = 0.0;
  const RegistrationResult r = register_pose({&recorder}, nominal_rod(), o, 7);
  EXPECT_EQ(r.stop_reason, "iteration limit");
  EXPECT_EQ(r.iterations, 3);
  EXPECT_EQ(recorder.told, (std::vector<int>{7, 8, 9, 10}));
  EXPECT_THROW(register_pose({&recorder}, nominal_rod(), o, -1), Error);
}

TEST(RegistrationServo, LostRegistrationIsFlaggedWithItsReason) {
  const Camera cam = ccd3();
  // Too few features.
  {
    const std::vector<Eigen::Vector3d> two{{-1, 0, 0}, {1, 0, 0}};
    PointModality points(cam, two, project(cam, nominal_rod(), two));
    const RegistrationResult r = register_pose({&points}, nominal_rod());
    EXPECT_TRUE(r.lost);
    EXPECT_FALSE(r.converged);
    EXPECT_NE(r.lost_reason.find("too few features"), std::string::npos) << r.lost_reason;
  }
  // Observations that no pose explains: e_av stays far above the lost bound.
  {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 2000);
    std::vector<Eigen::Vector2d> junk;
    for (int i = 0; i < 10; ++i) junk.emplace_back(u(rng), u(rng));
    PointModality points(cam, rod_points(), junk);
    RegistrationOptions o;
    o.loss = RobustLoss::kNone;
    const RegistrationResult r = register_pose({&points}, nominal_rod(), o);
    EXPECT_TRUE(r.lost);
    EXPECT_FALSE(r.lost_reason.empty());
  }
  // A tracker keeps its last good pose through a lost frame.
  {
    PointModality points(cam, rod_points(), project(cam, nominal_rod(), rod_points()));
    RegistrationTracker tracker(nominal_rod());
    ASSERT_FALSE(tracker.track({&points}).lost);
    std::vector<Eigen::Vector2d> far = project(cam, nominal_rod(), rod_points());
    for (auto& p : far) p += Eigen::Vector2d(3000, 0);  // the rod "jumped" 12 mm: out of reach
    points.set_observed(far);
    const RegistrationResult& r = tracker.track({&points});
    EXPECT_TRUE(r.lost);
    EXPECT_LT((tracker.world_from_model().translation() - nominal_rod().translation()).norm(), 1e-9);
    EXPECT_EQ(tracker.lost_frames(), 1);
  }
}

TEST(RegistrationServo, BadInputIsAnError) {
  const Camera cam = ccd3();
  EXPECT_THROW(PointModality(cam, rod_points(), {}), Error);
  EXPECT_THROW(register_pose({}, nominal_rod()), Error);
  PointModality points(cam, rod_points(), project(cam, nominal_rod(), rod_points()));
  RegistrationOptions o;
  o.gain = 0;
  EXPECT_THROW(register_pose({&points}, nominal_rod(), o), Error);
  o = {};
  o.dof = {false, false, false, false, false, false};
  EXPECT_THROW(register_pose({&points}, nominal_rod(), o), Error);
  EXPECT_THROW(LineModality(cam, {{{0, 0, 0}, {0, 0, 0}, Line2d{}, 1.0}}), Error);
  EXPECT_THROW(LineModality(cam, {{{0, 0, 0}, {1, 0, 0}, Line2d{3, 4, 0}, 1.0}}), Error);
}

}  // namespace
}  // namespace loupe::tracking
