#pragma once
// Where an edge lies in a grey-level profile across it when the part's brightness changes inside
// it, as on a cylinder lit from one side (paper 002's peg seen from the side: brightest at its lit
// silhouette, darker inwards). Such an edge's steepest change lies outside the edge: for a step p
// whose inside darkens by |q| per px, blurred by a Gaussian of sigma, by sigma^2 |q| / p. The
// profile is fitted instead with that model,
//   g(t) = bg + p Phi(z) + q sigma (z Phi(z) + phi(z)),   z = (a - t) / sigma,
// t running outwards, the part at t < a (Phi, phi: the standard normal's distribution and density),
// which is linear in bg, p, q for a given edge a and sigma; a (and sigma, when asked) is searched.
#include <vector>

namespace loupe::tracking {

struct ShadedEdgeFit {
  double edge = 0.0;        // a, in the samples' t
  double sigma = 0.0;       // the blur used or found
  double step = 0.0;        // p: the part's brightness at its edge less the background
  double slope = 0.0;       // q: the brightness gained per px inwards (< 0: darker inwards)
  double background = 0.0;  // bg
  double rms = 0.0;         // of the residuals
  bool ok = false;          // false: too few samples, or the best edge at the end of the search
};

// `t`, `g`: the profile's samples (t outwards, at least 8, finite). The edge is searched within
// a0 +- reach_px; sigma > 0 is used as given, sigma <= 0 is searched over [0.3, 4] px in steps of 0.1
// and refined between them (a parabola through the best step's neighbours).
ShadedEdgeFit fit_shaded_edge(const std::vector<double>& t, const std::vector<double>& g, double a0, double reach_px,
                              double sigma);

}  // namespace loupe::tracking
