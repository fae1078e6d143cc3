#pragma once
// Where a thin cylinder's middle lies in a grey-level profile across it, when it is lit from one
// side (paper 002's 80 um peg seen from the side by CCD-2: 6.7 px wide, brightest near its lit
// silhouette, fading into the background on the other). Each of its silhouettes alone is biased
// by how the blur is taken (a step with a ramp inside, tracking/shaded_edge_fit, moved by 0.4 px
// when its blur moved by 0.1 px); the whole profile is fitted instead as a bar of known width w
// whose brightness changes linearly across it, blurred by a Gaussian of sigma:
//   g(t) = bg + s0 [Phi(zl) - Phi(zr)] + s1 [(t - c)(Phi(zl) - Phi(zr)) + sigma (phi(zl) - phi(zr))],
//   zl = (t - c + w/2) / sigma,  zr = (t - c - w/2) / sigma,
// linear in bg, s0, s1 for a given middle c; c is searched. An error in sigma widens or narrows
// both silhouettes alike and leaves c where it is.
#include <vector>

namespace loupe::tracking {

struct ShadedBarFit {
  double middle = 0.0;      // c, in the samples' t
  double brightness = 0.0;  // s0: the bar's brightness at its middle less the background
  double slope = 0.0;       // s1: its change per px along t
  double curvature = 0.0;   // s2 (quadratic only): + s2 (u - c)^2 inside
  double background = 0.0;  // bg
  double rms = 0.0;         // of the residuals
  bool ok = false;          // false: too few samples, a bad width or blur, or the best middle at the end of the search
};

// `t`, `g`: the profile's samples (at least 8, finite), spanning the bar and some background on
// both sides. The middle is searched within c0 +- reach_px; width_px and sigma_px > 0.
ShadedBarFit fit_shaded_bar(const std::vector<double>& t, const std::vector<double>& g, double c0, double reach_px,
                            double width_px, double sigma_px, bool quadratic = false);

}  // namespace loupe::tracking
