#pragma once
// Grey-level profiles across an edge or a bar, blurred by a Gaussian numerically (not with the
// closed forms the shaded-edge and shaded-bar fits use), for those fits' tests.
#include <cmath>
#include <vector>

namespace loupe::tracking::testing {

// Samples every 0.25 px over [from, to].
inline std::vector<double> samples(double from, double to) {
  std::vector<double> t;
  for (double x = from; x <= to + 1e-9; x += 0.25) t.push_back(x);
  return t;
}

// bg + the part's brightness `inside(s)` (0 off the part), blurred by a Gaussian of sigma, at each t.
template <typename Inside>
std::vector<double> blurred_profile(const std::vector<double>& t, double sigma, double bg, Inside inside) {
  std::vector<double> g;
  for (double x : t) {
    double sum = 0, wsum = 0;
    for (double s = x - 8 * sigma; s <= x + 8 * sigma; s += sigma / 200) {
      const double w = std::exp(-0.5 * std::pow((x - s) / sigma, 2));
      sum += w * inside(s);
      wsum += w;
    }
    g.push_back(bg + sum / wsum);
  }
  return g;
}

}  // namespace loupe::tracking::testing
