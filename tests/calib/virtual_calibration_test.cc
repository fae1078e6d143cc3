// Paper 002's step-wise virtual calibration (§III.B) on synthetic data: eq (9) against a direct
// computation, the projection against core's virtual camera, the exact Jacobian, the linear
// initialisation (exact on noise-free data with beta = gamma = 0), the three stages recovering a
// known psi, the covariance, the one-shot baseline and the full refinement.
#include "calib/virtual_calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "calib/virtual_linear_init.h"
#include "calib/virtual_one_shot_calibration.h"
#include "core/error.h"
#include "core/line2d.h"
#include "core/units.h"

namespace loupe::calib {
namespace {

// A CCD-3-like camera of paper 002: 45 deg down, 60 mm away, 4 um/px.
VirtualPsi true_psi(double beta = 0.0, double gamma = 0.0) {
  VirtualPsi p;
  p.eye = {0.4518, -63.395, 42.381};
  p.alpha = deg_to_rad(45.0);
  p.beta = beta;
  p.gamma = gamma;
  p.alpha_x = 15000.0;
  p.alpha_y = 15010.0;
  p.s = 0.0;
  return p;
}
constexpr double kU0 = 1231.7, kV0 = 1018.2;

PinholeIntrinsics step1_intrinsics() {
  PinholeIntrinsics k;
  k.fx = 15000.0;
  k.fy = 15010.0;
  k.cx = kU0;
  k.cy = kV0;
  return k;
}

// Edges of a 6 x 8 x 3 block under a rod (the top face's front and back edges split where the rod
// hides them) and the rod's two side lines (the paper-002 assembly frame, shifted to y = -20).
std::vector<std::array<Eigen::Vector3d, 2>> model_segments() {
  const Eigen::Vector3d o(0.0, -20.0, 0.04419);
  auto p = [&o](double x, double y, double z) -> Eigen::Vector3d { return o + Eigen::Vector3d(x, y, z); };
  return {{p(-3, 1, -1), p(-1.2, 1, -1)}, {p(1.2, 1, -1), p(3, 1, -1)}, {p(-3, 1, -4), p(3, 1, -4)},
          {p(-3, 1, -4), p(-3, 1, -1)},   {p(3, 1, -4), p(3, 1, -1)},   {p(-3, 1, -1), p(-3, 9, -1)},
          {p(3, 1, -1), p(3, 9, -1)},     {p(-1, 0, 0), p(-1, 9, 0)},   {p(1, 0, 0), p(1, 9, 0)},
          {p(-3, 9, -1), p(-1.2, 9, -1)}, {p(1.2, 9, -1), p(3, 9, -1)}};
}

std::vector<Eigen::Vector3d> check_model_points() {
  const Eigen::Vector3d o(0.0, -20.0, 0.04419);
  return {o + Eigen::Vector3d(-3, 1, -1), o + Eigen::Vector3d(3, 1, -1), o + Eigen::Vector3d(3, 9, -1),
          o + Eigen::Vector3d(-3, 9, -1), o + Eigen::Vector3d(-3, 1, -4), o + Eigen::Vector3d(3, 1, -4),
          o + Eigen::Vector3d(-1, 0, 0),  o + Eigen::Vector3d(1, 0, 0)};
}

// Image endpoints: the projections of points 15 % and 85 % along each model segment (they need
// not be the model endpoints), plus isotropic Gaussian noise; check points noise-free.
LinePairSet synthetic_pairs(const VirtualPsi& psi, double u0, double v0, double noise_px, unsigned seed,
                            const PinholeIntrinsics* distortion = nullptr) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise_px);
  auto pixel = [&](const Eigen::Vector3d& x) -> Eigen::Vector2d {
    if (distortion == nullptr) return project_psi(psi, u0, v0, x);
    const PinholeView v = pinhole_from_psi(psi, u0, v0);
    PinholeIntrinsics k = v.intrinsics;
    k.distortion = distortion->distortion;
    return k.project(v.cam_from_world * x);
  };
  LinePairSet set;
  for (const auto& seg : model_segments()) {
    LinePair p;
    p.model = seg;
    for (int e = 0; e < 2; ++e) {
      const double t = e == 0 ? 0.15 : 0.85;
      p.image[e] = pixel(seg[0] + t * (seg[1] - seg[0]));
      if (noise_px > 0) p.image[e] += Eigen::Vector2d(n(rng), n(rng));
    }
    set.pairs.push_back(p);
  }
  for (const auto& x : check_model_points()) set.check_points.push_back({pixel(x), x});
  return set;
}

