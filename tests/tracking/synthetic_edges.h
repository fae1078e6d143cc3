#pragma once
// Synthetic test images with edges at exactly known sub-pixel positions, for the feature
// extractors' accuracy tests.
//
// A straight edge is a step blurred by a Gaussian PSF of sigma px: the intensity at distance d
// from the edge line is dark + (bright - dark) Phi(d / sigma). A pixel's value is the exact mean of
// that over the pixel's unit square (closed form through the second antiderivative of Phi), so
// the truth is exact, with no rendering or sampling error; then Gaussian sensor noise and 8-bit
// rounding. Convex polygons multiply the edge functions of their sides (exact along each side
// beyond a few sigma from a corner), discs use the radial profile averaged on a 4 x 4 sub-grid
// (curvature bias sigma^2 / 2R, negligible for R of tens of pixels).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "core/line2d.h"

namespace loupe::testing {

inline double std_normal_cdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }
inline double std_normal_pdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi); }
// First and second antiderivatives of Phi.
inline double phi_integral1(double z) { return z * std_normal_cdf(z) + std_normal_pdf(z); }
inline double phi_integral2(double z) {
  return 0.5 * ((z * z + 1.0) * std_normal_cdf(z) + z * std_normal_pdf(z));
}

// Mean over the unit pixel square centred on (u, v) of Phi(line.signed_distance / sigma): the
// fraction of "bright" (the side line.normal() points to) seen by that pixel.
inline double edge_fraction(const Line2d& line, double sigma, double u, double v) {
  const double z0 = line.signed_distance({u, v}) / sigma;
  const double al = line.a / sigma, be = line.b / sigma;
  const double reach = 0.5 * (std::abs(al) + std::abs(be));
  if (z0 - reach > 9.0) return 1.0;
  if (z0 + reach < -9.0) return 0.0;
  if (std::abs(al) < 1e-3) {
    return (phi_integral1(z0 + 0.5 * be) - phi_integral1(z0 - 0.5 * be)) / be;
  }
  if (std::abs(be) < 1e-3) {
    return (phi_integral1(z0 + 0.5 * al) - phi_integral1(z0 - 0.5 * al)) / al;
  }
  const double s = phi_integral2(z0 + 0.5 * al + 0.5 * be) - phi_integral2(z0 + 0.5 * al - 0.5 * be) -
                   phi_integral2(z0 - 0.5 * al + 0.5 * be) + phi_integral2(z0 - 0.5 * al - 0.5 * be);
  return s / (al * be);
}

struct EdgeImageSpec {
  cv::Size size{320, 240};
  double dark = 60.0, bright = 160.0;  // grey levels
  double sigma_px = 1.2;               // Gaussian edge (PSF) sigma
  double noise_sigma = 3.0;            // grey levels, added before 8-bit rounding
  std::uint32_t seed = 1;
};

// Adds noise and rounds to CV_8U.
inline cv::Mat quantise_with_noise(const cv::Mat& value, double noise_sigma, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_sigma);
  cv::Mat out(value.size(), CV_8U);
  for (int y = 0; y < value.rows; ++y) {
    for (int x = 0; x < value.cols; ++x) {
      const double v = value.at<double>(y, x) + (noise_sigma > 0.0 ? noise(rng) : 0.0);
      out.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return out;
}

// One straight edge, bright on the side edge.normal() points to.
inline cv::Mat make_edge_image(const Line2d& edge, const EdgeImageSpec& spec = {}) {
  cv::Mat value(spec.size, CV_64F);
  for (int y = 0; y < value.rows; ++y) {
    for (int x = 0; x < value.cols; ++x) {
      value.at<double>(y, x) = spec.dark + (spec.bright - spec.dark) * edge_fraction(edge, spec.sigma_px, x, y);
    }
  }
  return quantise_with_noise(value, spec.noise_sigma, spec.seed);
}

// A bright convex polygon (vertices in either winding order) on a dark background.
inline cv::Mat make_polygon_image(const std::vector<Eigen::Vector2d>& vertices, const EdgeImageSpec& spec = {}) {
  // Sides as lines whose normal points inside.
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& p : vertices) centre += p;
  centre /= static_cast<double>(vertices.size());
  std::vector<Line2d> sides;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    Line2d l = Line2d::through_points(vertices[i], vertices[(i + 1) % vertices.size()]);
    if (l.signed_distance(centre) < 0.0) l = l.flipped();
    sides.push_back(l);
  }
  cv::Mat value(spec.size, CV_64F);
  for (int y = 0; y < value.rows; ++y) {
    for (int x = 0; x < value.cols; ++x) {
      double f = 1.0;
      for (const Line2d& l : sides) f *= edge_fraction(l, spec.sigma_px, x, y);
      value.at<double>(y, x) = spec.dark + (spec.bright - spec.dark) * f;
    }
  }
  return quantise_with_noise(value, spec.noise_sigma, spec.seed);
}

// A disc (bright) of radius r_px centred at `centre`, or a dark disc on bright if `dark_disc`.
inline cv::Mat make_disc_image(const Eigen::Vector2d& centre, double r_px, const EdgeImageSpec& spec = {},
                               bool dark_disc = false) {
  cv::Mat value(spec.size, CV_64F);
  for (int y = 0; y < value.rows; ++y) {
    for (int x = 0; x < value.cols; ++x) {
      double f = 0.0;
      for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
          const double u = x - 0.375 + 0.25 * i, v = y - 0.375 + 0.25 * j;
          const double d = r_px - std::hypot(u - centre.x(), v - centre.y());
          f += std_normal_cdf(d / spec.sigma_px);
        }
      }
      f /= 16.0;
      if (dark_disc) f = 1.0 - f;
      value.at<double>(y, x) = spec.dark + (spec.bright - spec.dark) * f;
    }
  }
  return quantise_with_noise(value, spec.noise_sigma, spec.seed);
}

}  // namespace loupe::testing
