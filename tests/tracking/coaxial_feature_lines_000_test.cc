// The coaxial feature lines (the targets of eq 15 from the models placed coaxially): B's side
// lines placed at them read no position error, B moved by d reads d, A imaged wider than
// predicted scales the offsets, and bad input is refused.
#include "tracking/coaxial_feature_lines_000.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "tracking/position_error_000.h"

namespace loupe::tracking {
namespace {

// A near-vertical silhouette line through (u, 1000), leaning 0.2 px per 1000 rows.
Line2d silhouette(double u) { return Line2d::through_points({u - 0.2, 0.0}, {u, 1000.0}); }

CoaxialFeatureInput input(double a_left_u, double a_right_u) {
  CoaxialFeatureInput in;
  in.a_left = silhouette(a_left_u);
  in.a_right = silhouette(a_right_u);
  in.v_ref = 1000.0;
  // As paper 000's parts in C2 at 435 px/mm: A's outer diameter 4 mm; B's silhouettes 0.995 mm
  // left and 1.470 mm right of the axis (levers 2-3's corners, lever 1's face).
  in.predicted_a_left_u = 1223.5 - 870.0;
  in.predicted_a_right_u = 1223.5 + 870.0;
  in.predicted_b_left_from_a_middle_px = -0.9948 * 435.0;
  in.predicted_b_right_from_a_middle_px = 1.4697 * 435.0;
  return in;
}

TEST(CoaxialFeatureLines, PutTheTargetsAtBsSilhouettesAboutAsMeasuredMiddle) {
  // A found 30 px right of its prediction, and imaged 0.4 % wider (the camera's scale as made).
  const double k = 1.004, middle = 1253.5;
  const CoaxialFeatureInput in = input(middle - k * 870.0, middle + k * 870.0);
  const FeatureLines fl = coaxial_feature_lines(in);
  EXPECT_NEAR(line_u_at(fl.left, 1000.0), middle - k * 0.9948 * 435.0, 1e-9);
  EXPECT_NEAR(line_u_at(fl.right, 1000.0), middle + k * 1.4697 * 435.0, 1e-9);
  // The targets are A's silhouettes moved along u: parallel to them.
  EXPECT_NEAR(fl.left.angle(), in.a_left.angle(), 1e-12);
  EXPECT_NEAR(fl.left_displacement_px.x(), line_u_at(fl.left, 1000.0) - (middle - k * 870.0), 1e-9);
  EXPECT_EQ(fl.left_displacement_px.y(), 0.0);
  // B on the targets reads 0; B 4.5 px to the right reads 4.5 px, whatever B's own width.
  const double b4 = line_u_at(fl.left, 1000.0), b5 = line_u_at(fl.right, 1000.0);
  EXPECT_NEAR(position_error_u(silhouette(b4), silhouette(b5), fl.left, fl.right, 1000.0), 0.0, 1e-9);
  EXPECT_NEAR(position_error_u(silhouette(b4 + 4.5), silhouette(b5 + 4.5), fl.left, fl.right, 1000.0), 4.5, 1e-9);
}

TEST(CoaxialFeatureLines, RefusesSilhouettesThatAreNotAsOrNotAsPredicted) {
  EXPECT_THROW(coaxial_feature_lines(input(2093.5, 353.5)), Error);  // measured right then left
  CoaxialFeatureInput swapped = input(353.5, 2093.5);
  std::swap(swapped.predicted_a_left_u, swapped.predicted_a_right_u);
  EXPECT_THROW(coaxial_feature_lines(swapped), Error);
  try {
    coaxial_feature_lines(input(1223.5 - 870.0 * 1.06, 1223.5 + 870.0 * 1.06));  // 6 % wider
    ADD_FAILURE() << "a part 6 % wider than predicted was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than 5 % apart"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(coaxial_feature_lines(input(1223.5 - 870.0 * 1.04, 1223.5 + 870.0 * 1.04)));
}

}  // namespace
}  // namespace loupe::tracking