TEST(VirtualLineModel, Eq9IsTheSignedNormalDistanceFromTheProjectedLine) {
  const Eigen::Vector2d s1(100.0, 200.0), s2(400.0, 260.0);
  for (const Eigen::Vector2d& uv : {Eigen::Vector2d(150, 300), Eigen::Vector2d(-20, 10), Eigen::Vector2d(250, 230)}) {
    // Direct: the component of (uv - s1) across the segment direction.
    const Eigen::Vector2d d = (s2 - s1).normalized();
    const double cross = d.x() * (uv.y() - s1.y()) - d.y() * (uv.x() - s1.x());
    const double h = normal_distance_eq9(s1, s2, uv);
    EXPECT_NEAR(std::abs(h), std::abs(cross), 1e-9);
    // Eq (9)'s normal (A, B) = (y2 - y1, x1 - x2) is the opposite of Line2d's for p1 -> p2.
    EXPECT_NEAR(h, -Line2d::through_points(s1, s2).signed_distance(uv), 1e-9);
  }
  EXPECT_NEAR(normal_distance_eq9(s1, s2, 0.3 * s1 + 0.7 * s2), 0.0, 1e-9);
}

TEST(VirtualLineModel, NormalDistancesUseTheProjectedModelEndpoints) {
  const VirtualPsi psi = true_psi(0.002, -0.003);
  LinePair p;
  p.model = {Eigen::Vector3d(-3, -19, -0.96), Eigen::Vector3d(3, -19, -0.96)};
  p.image = {Eigen::Vector2d(500, 900), Eigen::Vector2d(1800, 960)};
  const auto h = normal_distances(psi, kU0, kV0, {p});
  const Line2d virtual_line = Line2d::through_points(project_psi(psi, kU0, kV0, p.model[0]),
                                                     project_psi(psi, kU0, kV0, p.model[1]));
  EXPECT_NEAR(h[0][0], -virtual_line.signed_distance(p.image[0]), 1e-9);
  EXPECT_NEAR(h[0][1], -virtual_line.signed_distance(p.image[1]), 1e-9);
}

TEST(VirtualLineModel, ProjectionIsThePapersVirtualCameraAndThePinhole) {
  const VirtualPsi psi = true_psi(deg_to_rad(0.4), deg_to_rad(-0.7));
  const VirtualCamera vc = virtual_camera_from_psi(psi, kU0, kV0, 2448, 2050, 20.0, 200.0);
  const PinholeView pv = pinhole_from_psi(psi, kU0, kV0);
  for (const auto& x : check_model_points()) {
    const Eigen::Vector2d p = project_psi(psi, kU0, kV0, x);
    EXPECT_LT((p - vc.pixel_from_world(x)).norm(), 1e-7);
    EXPECT_LT((p - pv.intrinsics.project(pv.cam_from_world * x)).norm(), 1e-9);
  }
  const VirtualPsi back = psi_from_pinhole(pv.intrinsics, pv.cam_from_world);
  EXPECT_LT((back.vector() - psi.vector()).norm(), 1e-9);
  VirtualPsi skewed = psi;
  skewed.s = 2.0;
  EXPECT_THROW(virtual_camera_from_psi(skewed, kU0, kV0, 2448, 2050, 20, 200), Error);
}

TEST(VirtualLineModel, JacobianMatchesCentralDifferences) {
  const VirtualPsi psi = true_psi(0.003, -0.002);
  LinePairSet set = synthetic_pairs(psi, kU0, kV0, 0.5, 3);
  const std::vector<int> all = {kEx, kEy, kEz, kAlpha, kBeta, kGamma, kAlphaX, kAlphaY, kSkew};
  Eigen::VectorXd r;
  Eigen::MatrixXd j;
  weighted_residuals(psi, kU0, kV0, set.pairs, 0.2, all, &r, &j);
  ASSERT_EQ(j.rows(), 22);
  ASSERT_EQ(j.cols(), 9);
  for (int c = 0; c < 9; ++c) {
    const double step = c < 3 ? 1e-5 : (c < 6 ? 1e-7 : 1e-3);
    Eigen::Matrix<double, 9, 1> v = psi.vector();
    v[c] += step;
    Eigen::VectorXd rp, rm;
    weighted_residuals(VirtualPsi::from_vector(v), kU0, kV0, set.pairs, 0.2, all, &rp, nullptr);
    v[c] -= 2 * step;
    weighted_residuals(VirtualPsi::from_vector(v), kU0, kV0, set.pairs, 0.2, all, &rm, nullptr);
    const Eigen::VectorXd fd = (rp - rm) / (2 * step);
    EXPECT_LT((fd - j.col(c)).norm(), 1e-5 * (1.0 + j.col(c).norm())) << psi_name(c);
  }
}

