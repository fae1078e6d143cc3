#include "tracking/shaded_edge_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tracking/blurred_profile.h"

namespace loupe::tracking {
namespace {

using testing::samples;

// A profile across an edge at `a` (t outwards, the part at t < a), the part's brightness
// bg + p + q (a - s) inside (q < 0: darker inwards), blurred by a Gaussian of sigma.
std::vector<double> profile(const std::vector<double>& t, double a, double sigma, double bg, double p, double q) {
  return testing::blurred_profile(t, sigma, bg, [&](double s) { return s < a ? p + q * (a - s) : 0.0; });
}

TEST(ShadedEdgeFit, FindsTheEdgeWhereTheSteepestChangeLiesOutsideIt) {
  // A thin rod lit from one side: brightest at its edge, 6 grey levels darker per px inwards.
  const double a = 0.37, sigma = 1.4, p = 70, q = -6;
  const std::vector<double> t = samples(-2.5, 3.0);
  const std::vector<double> g = profile(t, a, sigma, 12, p, q);
  // The steepest fall lies about sigma^2 q / p outside the edge.
  std::size_t steepest = 1;
  for (std::size_t i = 1; i + 1 < g.size(); ++i) {
    if (g[i - 1] - g[i + 1] > g[steepest - 1] - g[steepest + 1]) steepest = i;
  }
  EXPECT_NEAR(t[steepest] - a, sigma * sigma * -q / p, 0.07);  // 0.17 px, on samples 0.25 px apart
  for (double given_sigma : {sigma, 0.0}) {
    const ShadedEdgeFit f = fit_shaded_edge(t, g, t[steepest], 1.0, given_sigma);
    ASSERT_TRUE(f.ok);
    EXPECT_NEAR(f.edge, a, 0.02) << "sigma given " << given_sigma;
    EXPECT_NEAR(f.sigma, sigma, 0.051);
    EXPECT_NEAR(f.step, p, 1.5);
    EXPECT_NEAR(f.slope, q, 0.6);
    EXPECT_NEAR(f.background, 12, 0.5);
  }
}

TEST(ShadedEdgeFit, HoldsWithNoiseAndAnEvenlyLitPart) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  const std::vector<double> t = samples(-3.0, 3.0);
  double worst = 0;
  for (int k = 0; k < 20; ++k) {
    const double a = -0.5 + 0.05 * k;
    std::vector<double> g = profile(t, a, 1.0, 11, 130, k % 2 ? 0.0 : -3.0);
    for (double& v : g) v += noise(rng);
    const ShadedEdgeFit f = fit_shaded_edge(t, g, 0.0, 1.5, 1.0);
    ASSERT_TRUE(f.ok);
    worst = std::max(worst, std::abs(f.edge - a));
  }
  EXPECT_LT(worst, 0.1);
}

TEST(ShadedEdgeFit, FindsABlurBetweenTheGridsStepsAndTheEdgeBehindIt) {
  // Blurs between the 0.1 px grid's steps: on it, the edge of a step with a ramp moved with the
  // blur's grid point (a blur of 1.4 or 1.5 moved the side camera's peg by 0.4 px).
  const std::vector<double> t = samples(-3.0, 3.0);
  for (double sigma : {1.03, 1.27, 1.45, 1.48}) {
    const ShadedEdgeFit f = fit_shaded_edge(t, profile(t, 0.21, sigma, 12, 70, -6), 0.0, 1.0, 0.0);
    ASSERT_TRUE(f.ok);
    EXPECT_NEAR(f.sigma, sigma, 0.02);
    EXPECT_NEAR(f.edge, 0.21, 0.02) << "sigma " << sigma;
  }
  // An edge below the search's start is found too (each grid row is searched on both sides).
  const ShadedEdgeFit below = fit_shaded_edge(t, profile(t, -0.6, 1.2, 12, 70, -6), 0.0, 1.0, 1.2);
  ASSERT_TRUE(below.ok);
  EXPECT_NEAR(below.edge, -0.6, 0.02);
}

TEST(ShadedEdgeFit, SaysSoWhenItCannotFit) {
  const std::vector<double> t = samples(-2, 2);
  const std::vector<double> g = profile(t, 0.0, 1.0, 10, 50, 0);
  EXPECT_FALSE(fit_shaded_edge({0, 1, 2}, {1, 2, 3}, 0, 1, 1).ok);  // too few samples
  EXPECT_FALSE(fit_shaded_edge(t, std::vector<double>(t.size(), std::nan("")), 0, 1, 1).ok);
  // The edge 3 px from where it is searched, within 1 px: the best is the search's end.
  EXPECT_FALSE(fit_shaded_edge(t, profile(t, 1.9, 0.5, 10, 50, 0), -1.5, 1.0, 0.5).ok);
  EXPECT_TRUE(fit_shaded_edge(t, g, 0.0, 1.0, 1.0).ok);
}

}  // namespace
}  // namespace loupe::tracking
