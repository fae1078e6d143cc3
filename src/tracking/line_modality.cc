// The line modality: see line_modality.h.
#include "tracking/line_modality.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace loupe::tracking {

LineModality::LineModality(const Camera& camera, std::vector<LinePairing> pairings, int points_per_line,
                           std::string name)
    : camera_(camera), points_per_line_(points_per_line), name_(std::move(name)) {
  if (points_per_line_ < 2) throw Error("line modality '" + name_ + "': points_per_line must be >= 2");
  set_pairings(std::move(pairings));
}

void LineModality::set_pairings(std::vector<LinePairing> pairings) {
  if (pairings.empty()) throw Error("line modality '" + name_ + "': no line pairing");
  for (std::size_t i = 0; i < pairings.size(); ++i) {
    const LinePairing& p = pairings[i];
    std::ostringstream where;
    where << "line modality '" << name_ << "', pairing " << i << ": ";
    if (!((p.b_in_model - p.a_in_model).norm() > 1e-9)) throw Error(where.str() + "degenerate model segment");
    const double n = std::hypot(p.observed.a, p.observed.b);
    if (!std::isfinite(p.observed.c) || std::abs(n - 1.0) > 1e-6)
      throw Error(where.str() + "observed line is not normalised (a^2 + b^2 = 1)");
    if (!(p.weight >= 0)) throw Error(where.str() + "weight must be >= 0");
  }
  pairings_ = std::move(pairings);
}

void LineModality::linearize(const LinearizationPoint& at, std::vector<FeatureRow>& rows) {
  int feature = 0;
  for (const LinePairing& p : pairings_) {
    for (int k = 0; k < points_per_line_; ++k, ++feature) {
      const double s = static_cast<double>(k) / (points_per_line_ - 1);
      const Eigen::Vector3d x = at.world_from_model * (p.a_in_model + s * (p.b_in_model - p.a_in_model));
      if (camera_.is_pinhole() && !((camera_.cam_from_world * x).z() > 0)) continue;
      const Eigen::Vector2d s_o = camera_.project(x);
      if (!s_o.allFinite()) continue;
      FeatureRow row;
      row.residual = p.observed.signed_distance(s_o);
      row.jacobian = point_to_line_interaction_matrix(camera_, x, at.centre_in_world, p.observed.normal());
      row.weight = p.weight;
      row.feature = feature;
      rows.push_back(row);
    }
  }
}

}  // namespace loupe::tracking