TEST(VirtualLinearInit, ExactOnNoiseFreeDataWithBetaGammaZero) {
  const VirtualPsi truth = true_psi();
  const LinePairSet set = synthetic_pairs(truth, kU0, kV0, 0.0, 1);
  const VirtualPsi psi = linear_initialisation(set.pairs, step1_intrinsics());
  EXPECT_LT((psi.eye - truth.eye).norm(), 1e-6);
  EXPECT_NEAR(psi.alpha, truth.alpha, 1e-10);
  EXPECT_EQ(psi.beta, 0.0);
  EXPECT_EQ(psi.gamma, 0.0);
  for (const auto& h : normal_distances(psi, kU0, kV0, set.pairs)) {
    EXPECT_LT(std::abs(h[0]), 1e-6);
    EXPECT_LT(std::abs(h[1]), 1e-6);
  }
}

TEST(VirtualLinearInit, RefusesParallelLines) {
  const VirtualPsi truth = true_psi();
  LinePairSet set;
  for (int i = 0; i < 5; ++i) {
    LinePair p;
    p.model = {Eigen::Vector3d(-3 + i, -19, -1), Eigen::Vector3d(-3 + i, -11, -1)};
    p.image = {project_psi(truth, kU0, kV0, p.model[0]), project_psi(truth, kU0, kV0, p.model[1])};
    set.pairs.push_back(p);
  }
  EXPECT_THROW(linear_initialisation(set.pairs, step1_intrinsics()), Error);
}

TEST(VirtualCalibration, StagesRecoverAKnownPsi) {
  VirtualPsi truth = true_psi(deg_to_rad(0.3), deg_to_rad(-0.5));
  truth.alpha_x = 15060.0;  // the step-1 focal lengths are 0.4 % off
  truth.alpha_y = 15055.0;
  truth.s = 3.0;
  const LinePairSet set = synthetic_pairs(truth, kU0, kV0, 0.0, 1);
  const VirtualCalibrationResult r = calibrate_virtual_camera(set, step1_intrinsics(), std::nullopt);
  EXPECT_EQ(r.initialisation, "linear");
  ASSERT_EQ(r.stages.size(), 3u);
  EXPECT_EQ(r.stages[0].name, "alpha");
  EXPECT_EQ(r.stages[0].parameters.size(), 7u);
  EXPECT_EQ(r.stages[1].name, "beta");
  EXPECT_EQ(r.stages[2].name, "gamma");
  EXPECT_EQ(r.stages[2].parameters.size(), 9u);
  for (const auto& st : r.stages) EXPECT_GT(st.iterations, 0) << st.name;
  EXPECT_GT(r.stages[0].rms_before_px, 1.0);
  EXPECT_LT(r.residual_px, 1e-6);
  EXPECT_LT((r.psi.eye - truth.eye).norm(), 1e-4);
  EXPECT_NEAR(r.psi.alpha, truth.alpha, 1e-7);
  EXPECT_NEAR(r.psi.beta, truth.beta, 1e-7);
  EXPECT_NEAR(r.psi.gamma, truth.gamma, 1e-7);
  EXPECT_NEAR(r.psi.alpha_x, truth.alpha_x, 0.05);
  EXPECT_NEAR(r.psi.alpha_y, truth.alpha_y, 0.05);
  EXPECT_NEAR(r.psi.s, truth.s, 0.05);
  ASSERT_TRUE(r.check_point_error_px.has_value());
  EXPECT_LT(*r.check_point_error_px, 1e-5);
  EXPECT_EQ(r.h_px.size(), set.pairs.size());
  EXPECT_NEAR(r.intrinsics.cx, kU0, 0.0);
  EXPECT_NEAR(r.intrinsics.s, r.psi.s, 0.0);
}

TEST(VirtualCalibration, CovarianceIsSymmetricPositiveDefiniteAndConsistentWithTheNoise) {
  const VirtualPsi truth = true_psi(deg_to_rad(0.1), deg_to_rad(-0.1));
  const LinePairSet set = synthetic_pairs(truth, kU0, kV0, 0.15, 7);
  VirtualCalibrationOptions o;
  o.endpoint_sigma_px = 0.15;
  const VirtualCalibrationResult r = calibrate_virtual_camera(set, step1_intrinsics(), std::nullopt, o);
  ASSERT_EQ(r.covariance.rows(), 9);
  ASSERT_EQ(r.covariance.cols(), 9);
  ASSERT_EQ(r.covariance_parameters.size(), 9u);
  EXPECT_EQ(r.covariance_parameters[0], "Ex_mm");
  EXPECT_EQ(r.covariance_rank, 9);
  EXPECT_LT((r.covariance - r.covariance.transpose()).norm(), 1e-9 * r.covariance.norm());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(r.covariance);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // 22 residuals, 9 parameters: the a posteriori factor is chi^2(13)/13, well inside (0.1, 4).
  EXPECT_GT(r.variance_factor, 0.1);
  EXPECT_LT(r.variance_factor, 4.0);
  // The truth lies within a few standard deviations of the estimate for the angles.
  EXPECT_LT(std::abs(r.psi.alpha - truth.alpha), 5 * std::sqrt(r.covariance(kAlpha, kAlpha)));
  EXPECT_LT(r.residual_px, 0.3);
}

