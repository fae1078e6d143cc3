#include "tracking/coaxial_feature_lines_000.h"

#include <cmath>
#include <string>

#include "core/error.h"
#include "tracking/position_error_000.h"

namespace loupe::tracking {

FeatureLines coaxial_feature_lines(const CoaxialFeatureInput& in) {
  const double u4 = line_u_at(in.a_left, in.v_ref), u5 = line_u_at(in.a_right, in.v_ref);
  if (!(u5 > u4)) throw Error("coaxial feature lines: A's left silhouette is not left of its right one at v_ref");
  const double predicted_width = in.predicted_a_right_u - in.predicted_a_left_u;
  if (!(predicted_width > 0.0)) throw Error("coaxial feature lines: A's predicted silhouettes are not left then right");
  const double scale = (u5 - u4) / predicted_width;
  if (!(std::abs(scale - 1.0) <= 0.05)) {
    throw Error("coaxial feature lines: A measures " + std::to_string(u5 - u4) + " px wide where " +
                std::to_string(predicted_width) + " px are predicted (more than 5 % apart)");
  }
  const double middle = 0.5 * (u4 + u5);
  FeatureLines out;
  out.left_displacement_px = {middle + scale * in.predicted_b_left_from_a_middle_px - u4, 0.0};
  out.right_displacement_px = {middle + scale * in.predicted_b_right_from_a_middle_px - u5, 0.0};
  out.left = shifted(in.a_left, out.left_displacement_px);
  out.right = shifted(in.a_right, out.right_displacement_px);
  return out;
}

}  // namespace loupe::tracking
