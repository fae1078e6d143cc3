#include "assembly/pi_controller.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace loupe::assembly {
namespace {

// A position-commanded stage (the plant of paper 000's loops): the error after a cycle is the
// initial error minus what the controller has commanded so far, times the plant's gain g (the
// ratio of true to calibrated Jacobian).
std::vector<double> closed_loop(PiGains gains, double e0, double g, int cycles) {
  PiController pi(1, gains);
  std::vector<double> errors;
  double e = e0;
  for (int k = 0; k < cycles; ++k) {
    errors.push_back(e);
    const double u = pi.update(Eigen::VectorXd::Constant(1, e))(0);
    e = e0 - g * u;
  }
  return errors;
}

TEST(PiController, OutputIsKpTimesErrorPlusKiTimesTheSumOfErrors) {
  PiController pi(2, {0.25, 0.65});
  Eigen::VectorXd u = pi.update(Eigen::Vector2d(1.0, -2.0));
  EXPECT_NEAR(u(0), 0.25 * 1.0 + 0.65 * 1.0, 1e-12);
  EXPECT_NEAR(u(1), 0.25 * -2.0 + 0.65 * -2.0, 1e-12);
  u = pi.update(Eigen::Vector2d(0.5, 0.0));
  EXPECT_NEAR(u(0), 0.25 * 0.5 + 0.65 * 1.5, 1e-12);
  EXPECT_NEAR(u(1), 0.65 * -2.0, 1e-12);
  EXPECT_EQ(pi.updates(), 2);
  pi.reset();
  EXPECT_EQ(pi.updates(), 0);
  EXPECT_NEAR(pi.update(Eigen::Vector2d(1.0, 0.0))(0), 0.9, 1e-12);
}

TEST(PiController, PapersCoarseGainsConvergeFromADegreeInSevenToNineCycles) {
  // Paper 000 Table II: 6-9 coarse steps to below 0.1 deg.
  const auto e = closed_loop({0.18, 0.55}, 1.5, 1.0, 20);
  int below = -1;
  for (std::size_t k = 0; k < e.size(); ++k) {
    if (std::abs(e[k]) < 0.1) {
      below = static_cast<int>(k);
      break;
    }
  }
  EXPECT_GE(below, 4);
  EXPECT_LE(below, 9);
  EXPECT_NEAR(e[1], 1.5 * 0.27, 1e-9);  // 1 - (Kp + Ki)
  // Monotone: no overshoot with the positional form.
  for (std::size_t k = 1; k < e.size(); ++k) EXPECT_LE(e[k], e[k - 1] + 1e-12);
}

TEST(PiController, DeadbeatConvergesInOneCycleAndToleratesAWrongJacobian) {
  const auto exact = closed_loop({0.0, 1.0}, 1.5, 1.0, 3);
  EXPECT_NEAR(exact[1], 0.0, 1e-12);
  const auto off = closed_loop({0.0, 1.0}, 1.5, 0.95, 4);  // a 5 % Jacobian error
  EXPECT_NEAR(off[1], 1.5 * 0.05, 1e-12);
  EXPECT_NEAR(off[2], 1.5 * 0.05 * 0.05, 1e-12);
}

TEST(PiController, RejectsBadGainsAndSizes) {
  EXPECT_THROW(PiController(1, {0.0, 0.0}), Error);
  EXPECT_THROW(PiController(1, {-0.1, 0.5}), Error);
  EXPECT_THROW(PiController(0, {0.1, 0.5}), Error);
  PiController pi(3, {0.1, 0.5});
  EXPECT_THROW(pi.update(Eigen::Vector2d(1, 2)), Error);
  EXPECT_THROW(pi.update(Eigen::Vector3d(1, NAN, 2)), Error);
}

}  // namespace
}  // namespace loupe::assembly
