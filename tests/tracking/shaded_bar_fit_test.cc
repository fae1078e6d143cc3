#include "tracking/shaded_bar_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tracking/blurred_profile.h"

namespace loupe::tracking {
namespace {

using testing::samples;

// A profile across a bar of `width` whose middle is at c, its brightness bg + b(u - c) inside.
template <typename Brightness>
std::vector<double> profile(const std::vector<double>& t, double c, double width, double sigma, double bg, Brightness b) {
  return testing::blurred_profile(t, sigma, bg, [&](double s) { return std::abs(s - c) < 0.5 * width ? b(s - c) : 0.0; });
}

TEST(ShadedBarFit, FindsTheMiddleOfAPegLitFromOneSide) {
  // Paper 002's peg in the side camera: 6.7 px wide, 80 grey levels at its lit silhouette, 20 at
  // its shaded one. Its silhouettes' midline lies towards the light; the fitted middle does not.
  const std::vector<double> t = samples(-10, 10);
  const double width = 6.7, sigma = 1.45;
  auto lit = [&](double u) { return 50.0 - 60.0 / width * u; };
  for (double c : {-0.83, 0.0, 0.37, 1.2}) {
    const ShadedBarFit f = fit_shaded_bar(t, profile(t, c, width, sigma, 11, lit), 0.0, 3.0, width, sigma);
    ASSERT_TRUE(f.ok);
    EXPECT_NEAR(f.middle, c, 0.02) << "middle " << c;
    EXPECT_NEAR(f.brightness, 50, 0.5);
    EXPECT_NEAR(f.slope, -60 / width, 0.1);
    EXPECT_NEAR(f.background, 11, 0.2);
  }
}

TEST(ShadedBarFit, TheMiddleHoldsWhenTheBlurIsTakenWrong) {
  // The blur comes from another part (the rod beside the peg): an error in it widens both
  // silhouettes alike, and the middle moves by 0.07 px per 0.1 px of blur (through the shading's
  // slope), where a step's edge fitted with it moved by 0.4 px.
  const std::vector<double> t = samples(-10, 10);
  auto lit = [](double u) { return 50.0 - 9.0 * u; };
  const std::vector<double> g = profile(t, 0.4, 6.7, 1.45, 11, lit);
  for (double sigma : {1.35, 1.45, 1.55}) {
    const ShadedBarFit f = fit_shaded_bar(t, g, 0.0, 3.0, 6.7, sigma);
    ASSERT_TRUE(f.ok);
    EXPECT_NEAR(f.middle, 0.4, sigma == 1.45 ? 0.02 : 0.08) << "blur taken as " << sigma;
  }
}

TEST(ShadedBarFit, AQuadraticShadingTakesABrightRim) {
  // Brightest just inside the lit silhouette and darker both ways, as the simulated peg: the
  // linear model leans towards the light, the quadratic one does not.
  const std::vector<double> t = samples(-10, 10);
  const double width = 6.7, sigma = 1.45, c = 0.3;
  auto rim = [&](double u) { return 70.0 - 8.0 * u - 2.0 * u * u; };
  const std::vector<double> g = profile(t, c, width, sigma, 11, rim);
  const ShadedBarFit quadratic = fit_shaded_bar(t, g, 0.0, 3.0, width, sigma, true);
  ASSERT_TRUE(quadratic.ok);
  EXPECT_NEAR(quadratic.middle, c, 0.02);
  EXPECT_NEAR(quadratic.curvature, -2.0, 0.1);
  const ShadedBarFit linear = fit_shaded_bar(t, g, 0.0, 3.0, width, sigma, false);
  ASSERT_TRUE(linear.ok);
  EXPECT_GT(std::abs(linear.middle - c), 0.1);
}

TEST(ShadedBarFit, HoldsWithNoise) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  const std::vector<double> t = samples(-10, 10);
  auto lit = [](double u) { return 50.0 - 9.0 * u; };
  // With 1 grey level of noise; the quadratic model's extra term costs some of its precision.
  double worst_linear = 0, worst_quadratic = 0;
  for (int k = 0; k < 20; ++k) {
    const double c = -0.5 + 0.05 * k;
    std::vector<double> g = profile(t, c, 6.7, 1.45, 11, lit);
    for (double& v : g) v += noise(rng);
    const ShadedBarFit linear = fit_shaded_bar(t, g, 0.0, 3.0, 6.7, 1.45, false);
    const ShadedBarFit quadratic = fit_shaded_bar(t, g, 0.0, 3.0, 6.7, 1.45, true);
    ASSERT_TRUE(linear.ok && quadratic.ok);
    worst_linear = std::max(worst_linear, std::abs(linear.middle - c));
    worst_quadratic = std::max(worst_quadratic, std::abs(quadratic.middle - c));
  }
  EXPECT_LT(worst_linear, 0.1);
  EXPECT_LT(worst_quadratic, 0.15);
}

TEST(ShadedBarFit, SaysSoWhenItCannotFit) {
  const std::vector<double> t = samples(-10, 10);
  auto even = [](double) { return 40.0; };
  const std::vector<double> g = profile(t, 0.0, 6.7, 1.45, 11, even);
  EXPECT_TRUE(fit_shaded_bar(t, g, 0.0, 2.0, 6.7, 1.45).ok);
  EXPECT_FALSE(fit_shaded_bar({0, 1, 2}, {1, 2, 3}, 0, 2, 6.7, 1.45).ok);  // too few samples
  EXPECT_FALSE(fit_shaded_bar(t, std::vector<double>(t.size(), std::nan("")), 0, 2, 6.7, 1.45).ok);
  EXPECT_FALSE(fit_shaded_bar(t, g, 0.0, 2.0, 0.0, 1.45).ok);  // no width
  EXPECT_FALSE(fit_shaded_bar(t, g, 0.0, 2.0, 6.7, -1.0).ok);  // no blur
  // The bar 4 px from where it is searched, within 2 px: the best is the search's end.
  EXPECT_FALSE(fit_shaded_bar(t, profile(t, 4.0, 6.7, 1.45, 11, even), 0.0, 2.0, 6.7, 1.45).ok);
}

}  // namespace
}  // namespace loupe::tracking