TEST(VirtualCalibration, DistortedImagePointsAreUndistortedFirst) {
  const VirtualPsi truth = true_psi(deg_to_rad(0.2), deg_to_rad(0.1));
  PinholeIntrinsics k = step1_intrinsics();
  k.distortion = {-0.08, 0.6, 0.0002, -0.0001, 0.0};
  const LinePairSet set = synthetic_pairs(truth, kU0, kV0, 0.0, 1, &k);
  const VirtualCalibrationResult r = calibrate_virtual_camera(set, k, std::nullopt);
  EXPECT_LT(r.residual_px, 1e-6);
  EXPECT_LT(*r.check_point_error_px, 1e-4);
  EXPECT_EQ(r.intrinsics.distortion, k.distortion);
}

TEST(VirtualCalibration, GivenStartAndOneShotBaselineAgreeNearTheSolution) {
  const VirtualPsi truth = true_psi(deg_to_rad(0.2), deg_to_rad(-0.2));
  const LinePairSet set = synthetic_pairs(truth, kU0, kV0, 0.1, 11);
  VirtualPsi start = truth;
  start.eye += Eigen::Vector3d(0.05, -0.05, 0.05);
  start.alpha += deg_to_rad(0.2);
  start.alpha_x *= 1.002;
  const VirtualCalibrationResult a = calibrate_virtual_camera(set, step1_intrinsics(), start);
  const VirtualCalibrationResult b = calibrate_virtual_camera_one_shot(set, step1_intrinsics(), start);
  EXPECT_EQ(a.initialisation, "given");
  ASSERT_EQ(b.stages.size(), 1u);
  EXPECT_EQ(b.stages[0].name, "one-shot");
  EXPECT_TRUE(b.stages[0].converged) << b.stages[0].stop_reason;
  EXPECT_NEAR(a.residual_px, b.residual_px, 1e-6);
  EXPECT_LT(*a.check_point_error_px, 0.2);
  EXPECT_LT(*b.check_point_error_px, 0.2);
}

TEST(VirtualCalibration, FullRefinementFreesThePrincipalPoint) {
  const VirtualPsi truth = true_psi(deg_to_rad(0.2), deg_to_rad(-0.1));
  const LinePairSet set = synthetic_pairs(truth, kU0 + 4.0, kV0 - 3.0, 0.0, 1);
  VirtualCalibrationOptions o;
  o.refine_full = true;
  o.solver.max_iterations = 200;
  const VirtualCalibrationResult r = calibrate_virtual_camera(set, step1_intrinsics(), std::nullopt, o);
  ASSERT_EQ(r.stages.size(), 4u);
  EXPECT_EQ(r.stages[3].name, "full");
  EXPECT_LE(r.stages[3].rms_after_px, r.stages[2].rms_after_px + 1e-12);
  EXPECT_LT(*r.check_point_error_px, 1e-3);
  EXPECT_EQ(r.covariance.rows(), 11);
  EXPECT_EQ(r.covariance_parameters.size(), 11u);
  // The result stays self-consistent: the reported K and pose project the check points.
  for (std::size_t i = 0; i < set.check_points.size(); ++i) {
    const Eigen::Vector2d p = r.intrinsics.project(r.cam_from_world * set.check_points[i].model);
    EXPECT_NEAR((p - set.check_points[i].image).norm(), r.check_point_errors_px[i], 1e-6);
  }
}

TEST(VirtualCalibration, RejectsBadInput) {
  LinePairSet set = synthetic_pairs(true_psi(), kU0, kV0, 0.0, 1);
  set.pairs.resize(3);
  EXPECT_THROW(calibrate_virtual_camera(set, step1_intrinsics(), std::nullopt), Error);
  VirtualCalibrationOptions o;
  o.endpoint_sigma_px = 0.0;
  EXPECT_THROW(calibrate_virtual_camera(synthetic_pairs(true_psi(), kU0, kV0, 0.0, 1), step1_intrinsics(),
                                        std::nullopt, o),
               Error);
}

}  // namespace
}  // namespace loupe::calib
