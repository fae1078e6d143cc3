#include "calib/image_jacobians.h"

#include <gtest/gtest.h>

#include <random>

#include "calib/optical_axes.h"
#include "core/error.h"
#include "core/units.h"

namespace loupe::calib {
namespace {

// Paper 000, eq (16) as printed: J1 in deg/deg, J2 and J3 in px/um.
Eigen::Matrix3d paper_j1() {
  Eigen::Matrix3d j1;
  j1 << 0.0324, -0.0041, -1.1248,  //
      1.2243, 0.0106, -0.0214,     //
      0.1436, -0.8846, 0.1359;
  return j1;
}
Eigen::Matrix<double, 2, 3> paper_j2_px_per_mm() {
  Eigen::Matrix<double, 2, 3> j2;
  j2 << -0.3285, -0.3828, -0.0862,  //
      -0.3839, 0.3389, -0.0701;
  return j2 * 1000.0;
}
Eigen::Matrix<double, 4, 3> paper_j3_px_per_mm() {
  Eigen::Matrix<double, 4, 3> j3;
  j3 << 0.1111, -0.0840, 0.0081,  //
      0.0071, -0.0003, -0.1561,   //
      -0.0952, -0.1248, 0.0018,   //
      -0.0001, 0.0069, -0.1782;
  return j3 * 1000.0;
}

// §V.B, first check (seeds/README.md): A rotated 1 deg about X_w; C1-C3 measured -0.03, 1.20,
// 0.16 deg; inv(J1) gives [0.981, -0.013, 0.055] deg (the paper rounds to 0.98, -0.02, 0.06).
TEST(ImageJacobians, PaperRotationCheckWithInverseJ1) {
  const Eigen::Vector3d measured(deg_to_rad(-0.03), deg_to_rad(1.20), deg_to_rad(0.16));
  const Eigen::VectorXd rotation = solve_increment(paper_j1(), measured, "J1");
  EXPECT_NEAR(rad_to_deg(rotation(0)), 0.981, 5e-4);
  EXPECT_NEAR(rad_to_deg(rotation(1)), -0.013, 5e-4);
  EXPECT_NEAR(rad_to_deg(rotation(2)), 0.055, 5e-4);
}

// §V.B, second check: B moved 150 um along X_M2; C2 saw (16.7, 1.1) px and C3 (-14.3, 0.1) px;
// pinv(J3) gives [150.28, -0.06, -0.46] um (paper: 150.3, -0.2, -0.5).
TEST(ImageJacobians, PaperTranslationCheckWithPseudoInverseJ3) {
  const Eigen::Vector4d measured(16.7, 1.1, -14.3, 0.1);
  const Eigen::VectorXd t_mm = solve_increment(paper_j3_px_per_mm(), measured, "J3");
  EXPECT_NEAR(mm_to_um(t_mm(0)), 150.28, 5e-3);
  EXPECT_NEAR(mm_to_um(t_mm(1)), -0.06, 5e-3);
  EXPECT_NEAR(mm_to_um(t_mm(2)), -0.46, 5e-3);
}

// A plan like the calibration run's: per axis, +s three times, -s six times, +s three times; the
// first move after each reversal loses `backlash` of its travel.
std::vector<JacobianSample> simulate_plan(const Eigen::MatrixXd& truth, double step, double backlash,
                                          double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise);
  std::vector<JacobianSample> samples;
  const int n = static_cast<int>(truth.cols());
  for (int axis = 0; axis < n; ++axis) {
    const int pattern[] = {+1, +1, +1, -1, -1, -1, -1, -1, -1, +1, +1, +1};
    int last = 0;
    for (int dir : pattern) {
      JacobianSample s;
      s.increment = Eigen::VectorXd::Zero(n);
      s.increment(axis) = dir * step;
      s.after_reversal = (last != 0 && dir != last) || last == 0;
      Eigen::VectorXd actual = s.increment;
      if (s.after_reversal) actual(axis) -= dir * backlash;
      s.feature_change = truth * actual;
      for (Eigen::Index i = 0; i < s.feature_change.size(); ++i) s.feature_change(i) += gauss(rng);
      samples.push_back(s);
      last = dir;
    }
  }
  return samples;
}

TEST(ImageJacobians, RecoversJ3FromNoisyMovesAndSeesBacklash) {
  const Eigen::MatrixXd truth = paper_j3_px_per_mm();
  // 100 um steps, 2 um backlash, 0.05 px noise.
  const auto samples = simulate_plan(truth, 0.1, 0.002, 0.05, 7);
  const JacobianEstimate est = estimate_image_jacobian(samples, {}, "J3");
  ASSERT_EQ(est.jacobian.rows(), 4);
  ASSERT_EQ(est.jacobian.cols(), 3);
  // 0.05 px over steps of 10-16 px: about 1e-3 relative.
  EXPECT_LT((est.jacobian - truth).norm() / truth.norm(), 4e-3);
  EXPECT_EQ(est.samples_fitted, 27);
  EXPECT_NEAR(est.rms_residual, 0.05, 0.02);
  EXPECT_LT(est.condition_number, 1.01);
  // The reversal samples (not fitted) show the lost 2 um: |J e_x| * 2 um ~ 0.28 px in C2.
  ASSERT_EQ(est.residuals.size(), samples.size());
  EXPECT_FALSE(est.fitted[3]);
  EXPECT_GT(est.residuals[3].norm(), 0.2);
  // Fitting them as well biases J (the lost motion is taken for a smaller gain).
  JacobianEstimateOptions all;
  all.fit_reversal_samples = true;
  const JacobianEstimate biased = estimate_image_jacobian(samples, all, "J3");
  EXPECT_GT((biased.jacobian - truth).norm(), (est.jacobian - truth).norm());
}

TEST(ImageJacobians, RecoversJ1AndThePaperOpticalAxes) {
  const Eigen::MatrixXd truth = paper_j1();
  const auto samples = simulate_plan(truth, deg_to_rad(0.5), 0.0, deg_to_rad(0.003), 3);
  const JacobianEstimate est = estimate_image_jacobian(samples, {}, "J1");
  EXPECT_LT((est.jacobian - truth).cwiseAbs().maxCoeff(), 0.01);
  // The estimate feeds eq (4): the null vector of C2's rows of an estimated J3.
  const auto j3_samples = simulate_plan(paper_j3_px_per_mm(), 0.1, 0.0, 0.005, 5);
  const Eigen::MatrixXd j3 = estimate_image_jacobian(j3_samples, {}, "J3").jacobian;
  const Eigen::Vector3d v2 = optical_axis(j3.topRows<2>());
  EXPECT_NEAR(v2.x(), 23.29, 0.5);
  EXPECT_NEAR(v2.y(), 30.90, 0.5);
}

TEST(ImageJacobians, RefusesTooFewSamples) {
  const auto samples = simulate_plan(paper_j1(), 0.01, 0.0, 0.0, 1);
  std::vector<JacobianSample> few(samples.begin(), samples.begin() + 3);
  EXPECT_THROW(estimate_image_jacobian(few, {}, "J1"), Error);
  EXPECT_THROW(estimate_image_jacobian({}, {}, "J1"), Error);
}

TEST(ImageJacobians, RefusesDegenerateSamplesNamingTheInput) {
  auto samples = simulate_plan(paper_j1(), 0.01, 0.0, 0.0, 1);
  // Drop every move of input 2.
  std::vector<JacobianSample> kept;
  for (const auto& s : samples) {
    if (s.increment(2) == 0.0) kept.push_back(s);
  }
  try {
    estimate_image_jacobian(kept, {}, "J1");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("input 2"), std::string::npos) << e.what();
  }
  // Inputs 0 and 1 always moved together: linearly dependent.
  for (auto& s : kept) s.increment(1) = 2.0 * s.increment(0), s.increment(2) = s.increment(0) * 1e-3;
  EXPECT_THROW(estimate_image_jacobian(kept, {}, "J1"), Error);
}

TEST(ImageJacobians, RefusesMismatchedAndNonFiniteSamples) {
  auto samples = simulate_plan(paper_j1(), 0.01, 0.0, 0.0, 1);
  samples[4].feature_change = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(estimate_image_jacobian(samples, {}, "J1"), Error);
  samples = simulate_plan(paper_j1(), 0.01, 0.0, 0.0, 1);
  samples[5].increment(0) = std::nan("");
  EXPECT_THROW(estimate_image_jacobian(samples, {}, "J1"), Error);
}

TEST(ImageJacobians, SolveIncrementRefusesWideOrSingular) {
  EXPECT_THROW(solve_increment(paper_j2_px_per_mm(), Eigen::Vector2d(1, 2), "J2"), Error);
  Eigen::Matrix3d singular = paper_j1();
  singular.row(2) = singular.row(0);
  EXPECT_THROW(solve_increment(singular, Eigen::Vector3d(1, 2, 3), "J1"), Error);
  EXPECT_THROW(solve_increment(paper_j1(), Eigen::Vector2d(1, 2), "J1"), Error);
}

TEST(ImageJacobians, WrapsLineAngles) {
  EXPECT_NEAR(wrap_line_angle(deg_to_rad(179.0)), deg_to_rad(-1.0), 1e-12);
  EXPECT_NEAR(wrap_line_angle(deg_to_rad(-179.5)), deg_to_rad(0.5), 1e-12);
  EXPECT_NEAR(wrap_line_angle(deg_to_rad(0.3)), deg_to_rad(0.3), 1e-12);
  EXPECT_NEAR(wrap_line_angle(deg_to_rad(90.5)), deg_to_rad(-89.5), 1e-12);
}

}  // namespace
}  // namespace loupe::calib
